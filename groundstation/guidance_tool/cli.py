"""``parafoil-guidance``: the terminal guidance generator as a command-line tool.

* ``parafoil-guidance solve [FILE|-]`` reads JSON Lines problems and writes one JSON Lines result
  per problem, in order. A bad line (not UTF-8, not JSON, longer than ``MAX_LINE_BYTES``, a
  field missing, mistyped or outside its physical range) gives ``{"id", "line", "error"}``
  naming the field and the value; the tool goes on, says on stderr how many lines it refused
  and exits 2 at the end (1 if the solver itself failed on a line: a bug, reported the same
  way). The ranges (``MAX_*`` below) bound the work one line can ask for.
* ``parafoil-guidance sweep`` varies one boundary condition (thesis Figs. 4-4, 4-10, 4-11), draws
  the plans coloured by class and the max heading rate, missing time and final heading rate
  against the swept value (Figs. 4-12 to 4-14) to a PNG.
* ``parafoil-guidance mc --cases N --seed S`` runs the Monte Carlo of section 4.4.3 and prints the
  class table of Table 7 for SPO, TPO and auto with latency percentiles.

A ground-side analysis tool (files, stdout, plots): it runs the onboard guidance core
(``flightsw.guidance``, pure) on problems read from files; nothing here flies.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from typing import Any, BinaryIO, Iterator, Sequence, TextIO

import numpy as np

from flightsw.guidance.cost import DEG
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.plan import Plan
from flightsw.guidance.problem import MODES, CircleZone, GuidanceProblem, PolygonZone, StartState, TargetState
from flightsw.guidance.solver import solve
from links.timebase import FRAME_PERIOD_S
from links.wind_table import MAX_ALTITUDE_M as WIND_MAX_ALTITUDE_M, MAX_LAYERS, MAX_WIND_SPEED_MPS, MIN_ALTITUDE_M
from links.wind_table import WindTable, WindTableError

#: Table 7 of the thesis (percent): optimal, sub-optimal, not acceptable.
THESIS_TABLE7 = {"spo": (43.16, 15.71, 41.13), "tpo": (85.35, 9.38, 5.27)}

# Physical ranges of a problem line: beyond them no parafoil flies, and the solver's work
# (path samples grow with the maneuver time) stays well under a second a line.
MAX_LINE_BYTES = 1 << 20
"""Longest problem line (bytes)."""
MAX_MANEUVER_TIME_S = 3600.0
"""Longest maneuver time, given or altitude / sink rate (s): an hour of descent."""
MAX_DISTANCE_M = 100_000.0
"""Largest |north_m|, |east_m| of a start, target or no-fly zone, and largest zone radius (m)."""
MAX_HEADING_DEG = 360.0
"""Headings lie within +- this (deg)."""
MAX_HEADING_RATE_DEG_S = 90.0
"""Largest |start heading rate| (deg/s); a parafoil turns at under 10 deg/s."""
MAX_AIRSPEED_MPS = 100.0
"""Largest airspeed (m/s)."""
MAX_SINK_RATE_MPS = 50.0
"""Largest sink rate (m/s)."""
MAX_ALTITUDE_M = WIND_MAX_ALTITUDE_M
"""Largest altitude above the landing point (m), the uplinked wind table's ceiling."""
MAX_ZONES = 100
"""Most no-fly zones in one problem."""
MAX_POLYGON_VERTICES = 1000
"""Most vertices of one no-fly polygon."""
MIN_STEP_S = FRAME_PERIOD_S
"""Finest path sample step in the output (s): one 25 Hz frame."""
MAX_PATH_ROWS = 100_000
"""Most rows of an output path; a longer path (a backup or fallback longer than T_m) is written
at a coarser step, given as ``step_s`` in the result."""
MAX_SWEEP_STEPS = 2000
"""Most values one sweep solves."""


class ProblemError(ValueError):
    """A problem line that cannot be used; the message names the field."""


# ----------------------------------------------------------------------------------------------
# parsing


def _number(obj: dict, key: str, where: str, *, required: bool = True, default: float | None = None,
            positive: bool = False, limit: float | None = None, unit: str = "") -> float | None:
    """``obj[key]`` as a finite float; ``positive``: > 0; ``limit``: |value| <= limit (in ``unit``)."""
    name = f"{where}{key}"
    if key not in obj:
        if required:
            raise ProblemError(f"{name}: missing")
        return default
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemError(f"{name}: must be a number, got {type(value).__name__}")
    try:
        value = float(value)
    except OverflowError:  # a JSON integer of hundreds of digits
        raise ProblemError(f"{name}: must be finite, got an integer of {value.bit_length()} bits") from None
    if not math.isfinite(value):
        raise ProblemError(f"{name}: must be finite")
    if positive and value <= 0.0:
        raise ProblemError(f"{name}: must be positive")
    if limit is not None and abs(value) > limit:
        bound = f"at most {limit:g} {unit}" if positive else f"within +-{limit:g} {unit}"
        raise ProblemError(f"{name}: {value!r} {unit} is out of range (must be {bound})")
    return value


def _object(obj: dict, key: str, allowed: set[str], where: str = "") -> dict:
    if key not in obj:
        raise ProblemError(f"{where}{key}: missing")
    value = obj[key]
    if not isinstance(value, dict):
        raise ProblemError(f"{where}{key}: must be an object")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ProblemError(f"{where}{key}.{unknown[0]}: unknown field")
    return value


_TOP = {"id", "start", "target", "airspeed_mps", "maneuver_time_s", "altitude_m", "sink_rate_mps",
        "wind", "no_fly_zones", "mode", "nodes"}
_DIST = {"limit": MAX_DISTANCE_M, "unit": "m"}
_HEADING = {"limit": MAX_HEADING_DEG, "unit": "deg"}
_WIND_ROW = ("altitude_m", "north_mps", "east_mps")


def parse_problem(obj: Any) -> GuidanceProblem:
    """Build a :class:`GuidanceProblem` from one decoded JSON problem (degrees in, radians inside).

    Raises :class:`ProblemError` naming the first bad field (checked in the order of the fields
    below).
    """
    if not isinstance(obj, dict):
        raise ProblemError("problem: must be a JSON object")
    unknown = sorted(set(obj) - _TOP)
    if unknown:
        raise ProblemError(f"{unknown[0]}: unknown field")
    start, target = _start(obj), _target(obj)
    airspeed, t_m, altitude, sink = _speeds_and_time(obj)
    _check_duration(start, target, airspeed, t_m, altitude, sink)
    wind = _wind(obj, sink) if "wind" in obj else None
    zones = _zones(obj) if "no_fly_zones" in obj else ()
    mode, nodes = _mode(obj), _nodes(obj)
    try:
        return GuidanceProblem(start, target, airspeed, t_m, altitude, sink, wind, zones, mode, nodes)
    except (TypeError, ValueError) as exc:  # any remaining consistency rule of the dataclass
        raise ProblemError(str(exc)) from exc


def _start(obj: dict) -> StartState:
    s = _object(obj, "start", {"north_m", "east_m", "heading_deg", "heading_rate_deg_s"})
    return StartState(_number(s, "north_m", "start.", **_DIST), _number(s, "east_m", "start.", **_DIST),
                      _number(s, "heading_deg", "start.", **_HEADING) * DEG,
                      _number(s, "heading_rate_deg_s", "start.", required=False, default=0.0,
                              limit=MAX_HEADING_RATE_DEG_S, unit="deg/s") * DEG)


def _target(obj: dict) -> TargetState:
    t = _object(obj, "target", {"north_m", "east_m", "heading_deg"})
    return TargetState(_number(t, "north_m", "target.", **_DIST), _number(t, "east_m", "target.", **_DIST),
                       _number(t, "heading_deg", "target.", **_HEADING) * DEG)


def _speeds_and_time(obj: dict) -> tuple[float, float | None, float | None, float | None]:
    """(airspeed, maneuver time, altitude, sink rate): the maneuver time, or altitude and sink rate."""
    airspeed = _number(obj, "airspeed_mps", "", positive=True, limit=MAX_AIRSPEED_MPS, unit="m/s")
    t_m = _number(obj, "maneuver_time_s", "", required=False, positive=True, limit=MAX_MANEUVER_TIME_S, unit="s")
    altitude = _number(obj, "altitude_m", "", required=False, positive=True, limit=MAX_ALTITUDE_M, unit="m")
    sink = _number(obj, "sink_rate_mps", "", required=False, positive=True, limit=MAX_SINK_RATE_MPS, unit="m/s")
    if t_m is None and (altitude is None or sink is None):
        missing = "maneuver_time_s" if altitude is None and sink is None else (
            "sink_rate_mps" if sink is None else "altitude_m")
        raise ProblemError(f"{missing}: missing (give maneuver_time_s, or altitude_m and sink_rate_mps)")
    return airspeed, t_m, altitude, sink


def _check_duration(start: StartState, target: TargetState, airspeed: float, t_m: float | None,
                    altitude: float | None, sink: float | None) -> None:
    """ProblemError unless the flight to the target and the maneuver both fit MAX_MANEUVER_TIME_S."""
    straight_s = math.hypot(target.north_m - start.north_m, target.east_m - start.east_m) / airspeed
    if straight_s > MAX_MANEUVER_TIME_S:
        raise ProblemError(f"airspeed_mps: the target is {straight_s * airspeed:.0f} m from the start, {straight_s:.0f} s "
                           f"of flight at {airspeed:g} m/s; at most {MAX_MANEUVER_TIME_S:g} s (the longest maneuver)")
    if t_m is None and altitude / sink > MAX_MANEUVER_TIME_S:
        raise ProblemError(f"altitude_m / sink_rate_mps: {altitude:g} m / {sink:g} m/s = {altitude / sink:.0f} s "
                           f"of maneuver, at most {MAX_MANEUVER_TIME_S:g} s")


def _wind(obj: dict, sink: float | None) -> WindTable:
    """``wind.table``: rows [altitude_m, north_mps, east_mps], altitudes strictly increasing."""
    w = _object(obj, "wind", {"table"})
    table = w["table"] if "table" in w else None
    if table is None:
        raise ProblemError("wind.table: missing")
    if not isinstance(table, list) or not table:
        raise ProblemError("wind.table: must be a non-empty list of [altitude_m, north_mps, east_mps]")
    if len(table) > MAX_LAYERS:
        raise ProblemError(f"wind.table: {len(table)} rows, at most {MAX_LAYERS}")
    arr = np.array([_wind_row(i, row) for i, row in enumerate(table)], dtype=float)
    if np.any(np.diff(arr[:, 0]) <= 0.0):
        raise ProblemError("wind.table: altitudes must be strictly increasing")
    if sink is None:
        raise ProblemError("sink_rate_mps: missing (a wind table needs the sink rate)")
    try:
        return WindTable.from_columns(arr[:, 0], arr[:, 1], arr[:, 2])
    except WindTableError as exc:  # the uplink's rules, e.g. a horizontal speed above the limit
        raise ProblemError(f"wind.table: {exc}") from None


def _wind_row(i: int, row: Any) -> list[float]:
    if not isinstance(row, list) or len(row) != 3:
        raise ProblemError(f"wind.table[{i}]: must be [altitude_m, north_mps, east_mps], finite numbers")
    cells, where = dict(zip(_WIND_ROW, row)), f"wind.table[{i}]."
    altitude = _number(cells, "altitude_m", where)
    values = [altitude, _number(cells, "north_mps", where, limit=MAX_WIND_SPEED_MPS, unit="m/s"),
              _number(cells, "east_mps", where, limit=MAX_WIND_SPEED_MPS, unit="m/s")]
    if not MIN_ALTITUDE_M <= altitude <= WIND_MAX_ALTITUDE_M:
        raise ProblemError(f"{where}altitude_m: {altitude!r} m is out of range "
                           f"(must be within [{MIN_ALTITUDE_M:g}, {WIND_MAX_ALTITUDE_M:g}] m)")
    return values


def _zones(obj: dict) -> tuple[PolygonZone | CircleZone, ...]:
    zones = obj["no_fly_zones"]
    if not isinstance(zones, list):
        raise ProblemError("no_fly_zones: must be a list")
    if len(zones) > MAX_ZONES:
        raise ProblemError(f"no_fly_zones: {len(zones)} zones, at most {MAX_ZONES}")
    return tuple(_zone(f"no_fly_zones[{i}]", z) for i, z in enumerate(zones))


def _zone(where: str, z: Any) -> PolygonZone | CircleZone:
    if not isinstance(z, dict) or len(z) != 1 or not ({"polygon", "circle"} & set(z)):
        raise ProblemError(f"{where}: must be {{\"polygon\": [...]}} or {{\"circle\": {{...}}}}")
    return _polygon(where, z["polygon"]) if "polygon" in z else _circle(where, z)


def _is_pair(v: Any) -> bool:
    """``v`` is [north, east] of two numbers, not NaN or infinite (an integer too large for a
    float passes here and is refused by :func:`_number`, with its field named)."""
    return isinstance(v, list) and len(v) == 2 and all(
        not isinstance(x, bool) and isinstance(x, (int, float)) and (isinstance(x, int) or math.isfinite(x))
        for x in v)


def _polygon(where: str, verts: Any) -> PolygonZone:
    if not isinstance(verts, list) or len(verts) < 3 or not all(_is_pair(v) for v in verts):
        raise ProblemError(f"{where}.polygon: must be at least three [north_m, east_m] pairs")
    if len(verts) > MAX_POLYGON_VERTICES:
        raise ProblemError(f"{where}.polygon: {len(verts)} vertices, at most {MAX_POLYGON_VERTICES}")
    return PolygonZone(tuple((_number({"north_m": v[0]}, "north_m", f"{where}.polygon[{k}].", **_DIST),
                              _number({"east_m": v[1]}, "east_m", f"{where}.polygon[{k}].", **_DIST))
                             for k, v in enumerate(verts)))


def _circle(where: str, z: dict) -> CircleZone:
    c = _object(z, "circle", {"north_m", "east_m", "radius_m"}, f"{where}.")
    return CircleZone(_number(c, "north_m", f"{where}.circle.", **_DIST),
                      _number(c, "east_m", f"{where}.circle.", **_DIST),
                      _number(c, "radius_m", f"{where}.circle.", positive=True, **_DIST))


def _mode(obj: dict) -> str:
    mode = obj["mode"] if "mode" in obj else "auto"
    if not isinstance(mode, str) or mode not in MODES:
        raise ProblemError(f"mode: must be one of {', '.join(MODES)}")
    return mode


def _nodes(obj: dict) -> int | None:
    if "nodes" not in obj:
        return None
    nodes = obj["nodes"]
    if isinstance(nodes, bool) or not isinstance(nodes, int) or nodes < 3 or nodes > 1000:
        raise ProblemError("nodes: must be an integer from 3 to 1000")
    return nodes


def _json_params(plan: Plan) -> dict:
    out = {}
    for key, value in plan.params.items():
        if key == "coefficients":
            continue
        out[key] = value
    return out


def result_record(problem_id: Any, plan: Plan, step_s: float = 1.0) -> dict:
    """The JSON result of one solved problem: ``path`` in the wind-fixed frame, rows
    ``[t_s, north_m, east_m]``; with a wind table also ``path_ground`` over the ground. At most
    MAX_PATH_ROWS rows: a longer path is sampled more coarsely (``step_s`` says how)."""
    step_s = max(step_s, plan.path_time_s / MAX_PATH_ROWS)
    path = plan.path_samples(step_s, "wf")
    out = {
        "id": problem_id,
        "status": plan.status,
        "method": plan.method,
        "fallback_used": plan.fallback_used,
        "solve_ms": round(plan.solve_ms, 4),
        "max_hdr_deg_s": round(plan.max_hdr_deg_s, 6),
        "maneuver_time_s": plan.maneuver_time_s,
        "path_time_s": plan.path_time_s,
        "params": _json_params(plan),
        "drift_ne_m": list(plan.drift_ne_m),
        "step_s": step_s,
        "path": [[round(float(t), 4), round(float(n), 4), round(float(e), 4)] for t, n, e in path],
    }
    if plan.drift_ne_m != (0.0, 0.0):
        # with a wind table: the same samples over the ground (NED, origin at the landing point)
        out["path_ground"] = [[round(float(t), 4), round(float(n), 4), round(float(e), 4)]
                              for t, n, e in plan.path_samples(step_s, "ground")]
    return out


def _lines(stream: BinaryIO) -> Iterator[tuple[int, bytes | None]]:
    """(line number, bytes) of each line; ``None`` for a line longer than MAX_LINE_BYTES (read
    through in pieces, never held whole)."""
    number = 0
    while raw := stream.readline(MAX_LINE_BYTES + 1):
        number += 1
        if len(raw) > MAX_LINE_BYTES and not raw.endswith(b"\n"):
            while (rest := stream.readline(MAX_LINE_BYTES)) and not rest.endswith(b"\n"):
                pass
            yield number, None
        else:
            yield number, raw


def _decode(raw: bytes | None) -> Any:
    """One line as decoded JSON (ProblemError naming what is wrong with the line)."""
    if raw is None:
        raise ProblemError(f"line: longer than {MAX_LINE_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemError(f"line: not UTF-8 text (byte 0x{raw[exc.start]:02x} at column {exc.start + 1})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        where = f"line {exc.lineno} column {exc.colno}" if exc.lineno > 1 else f"column {exc.colno}"
        raise ProblemError(f"line: not JSON ({exc.msg} at {where})") from exc
    except RecursionError:
        raise ProblemError("line: not JSON (nested too deep)") from None
    except ValueError as exc:  # an integer of more digits than Python converts (sys.get_int_max_str_digits)
        raise ProblemError(f"line: not usable JSON ({exc})") from None


def _solve_stream(lines: BinaryIO, out: TextIO, params: GuidanceParams, step_s: float, source: str = "stdin") -> int:
    """Solve each problem line of ``lines`` (bytes) in order; 0 if all were good, 2 if any line
    was refused, 1 if the solver failed on one (a bug); refusals are summed up on stderr."""
    bad, failed, total, first = 0, 0, 0, ""
    for number, raw in _lines(lines):
        if raw is not None and not raw.strip():
            continue
        total += 1
        problem_id = None
        try:
            obj = _decode(raw)
            if isinstance(obj, dict):
                problem_id = obj.get("id")
            problem = parse_problem(obj)
        except ProblemError as exc:
            bad += 1
            first = first or f"line {number}: {str(exc).removeprefix('line: ')}"
            out.write(json.dumps({"id": problem_id, "line": number, "error": str(exc)}) + "\n")
            out.flush()
            continue
        try:
            record = result_record(problem_id, solve(problem, params), step_s)
        except Exception as exc:  # noqa: BLE001 - one line's solver failure must not end the batch
            failed += 1
            first = first or f"line {number}: solver failed: {type(exc).__name__}: {exc}"
            out.write(json.dumps({"id": problem_id, "line": number,
                                  "error": f"solver failed ({type(exc).__name__}: {exc}); please report this line"}) + "\n")
            out.flush()
            continue
        out.write(json.dumps(record) + "\n")
        out.flush()
    if bad or failed:
        print(f"parafoil-guidance solve: {source}: {bad + failed} of {total} problem lines not solved "
              f"(first: {first})", file=sys.stderr)
    return 1 if failed else (2 if bad else 0)


# ----------------------------------------------------------------------------------------------
# mc


def _percent(statuses: Sequence[str], name: str) -> float:
    return 100.0 * sum(1 for s in statuses if s == name) / max(len(statuses), 1)


def run_mc(cases: int, seed: int, params: GuidanceParams, reference: bool, out: TextIO,
           spread_overrides: dict | None = None) -> dict:
    """Monte Carlo of section 4.4.3: class table for SPO, TPO, auto and latency percentiles."""
    from groundstation.guidance_tool import scenarios

    known = {f.name for f in dataclasses.fields(scenarios.ScenarioSpread)}
    unknown = sorted(set(spread_overrides or {}) - known)
    if unknown:
        raise KeyError(f"unknown spread field(s): {', '.join(unknown)}")
    spread = scenarios.ScenarioSpread(**(spread_overrides or {}))
    rng = np.random.default_rng(seed)
    problems = [scenarios.random_problem(rng, "auto", spread) for _ in range(cases)]
    physical = np.array([scenarios.physical_limit(p) for p in problems])
    summary: dict[str, Any] = {"cases": cases, "seed": seed, "spread": dataclasses.asdict(spread)}
    rows = {}
    for mode in ("spo", "tpo", "auto"):
        statuses, times, fallback = [], [], 0
        for p in problems:
            plan = solve(dataclasses.replace(p, mode=mode), params)
            statuses.append(plan.status)
            times.append(plan.solve_ms)
            fallback += plan.fallback_used
        t = np.array(times)
        st = np.array(statuses)
        rows[mode] = {
            "optimal": _percent(statuses, "optimal"), "suboptimal": _percent(statuses, "suboptimal"),
            "unacceptable": _percent(statuses, "unacceptable"), "backup": _percent(statuses, "backup"),
            "optimal_inside_physical_limit": 100.0 * float(np.mean(st[physical] == "optimal")) if physical.any() else float("nan"),
            "fallback": 100.0 * fallback / cases,
            "p50_ms": float(np.percentile(t, 50)), "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max()),
        }
    summary["modes"] = rows
    summary["physical_limit_percent"] = 100.0 * float(physical.mean())
    if reference:
        fam = np.array([scenarios.family_reference(p, params) for p in problems])
        summary["family_reference"] = {"optimal": 100.0 * float(np.mean(fam == 0)),
                                       "suboptimal": 100.0 * float(np.mean(fam == 1)),
                                       "unacceptable": 100.0 * float(np.mean(fam == 2))}
        for name, two in (("thesis_fminsearch_spo", False), ("thesis_fminsearch_tpo", True)):
            cls = np.array([scenarios.thesis_local_search(p, params, two) for p in problems])
            summary[name] = {"optimal": 100.0 * float(np.mean(cls == 0)),
                             "suboptimal": 100.0 * float(np.mean(cls == 1)),
                             "unacceptable": 100.0 * float(np.mean(cls == 2))}
    w = out.write
    w(f"parafoil-guidance mc: {cases} problems, seed {seed} (spreads: groundstation/guidance_tool/scenarios.py)\n")
    w(f"{'mode':<6}{'optimal %':>11}{'sub-opt %':>11}{'not acc %':>11}{'backup %':>10}"
      f"{'thesis T7 (opt/sub/not)':>26}{'opt|phys %':>12}{'fallback %':>12}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}\n")
    for mode, r in rows.items():
        thesis = THESIS_TABLE7.get(mode)
        ref = f"{thesis[0]:.1f} / {thesis[1]:.1f} / {thesis[2]:.1f}" if thesis else "-"
        w(f"{mode:<6}{r['optimal']:>11.1f}{r['suboptimal']:>11.1f}{r['unacceptable']:>11.1f}{r['backup']:>10.1f}"
          f"{ref:>26}{r['optimal_inside_physical_limit']:>12.1f}{r['fallback']:>12.1f}"
          f"{r['p50_ms']:>9.2f}{r['p99_ms']:>9.2f}{r['max_ms']:>9.2f}\n")
    w(f"physical limit (Dubins at 6.5 deg/s no longer than V*T_m): {summary['physical_limit_percent']:.1f} % of problems\n")
    if reference:
        f = summary["family_reference"]
        w(f"exhaustive scan of the thesis family (|psidot_f| <= {params.psidot_f_max_deg_s} deg/s): "
          f"optimal {f['optimal']:.1f} %, sub-optimal {f['suboptimal']:.1f} %, not acceptable {f['unacceptable']:.1f} %\n")
        for name, label in (("thesis_fminsearch_spo", "SPO"), ("thesis_fminsearch_tpo", "TPO")):
            f = summary[name]
            w(f"thesis' local search (Nelder-Mead, 50 iterations, tau_f0 = pi/2 * distance), {label}: "
              f"optimal {f['optimal']:.1f} %, sub-optimal {f['suboptimal']:.1f} %, not acceptable {f['unacceptable']:.1f} %\n")
    return summary


# ----------------------------------------------------------------------------------------------
# sweep

_SWEEP_FIELDS = ("start.heading_deg", "start.north_m", "start.east_m", "start.heading_rate_deg_s",
                 "target.heading_deg", "target.north_m", "target.east_m", "airspeed_mps", "maneuver_time_s")

_DEFAULT_BASE = {"start": {"north_m": -800.0, "east_m": 600.0, "heading_deg": 180.0},
                 "target": {"north_m": 0.0, "east_m": 0.0, "heading_deg": 0.0},
                 "airspeed_mps": 15.0, "maneuver_time_s": 300.0}


def run_sweep(base: dict, field: str, values: np.ndarray, modes: Sequence[str], params: GuidanceParams,
              png: str | None, out: TextIO) -> dict:
    """Solve the base problem for each value of ``field``; optionally draw the figure."""
    results: dict[str, list[dict]] = {}
    for mode in modes:
        rows = []
        for v in values:
            obj = json.loads(json.dumps(base))
            section, _, key = field.rpartition(".")
            (obj[section] if section else obj)[key] = float(v)
            obj["mode"] = mode
            plan = solve(parse_problem(obj), params)
            rows.append({"value": float(v), "status": plan.status, "method": plan.method,
                         "max_hdr_deg_s": plan.max_hdr_deg_s,
                         "missing_time_s": plan.path_time_s - plan.maneuver_time_s,
                         "final_hdr_deg_s": float(plan.params.get("psidot_f_deg_s", 0.0)),
                         "north_m": plan.north_wf_m[::25].tolist(), "east_m": plan.east_wf_m[::25].tolist()})
        results[mode] = rows
        counts = {s: sum(r["status"] == s for r in rows) for s in ("optimal", "suboptimal", "unacceptable", "backup")}
        out.write(f"{mode}: " + ", ".join(f"{k} {v}/{len(rows)}" for k, v in counts.items()) + "\n")
    if png:
        _draw_sweep(results, field, png, base)
        out.write(f"wrote {png}\n")
    return results


def _draw_sweep(results: dict, field: str, png: str, base: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"optimal": "tab:green", "suboptimal": "gold", "unacceptable": "tab:red", "backup": "tab:purple"}
    modes = list(results)
    fig = plt.figure(figsize=(6 * len(modes), 14))
    grid = fig.add_gridspec(4, len(modes), height_ratios=[3, 1, 1, 1])
    for col, mode in enumerate(modes):
        ax = fig.add_subplot(grid[0, col])
        for r in results[mode]:
            ax.plot(r["east_m"], r["north_m"], color=colours[r["status"]], lw=0.7, alpha=0.8)
        ax.plot([base["start"]["east_m"]], [base["start"]["north_m"]], "bo")
        ax.plot([base["target"]["east_m"]], [base["target"]["north_m"]], "b*", ms=12)
        ax.set_aspect("equal")
        ax.set_title(f"{mode.upper()}: plans while {field} varies (green optimal, yellow sub-optimal, red not acceptable)", fontsize=8)
        ax.set_xlabel("east_m (wind-fixed)")
        ax.set_ylabel("north_m (wind-fixed)")
        x = [r["value"] for r in results[mode]]
        for row, (key, label, log) in enumerate((("max_hdr_deg_s", "max heading rate, deg/s", True),
                                                 ("missing_time_s", "missing time MT (204), s", False),
                                                 ("final_hdr_deg_s", "final heading rate, deg/s", False)), start=1):
            axr = fig.add_subplot(grid[row, col])
            y = np.array([max(r[key], 1e-3) if log else r[key] for r in results[mode]])
            axr.scatter(x, y, c=[colours[r["status"]] for r in results[mode]], s=8)
            axr.plot(x, y, color="0.6", lw=0.5)
            if log:
                axr.set_yscale("log")
            axr.set_ylabel(label, fontsize=8)
            axr.set_xlabel(field)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------------------------
# entry point


def _load_params(path: str | None) -> GuidanceParams:
    if path is None:
        return GuidanceParams()
    with open(path, encoding="utf-8") as fh:
        return GuidanceParams.from_mapping(json.load(fh))


class InputError(ValueError):
    """A file or option of the command line cannot be used; the message names it."""


def _open_input(path: str, expected: str) -> BinaryIO:
    """``path`` opened for reading bytes; InputError naming it if it cannot be."""
    try:
        return open(path, "rb")
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected {expected}") from None
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror}") from None


def _read_base(path: str) -> dict:
    """The sweep's base problem: one JSON object, checked as a problem line is."""
    with _open_input(path, "a JSON file with one problem") as fh:
        raw = fh.read(MAX_LINE_BYTES + 1)
    if len(raw) > MAX_LINE_BYTES:
        raise InputError(f"{path}: larger than {MAX_LINE_BYTES} bytes, expected one problem")
    try:
        base = _decode(raw)
        parse_problem(base)
    except ProblemError as exc:
        raise InputError(f"{path}: {exc}".replace(": line: ", ": ")) from None
    return base


def _check_output(path: str, option: str) -> None:
    """InputError unless a file can be written at ``path`` (checked before the work, not after)."""
    folder = os.path.dirname(path) or "."
    if os.path.isdir(path):
        raise InputError(f"{option} {path}: is a directory, expected a file name")
    if not os.path.isdir(folder):
        raise InputError(f"{option} {path}: folder {folder} does not exist")


def _check_sweep(base: dict, field: str, start: float, stop: float, steps: int) -> None:
    """InputError unless every swept problem is a good one (the ranges are intervals: both ends)."""
    if not 1 <= steps <= MAX_SWEEP_STEPS:
        raise InputError(f"--steps {steps}: must be from 1 to {MAX_SWEEP_STEPS}")
    section, _, key = field.rpartition(".")
    for option, value in (("--from", start), ("--to", stop)):
        obj = json.loads(json.dumps(base))
        (obj.setdefault(section, {}) if section else obj)[key] = value
        try:
            parse_problem(obj)
        except ProblemError as exc:
            raise InputError(f"{option} {value:g}: {exc}") from None


def main(argv: Sequence[str] | None = None) -> int:
    """``parafoil-guidance solve|sweep|mc``; returns the exit code (2 if any problem line was bad)."""
    try:
        return _main(argv)
    except InputError as exc:
        print(f"parafoil-guidance: {exc}", file=sys.stderr)
        return 2


def _main(argv: Sequence[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="parafoil-guidance", description="Parafoil terminal guidance generator (PGUI core)")
    parser.add_argument("--params", help="JSON file of guidance parameters (unknown keys are errors)")
    sub = parser.add_subparsers(dest="command", required=True)
    p_solve = sub.add_parser("solve", help="solve JSON Lines problems")
    p_solve.add_argument("file", nargs="?", default="-", help="JSON Lines file, or - for stdin")
    p_solve.add_argument("--step-s", type=float, default=1.0, help=f"path sample step in the output, s ({MIN_STEP_S} to 1)")
    p_mc = sub.add_parser("mc", help="Monte Carlo of section 4.4.3 (Table 7)")
    p_mc.add_argument("--cases", type=int, default=1000)
    p_mc.add_argument("--seed", type=int, default=0)
    p_mc.add_argument("--reference", action="store_true", help="also run the exhaustive family scan (slow)")
    p_mc.add_argument("--json", help="write the summary as JSON to this file")
    p_mc.add_argument("--spread", default="{}", help="JSON object overriding ScenarioSpread fields, e.g. '{\"range_mean_m\": 2500}'")
    p_sw = sub.add_parser("sweep", help="vary one boundary condition and plot (Figs. 4-4, 4-10 to 4-14)")
    p_sw.add_argument("--base", help="JSON file with one base problem (default: a 180-degree geometry)")
    p_sw.add_argument("--vary", default="start.heading_deg", choices=_SWEEP_FIELDS)
    p_sw.add_argument("--from", dest="start", type=float, default=0.0)
    p_sw.add_argument("--to", dest="stop", type=float, default=360.0)
    p_sw.add_argument("--steps", type=int, default=100, help=f"number of values, 1 to {MAX_SWEEP_STEPS}")
    p_sw.add_argument("--modes", default="spo,tpo", help="comma-separated modes to compare")
    p_sw.add_argument("--png", default="guidance_sweep.png", help="output figure ('' for none)")
    args = parser.parse_args(argv)
    try:
        params = _load_params(args.params)
    except (OSError, KeyError, TypeError, ValueError) as exc:
        print(f"parafoil-guidance: bad --params: {exc}", file=sys.stderr)
        return 2
    if args.command == "solve":
        if not MIN_STEP_S <= args.step_s <= 1.0:
            raise InputError(f"--step-s {args.step_s:g}: must be from {MIN_STEP_S} to 1 s")
        if args.file == "-":
            return _solve_stream(sys.stdin.buffer, sys.stdout, params, args.step_s)
        with _open_input(args.file, "a JSON Lines file") as fh:
            return _solve_stream(fh, sys.stdout, params, args.step_s, args.file)
    if args.command == "mc":
        if args.cases < 1:
            print("parafoil-guidance: --cases must be positive", file=sys.stderr)
            return 2
        if args.json:
            _check_output(args.json, "--json")
        try:
            overrides = json.loads(args.spread)
            if not isinstance(overrides, dict):
                raise ValueError("--spread must be a JSON object")
            summary = run_mc(args.cases, args.seed, params, args.reference, sys.stdout, overrides)
        except (KeyError, TypeError, ValueError) as exc:
            print(f"parafoil-guidance: bad --spread: {exc}", file=sys.stderr)
            return 2
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                json.dump(summary, fh, indent=2)
        return 0
    if args.command == "sweep":
        base = _read_base(args.base) if args.base else _DEFAULT_BASE
        modes = [m.strip() for m in args.modes.split(",") if m.strip()]
        if not modes or any(m not in MODES for m in modes):
            print(f"parafoil-guidance: --modes must be from {', '.join(MODES)}", file=sys.stderr)
            return 2
        _check_sweep(base, args.vary, args.start, args.stop, args.steps)
        if args.png:
            _check_output(args.png, "--png")
        run_sweep(base, args.vary, np.linspace(args.start, args.stop, args.steps), modes, params,
                  args.png or None, sys.stdout)
        return 0
    return 2  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
