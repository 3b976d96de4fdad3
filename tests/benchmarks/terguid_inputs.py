"""Realistic TERGUID active-cycle inputs: captured from in-process flights, stored, replayed.

The terminal guidance's active cycles (``TerminalGuidance._search``: ENEMNG's search on every
PGUI cycle, TERGUID's re-plan every ``opt_sol_cycles``) are what the benchmark
``test_bench_terguid.py`` times. Their inputs are the ``GuidanceInput`` values the flight
software really sees, captured once by flying the shipped scenarios in-process (the simulator's
physics pieces and ``flightsw.pgnc.Pgnc`` wired frame by frame like the lockstep processes, with
no sockets) and stored in ``tests/data/terguid_inputs.json.gz``, so that the benchmark depends
neither on the flight loop nor on the executive's internals.

Regenerate the fixture (about a minute per flight on the 2-core machine)::

    python tests/benchmarks/terguid_inputs.py            # default + windy seeds, see FLIGHTS

Each record is one active PGUI cycle: ``kind`` is ``"search_only"`` (HOMING/ENEMNG below
h_ThrsE2T) or ``"update"`` (TERGUID/FINAL/FLARE, an active cycle), in flight order, so that
:func:`replay` reproduces the plan in force (``previous``) that each search saw in flight.
"""

from __future__ import annotations

import gzip
import json
import math
import sys
import time
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from flightsw.config import GncConfig
from flightsw.guidance.interface import GuidanceInput
from flightsw.guidance.terminal import TerminalGuidance
from flightsw.modes.submode import Submode
from links.messages import NavState
from links.timebase import FRAME_PERIOD_S
from links.wind_table import WindLayer, WindTable, make_table

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "terguid_inputs.json.gz"
FLIGHTS = (("default", 1), ("default", 2), ("windy", 1), ("windy", 2), ("windy", 3), ("windy", 4))
"""(scenario, seed) of the captured flights."""
FORMAT = 1


@dataclass(frozen=True)
class Flight:
    scenario: str
    seed: int
    touchdown_miss_m: float
    """Miss of the in-process capture flight (m), for reference only."""
    records: tuple[tuple[str, GuidanceInput], ...]
    """(kind, input) of each active PGUI cycle, in flight order."""


# ------------------------------------------------------------------------------------ capture


def capture_flight(scenario: str, seed: int | None = None) -> Flight:
    """Fly ``scenario`` in-process (lockstep order of the simulator and flight-software
    processes, no sockets) and record the input of every active terminal-guidance cycle."""
    from flightsw.pgnc import FrameInputs, Pgnc
    from links import scenario as scenario_mod
    from links.atmosphere import density_kgpm3
    from links.deflection import NEUTRAL, to_sym_asym
    from simulator.actuators.winch import WinchPair
    from simulator.dynamics import make_model
    from simulator.dynamics.protocol import StartState
    from simulator.environment.wind import WindProfile, WindTruth
    from simulator.sensors.models import SensorSuite

    scn = scenario_mod.load(scenario)
    seed = scn.seed if seed is None else seed
    sensor_seed, gust_seed = np.random.SeedSequence(seed).spawn(2)   # as simulator/app.py
    model = make_model(scn.model, dof=scn.dof)
    profile = WindProfile(np.array(scn.truth_altitude_m), np.array(scn.truth_north_mps),
                          np.array(scn.truth_east_mps))
    wind = WindTruth(profile, scn.turbulence, np.random.default_rng(gust_seed), shear=scn.shear)
    sensors = SensorSuite(scn.landing_point, np.random.default_rng(sensor_seed))
    winches = WinchPair()
    lp = scn.landing_point
    table = make_table(scn.wind_table_version, list(scn.wind_table))

    def rho(pos) -> float:
        return density_kgpm3(lp.alt_m - float(pos[2]))

    pos = np.array(scn.start_ned_m)
    x = model.initial_state(StartState(scn.start_ned_m, math.radians(scn.start_heading_deg)),
                            wind.wind_ned_mps(0.0, pos), rho(pos))
    pgnc = Pgnc(GncConfig())
    tg = pgnc.terminal
    records: list[tuple[str, GuidanceInput]] = []
    search, update, search_only = tg._search, tg.update, tg.search_only
    current: list[str] = []

    def wrapped_search(inp):
        records.append((current[-1], inp))
        return search(inp)

    def wrapped_update(inp):
        current.append("update")
        return update(inp)

    def wrapped_search_only(inp):
        current.append("search_only")
        return search_only(inp)

    tg._search, tg.update, tg.search_only = wrapped_search, wrapped_update, wrapped_search_only
    dt = FRAME_PERIOD_S
    k, t, gps = 0, 0.0, None
    command = NEUTRAL
    while True:
        pos = x[0:3]
        truth = model.truth(x, to_sym_asym(winches.position), wind.wind_ned_mps(t, pos), rho(pos))
        if k % 5 == 0:
            gps = sensors.gps(t, truth)           # 5 Hz; the flight software keeps the newest
        radalt = sensors.radalt(t, truth)
        imu = sensors.imu(t, truth)
        out, _ = pgnc.step(k, FrameInputs(t, gps, imu, radalt, lp, table))
        command = out.control.lines
        before = truth.pos_ned_m.copy()
        lines = winches.step(command, dt)
        x = model.step(x, dt, to_sym_asym(lines), wind.wind_ned_mps(t, pos), rho(pos))
        k += 1
        t = k * dt
        if x[2] >= 0.0:
            after = x[0:3]
            f = -before[2] / (after[2] - before[2]) if after[2] != before[2] else 1.0
            touch = before + f * (after - before)
            return Flight(scn.name, seed, round(math.hypot(touch[0], touch[1]), 3), tuple(records))
        if t > 2000.0:
            raise RuntimeError(f"{scenario} seed {seed}: no touchdown after 2000 s")


# ------------------------------------------------------------------------------------ storage


def _nav_to_json(nav: NavState) -> dict:
    return {f.name: getattr(nav, f.name) for f in fields(NavState)}


def _nav_from_json(d: dict) -> NavState:
    return NavState(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def _table_to_json(table: WindTable) -> dict:
    return {"version": table.version,
            "layers": [[l.altitude_m, l.wind_north_mps, l.wind_east_mps] for l in table.layers]}


def _input_to_json(kind: str, inp: GuidanceInput, tables: list[dict]) -> dict:
    """One record; its wind table is stored once per flight in ``tables`` and named by index."""
    table = _table_to_json(inp.wind_table)
    if table not in tables:
        tables.append(table)
    return {"kind": kind, "nav": _nav_to_json(inp.nav), "submode": inp.submode.name,
            "approach_heading_rad": inp.approach_heading_rad, "landing_alt_m": inp.landing_alt_m,
            "wind_table": tables.index(table)}


def _input_from_json(d: dict, tables: list[WindTable]) -> tuple[str, GuidanceInput]:
    return d["kind"], GuidanceInput(_nav_from_json(d["nav"]), Submode[d["submode"]], d["approach_heading_rad"],
                                    tables[d["wind_table"]], d["landing_alt_m"])


def _flight_to_json(f: Flight) -> dict:
    tables: list[dict] = []
    records = [_input_to_json(kind, inp, tables) for kind, inp in f.records]
    return {"scenario": f.scenario, "seed": f.seed, "touchdown_miss_m": f.touchdown_miss_m,
            "wind_tables": tables, "records": records}


def _flight_from_json(d: dict) -> Flight:
    tables = [WindTable(t["version"], tuple(WindLayer(*row) for row in t["layers"])) for t in d["wind_tables"]]
    return Flight(d["scenario"], d["seed"], d["touchdown_miss_m"],
                  tuple(_input_from_json(r, tables) for r in d["records"]))


def save(flights: list[Flight], path: Path = FIXTURE) -> None:
    """Write the flights as gzip-compressed JSON (floats round-trip exactly)."""
    doc = {"format": FORMAT, "flights": [_flight_to_json(f) for f in flights]}
    path.parent.mkdir(parents=True, exist_ok=True)
    # mtime=0: the same flights give the same bytes
    with gzip.GzipFile(path, "wb", mtime=0) as fh:
        fh.write(json.dumps(doc, separators=(",", ":")).encode())


def load(path: Path = FIXTURE) -> list[Flight]:
    with gzip.open(path, "rb") as fh:
        doc = json.loads(fh.read())
    if doc["format"] != FORMAT:
        raise ValueError(f"{path}: format {doc['format']}, expected {FORMAT}")
    return [_flight_from_json(f) for f in doc["flights"]]


# ------------------------------------------------------------------------------------ replay


@dataclass(frozen=True)
class Cycle:
    kind: str
    wall_ms: float
    """Wall time of the whole active cycle (``update`` or ``search_only``), ms."""
    plan: object
    """The plan the search returned (``flightsw.guidance.plan.Plan``)."""
    in_force: str
    """Status of the plan in force after the cycle (``"none"`` before the first)."""


def replay(flight: Flight, config: GncConfig | None = None) -> list[Cycle]:
    """Run the flight's active cycles through a fresh ``TerminalGuidance`` in flight order.

    ``update`` records are made active by zeroing PguiCycCounter first (in flight the idle
    cycles in between advanced it); the plan in force then evolves as it did in flight."""
    tg = TerminalGuidance(config if config is not None else GncConfig())
    search = tg._search
    plans: list = []

    def keep(inp):
        plan = search(inp)
        plans.append(plan)
        return plan

    tg._search = keep
    out: list[Cycle] = []
    for kind, inp in flight.records:
        started = time.perf_counter()
        if kind == "search_only":
            tg.search_only(inp)
        else:
            tg.pgui_cycle_counter = 0
            tg.update(inp)
        wall_ms = (time.perf_counter() - started) * 1e3
        out.append(Cycle(kind, wall_ms, plans[-1], tg.plan.status if tg.plan is not None else "none"))
    return out


def main(argv: list[str]) -> int:
    flights = []
    for scenario, seed in FLIGHTS:
        started = time.perf_counter()
        f = capture_flight(scenario, seed)
        print(f"{scenario} seed {seed}: {len(f.records)} active cycles, miss {f.touchdown_miss_m:.1f} m "
              f"({time.perf_counter() - started:.0f} s)", flush=True)
        flights.append(f)
    path = Path(argv[0]) if argv else FIXTURE
    save(flights, path)
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
