"""Scenarios: TOML files with the vehicle, start state, landing point, ground wind, wind truth
and the wind table the ground uploads. Loading is strict: unknown or missing keys and bad
values are refused with the file and key named.

Shipped scenarios live in groundstation/scenarios/ and are named by file stem
(``default``, ``windy``, ...); any path to a .toml file works too.

    name = "default"
    seed = 1                        # every random draw of the flight comes from it
    [vehicle]
    model = "space_rider_class"    # a file stem under simulator/vehicles/ (or a .toml path)
    dof = 6                         # optional: 3, 4 or 6 (default 6)
    [start]
    north_m = -1000.0               # NED from the landing point (m)
    east_m = 0.0
    altitude_m = 1500.0             # above the landing point (m)
    heading_deg = 40.0
    roll_deg = 0.0                  # optional: bank at the start (deg), the canopy's deployment transient
    [landing_point]
    lat_deg = 43.6
    lon_deg = 1.37
    alt_m = 150.0                   # above mean sea level (m)
    ground_wind_from_deg = 0.0      # where the ground wind blows from: the approach heading
    [wind_truth]                    # what the air really does (m/s, towards north/east)
    altitude_m = [0.0, 2000.0]
    north_mps = [0.0, 0.0]
    east_mps = [0.0, 0.0]
    turbulence = "none"             # optional: none, light, moderate, severe (Dryden)
    shear = true                    # optional: log shear below 300 m
    [wind_table]                    # what the ground uploads (may differ from the truth)
    version = 1
    altitude_m = [0.0, 2000.0]
    north_mps = [0.0, 0.0]
    east_mps = [0.0, 0.0]
    [gnc]                           # optional: GNC parameters of the flight software
    h_final_m = 350.0               # (flightsw/config.py GncConfig keys, numbers only)
    [faults]                        # optional: what goes wrong on purpose
    gps_dropouts = [[120.0, 5.0]]   # [start s, duration s] of flight time without GPS fixes (simulator)
    gps_jumps = [[60.0, 3.0, 400.0, 0.0]]   # [start s, duration s, north m, east m]: GPS position off
    radalt_spikes = [[250.0, 3.0]]  # [t s, height m]: one radar sample reads that
    radalt_invalid = [[260.0, 4.0]] # [start s, duration s]: the radar says invalid
    gyro_bias_steps = [[100.0, 0.0, 0.0, 0.5]]  # [t s, x, y, z deg/s]: gyro bias from then on
    fsw_stalls = [[20.0, 0.3]]      # [t s, duration s]: the launcher stops the fsw (SIGSTOP) that long
    kill_fsw_below_m = 1000.0       # the launcher kills the flight software (SIGKILL) once, here (m)
    kill_hub_below_m = 900.0        # and the CAN hub (m); its supervisor starts each again
    kill_sim_below_m = 800.0        # and the simulator (m), which goes on from its checkpoint
    [faults.sensor_link]            # optional: a relay the launcher puts in the link (both ways)
    loss = 0.2                      # probability per datagram (also duplicate, reorder, corrupt)
    latency_s = 0.0                 # added delay (s); [faults.ground_link] likewise
    [faults.can]                    # optional: the line-command frames the simulator reads
    loss = 0.1                      # (also duplicate, reorder, corrupt; no latency)
    [[no_fly_zone]]                 # optional, repeatable: a polygon the ground uploads as fence
    north_m = [300.0, 300.0, 500.0] # vertices NED from the landing point (m), in order around it
    east_m = [-400.0, 200.0, 0.0]

Physical ranges (the constants below, with units): the start is ``START_HEIGHT_MIN_M`` or more
above the landing point and at most ``START_ALTITUDE_MAX_AMSL_M`` above mean sea level, at most
``START_DISTANCE_MAX_M`` from it horizontally; the landing point lies between
``LANDING_ALT_MIN_M`` and ``LANDING_ALT_MAX_M``; headings within +-``HEADING_MAX_DEG``; wind
truth and table follow the uplink's rules (links/wind_table.py: at most 60 m/s, altitudes
-500 to 20000 m); the seed is from 0 to ``SEED_MAX``, the table version from 1 to
``links.wind_table.VERSION_MAX``.

:func:`to_toml` writes a Scenario back as the text of a scenario file that :func:`load` reads
to an equal Scenario (but for ``path``, the file it was read from): floats are written with
``repr``, the shortest text that parses back to the same double, so the round trip is exact
(a campaign shot's dispersed scenario flies through the three processes as drawn in memory).

The ``[gnc]`` table is kept as plain numbers: links cannot know the flight software's keys, so
the flight software validates it (``parafoil-gcs launch`` writes it to a file with
:func:`gnc_toml` and passes ``--gnc FILE``; a refused key stops the flight software at start
and the launcher reports its message). Here only the form is checked: names of letters,
digits and underscores, finite numbers.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from links.faultrelay import FAULT_NAMES, NO_FAULTS, FaultError, LinkFaults
from links.fence import NO_FENCE, Fence, FenceError, fence_from_ne
from links.messages import LandingPoint
from links.textfile import TextFileError, read_toml, shipped_or_path
from links.wind_table import WindLayer, WindTableError, check_version, validate_layers

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "groundstation" / "scenarios"

_SCHEMA: dict[str, dict[str, type | tuple[type, ...]]] = {
    "vehicle": {"model": str, "dof": int},
    "start": {"north_m": float, "east_m": float, "altitude_m": float, "heading_deg": float, "roll_deg": float},
    "landing_point": {"lat_deg": float, "lon_deg": float, "alt_m": float, "ground_wind_from_deg": float},
    "wind_truth": {"altitude_m": list, "north_mps": list, "east_mps": list, "turbulence": str, "shear": bool},
    "wind_table": {"version": int, "altitude_m": list, "north_mps": list, "east_mps": list},
}
_TOP = {"name": str, "seed": int, "description": str, "realtime_duration_s": float}
_OPTIONAL = {"description", "realtime_duration_s"}
_OPTIONAL_IN = {"wind_truth": {"turbulence", "shear"}, "vehicle": {"dof"}, "start": {"roll_deg"}}
_OPTIONAL_TABLES = {"gnc", "faults"}
KILL_KEYS = ("kill_fsw_below_m", "kill_hub_below_m", "kill_sim_below_m")
"""``[faults] kill_<process>_below_m``: the processes ``parafoil-gcs launch`` may SIGKILL once
at a height (its supervisor starts each again)."""
LINKS_WITH_FAULTS = ("sensor_link", "ground_link", "can")
"""The links a scenario's ``[faults.<link>]`` may degrade: the two MAVLink links (a fault relay
the launcher puts in them) and the line commands' CAN bus (the simulator, as it reads them)."""
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
"""A vehicle model or a gnc key: letters, digits, underscores (no path, no quoting needed)."""
START_HEIGHT_MIN_M = 10.0
"""Lowest start above the landing point (m): below it there is no flight to guide."""
START_ALTITUDE_MAX_AMSL_M = 11000.0
"""Highest start above mean sea level (m): the top of the ISA troposphere, the range of the
atmosphere both processes fly (links/atmosphere.py; its temperature turns negative at 44.3 km)."""
START_DISTANCE_MAX_M = 100000.0
"""Farthest horizontal start from the landing point (m); a glide from the start ceiling at
the Space-Rider-class glide ratio (3.75) covers about 41 km in still air."""
GPS_DROPOUT_MAX_S = 600.0
"""Longest GPS dropout a scenario may ask for (s)."""
START_ROLL_MAX_DEG = 60.0
"""Largest bank at the start (deg): a deployment transient, not an upset."""
HEADING_MAX_DEG = 360.0
"""Headings (start heading, ground wind direction) lie within +- this (deg)."""
LANDING_ALT_MIN_M = -500.0
"""Lowest landing point above mean sea level (m; the Dead Sea shore is at -430 m)."""
LANDING_ALT_MAX_M = 9000.0
"""Highest landing point above mean sea level (m; Everest is 8849 m)."""
REALTIME_DURATION_MAX_S = 86400.0
"""Longest real-time flight a scenario may ask for (s): one day."""
SEED_MAX = 2**63 - 1
"""Largest seed (TOML integers are 64-bit signed; numpy seeds must not be negative)."""
GNC_INT_MAX = 2**63 - 1
"""Largest magnitude of an integer in [gnc] (a TOML integer)."""
VEHICLE_DOF = (3, 4, 6)
"""Model fidelities the simulator flies (thesis sections 3.5.1-3.5.3)."""
TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")
"""Dryden turbulence intensities of MIL-F-8785C (W20 = 15/30/45 kt)."""


class ScenarioError(ValueError):
    """The scenario file is malformed; the message names the file and the key."""


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    seed: int
    model: str
    """Vehicle name (simulator/vehicles/<name>.toml)."""
    dof: int
    start_ned_m: tuple[float, float, float]
    start_heading_deg: float
    landing_point: LandingPoint
    truth_altitude_m: tuple[float, ...]
    truth_north_mps: tuple[float, ...]
    truth_east_mps: tuple[float, ...]
    wind_table_version: int
    wind_table: tuple[WindLayer, ...]
    turbulence: str = "none"
    """Dryden turbulence intensity of the wind truth (none, light, moderate, severe)."""
    shear: bool = True
    """MIL-F-8785C log shear below 300 m, anchored at the truth profile there."""
    description: str = ""
    realtime_duration_s: float | None = None
    """In real time, stop the flight after this much flight (s); None flies to touchdown."""
    gnc: tuple[tuple[str, int | float], ...] = ()
    """The ``[gnc]`` table as (key, number) pairs in file order, not validated against the
    flight software's keys (see the module doc); ``dict(scn.gnc)`` for a mapping."""
    gps_dropouts: tuple[tuple[float, float], ...] = ()
    """``[faults] gps_dropouts``: (start s, duration s) windows of flight time in which the
    simulator sends no GPS fix (the receiver loses lock; the other sensors go on)."""
    gps_jumps: tuple[tuple[float, float, float, float], ...] = ()
    """``[faults] gps_jumps``: (start s, duration s, north m, east m): the GPS position is off
    by that much for that long (a multipath glitch, a spoofer)."""
    radalt_spikes: tuple[tuple[float, float], ...] = ()
    """``[faults] radalt_spikes``: (t s, height m): the radar altimeter's next sample reads that."""
    radalt_invalid: tuple[tuple[float, float], ...] = ()
    """``[faults] radalt_invalid``: (start s, duration s): the radar altimeter says invalid."""
    gyro_bias_steps: tuple[tuple[float, float, float, float], ...] = ()
    """``[faults] gyro_bias_steps``: (t s, x, y, z deg/s): from then on the gyros read that much more."""
    fsw_stalls: tuple[tuple[float, float], ...] = ()
    """``[faults] fsw_stalls``: (t s, duration s): ``parafoil-gcs launch`` stops the flight
    software (SIGSTOP) at that flight time for that long, then lets it go on (SIGCONT): a CPU
    that did not run it, so its frames start late."""
    kill_fsw_below_m: float | None = None
    """``[faults] kill_fsw_below_m``: ``parafoil-gcs launch`` kills the flight software with
    SIGKILL once, when the vehicle first reports this height or less (m above the landing
    point), and its supervisor starts it again; None: never."""
    kill_hub_below_m: float | None = None
    """``[faults] kill_hub_below_m``: the same for the CAN hub (the line commands' bus)."""
    kill_sim_below_m: float | None = None
    """``[faults] kill_sim_below_m``: the same for the simulator (it goes on from its checkpoint)."""
    sensor_link_faults: LinkFaults = NO_FAULTS
    """``[faults.sensor_link]``: what a relay the launcher puts in the sensor link does wrong
    (both directions; links/faultrelay.py)."""
    ground_link_faults: LinkFaults = NO_FAULTS
    """``[faults.ground_link]``: the same on the ground link (uploads and telemetry)."""
    can_faults: LinkFaults = NO_FAULTS
    """``[faults.can]``: what happens to the line-command frames the simulator reads (loss,
    duplicates and reordering, whose counters are stale, bit flips; no latency)."""
    start_roll_deg: float = 0.0
    """Bank added to the trimmed start (deg): the deployment transient the flight software trims out (DEPLOY)."""
    no_fly_zones_ne_m: tuple[tuple[tuple[float, float], ...], ...] = ()
    """The ``[[no_fly_zone]]`` polygons: (north_m, east_m) vertices from the landing point (m)."""

    @property
    def fence(self) -> Fence:
        """The no-fly zones placed on the map at the landing point (geodetic), as the ground
        uploads them (validated when the scenario was loaded)."""
        return fence_from_ne(self.no_fly_zones_ne_m, self.landing_point) if self.no_fly_zones_ne_m else NO_FENCE


def check_seed(seed: int, where: str = "seed") -> int:
    """``seed`` if it is an integer from 0 to SEED_MAX, else ScenarioError naming ``where``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
        raise ScenarioError(f"{where} {seed!r}: must be an integer from 0 to {SEED_MAX}")
    return seed


def _in_range(path: Path, key: str, value: float, low: float, high: float, unit: str, why: str = "") -> None:
    if not low <= value <= high:
        raise ScenarioError(f"{path}: {key} = {value!r} {unit} is outside [{low:g}, {high:g}] {unit}{why}")


def gnc_toml(scn: "Scenario") -> str:
    """The scenario's ``[gnc]`` table as the text of a ``parafoil-fsw --gnc`` file (keys at the
    top level). Valid TOML by construction: the names are plain, the values finite numbers."""
    lines = ["# a scenario's [gnc] table, written by parafoil-gcs launch"]
    lines += [f"{key} = {value!r}" for key, value in scn.gnc]
    return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    """``text`` as a TOML basic string: quotes, backslashes and control characters escaped."""
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_float(value: float) -> str:
    """A float as TOML: ``repr`` (exact round trip; ``1e+16`` and ``-0.0`` are TOML floats too)."""
    return repr(float(value))


def _toml_floats(values) -> str:
    return "[" + ", ".join(_toml_float(v) for v in values) + "]"


def to_toml(scn: "Scenario") -> str:
    """The text of a scenario file that :func:`load` reads back to ``scn`` (all but ``path``).

    Every field is written: ``[vehicle]`` with ``dof``, ``[wind_truth]`` with ``turbulence`` and
    ``shear``, ``[gnc]`` when the scenario has one (ints stay ints), ``description`` when not
    empty, ``realtime_duration_s`` when set. Floats are written with ``repr`` (the exact double);
    the start altitude is ``-start_ned_m[2]`` (m above the landing point) and the ground wind
    direction the landing point's approach heading (deg), as :func:`load` reads them. A scenario
    :func:`load` could not return (a value out of its physical range, an approach heading
    outside [0, 360) deg) is written as it is; loading the text then refuses it or normalises it."""
    n, e, d = scn.start_ned_m
    lp = scn.landing_point
    lines = ["# written by links.scenario.to_toml", f"name = {_toml_string(scn.name)}", f"seed = {int(scn.seed)}"]
    if scn.description:
        lines.append(f"description = {_toml_string(scn.description)}")
    if scn.realtime_duration_s is not None:
        lines.append(f"realtime_duration_s = {_toml_float(scn.realtime_duration_s)}")
    lines += ["", "[vehicle]", f"model = {_toml_string(scn.model)}", f"dof = {int(scn.dof)}",
              "", "[start]", f"north_m = {_toml_float(n)}", f"east_m = {_toml_float(e)}",
              f"altitude_m = {_toml_float(-d)}", f"heading_deg = {_toml_float(scn.start_heading_deg)}",
              *([f"roll_deg = {_toml_float(scn.start_roll_deg)}"] if scn.start_roll_deg else []),
              "", "[landing_point]", f"lat_deg = {_toml_float(lp.lat_deg)}", f"lon_deg = {_toml_float(lp.lon_deg)}",
              f"alt_m = {_toml_float(lp.alt_m)}", f"ground_wind_from_deg = {_toml_float(lp.approach_heading_deg)}",
              "", "[wind_truth]", f"altitude_m = {_toml_floats(scn.truth_altitude_m)}",
              f"north_mps = {_toml_floats(scn.truth_north_mps)}", f"east_mps = {_toml_floats(scn.truth_east_mps)}",
              f"turbulence = {_toml_string(scn.turbulence)}", f"shear = {'true' if scn.shear else 'false'}",
              "", "[wind_table]", f"version = {int(scn.wind_table_version)}",
              f"altitude_m = {_toml_floats(l.altitude_m for l in scn.wind_table)}",
              f"north_mps = {_toml_floats(l.wind_north_mps for l in scn.wind_table)}",
              f"east_mps = {_toml_floats(l.wind_east_mps for l in scn.wind_table)}"]
    if scn.gnc:
        lines += ["", "[gnc]"]
        for key, value in scn.gnc:
            if not _NAME.match(key):
                raise ScenarioError(f"scenario {scn.name!r}: gnc key {key!r} is not a parameter name "
                                    "(letters, digits and underscores)")
            text = str(int(value)) if isinstance(value, int) and not isinstance(value, bool) else _toml_float(value)
            lines.append(f"{key} = {text}")
    rows = [key for key in FAULT_ROWS if getattr(scn, key)]
    kills = [name for name in KILL_KEYS if getattr(scn, name) is not None]
    if rows or kills:
        lines += ["", "[faults]"]  # before its sub-tables
    for key in rows:
        lines.append(f"{key} = [" + ", ".join(_toml_floats(w) for w in getattr(scn, key)) + "]")
    for name in kills:
        lines.append(f"{name} = {_toml_float(getattr(scn, name))}")
    for link in LINKS_WITH_FAULTS:
        faults = getattr(scn, f"{link}_faults")
        if faults.any:
            lines += ["", f"[faults.{link}]"] + [f"{n} = {_toml_float(getattr(faults, n))}" for n in FAULT_NAMES]
    for zone in scn.no_fly_zones_ne_m:
        lines += ["", "[[no_fly_zone]]", f"north_m = {_toml_floats(n for n, _ in zone)}",
                  f"east_m = {_toml_floats(e for _, e in zone)}"]
    return "\n".join(lines) + "\n"


def resolve(name_or_path: str) -> Path:
    """A shipped scenario name (file stem) or a path to a TOML file."""
    try:
        return shipped_or_path(name_or_path, SCENARIO_DIR, "scenario")
    except TextFileError as exc:
        raise ScenarioError(str(exc)) from None


def _number(path: Path, key: str, value: Any, kind: type) -> Any:
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ScenarioError(f"{path}: {key} must be a finite number, got {value!r}")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{path}: {key} must be an integer, got {value!r}")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{path}: {key} must be true or false, got {value!r}")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{path}: {key} must be a string, got {value!r}")
        return value
    if kind is list:
        if not isinstance(value, list) or not value:
            raise ScenarioError(f"{path}: {key} must be a non-empty list of numbers")
        return tuple(_number(path, f"{key}[{i}]", v, float) for i, v in enumerate(value))
    raise AssertionError(kind)


def _check_keys(path: Path, where: str, table: dict, schema: dict, optional: set[str] = frozenset()) -> None:
    unknown = sorted(set(table) - set(schema))
    if unknown:
        raise ScenarioError(f"{path}: unknown key(s) in {where}: {', '.join(unknown)}")
    missing = sorted(set(schema) - set(table) - set(optional))
    if missing:
        raise ScenarioError(f"{path}: missing key(s) in {where}: {', '.join(missing)}")


def load(name_or_path: str) -> Scenario:
    path = resolve(name_or_path)
    try:
        data = read_toml(path, "a scenario TOML file")
    except TextFileError as exc:
        raise ScenarioError(str(exc)) from None
    zones_raw = data.pop("no_fly_zone", [])
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    _check_keys(path, "the top level", top, _TOP, _OPTIONAL)
    _check_keys(path, "the file", tables, {**_SCHEMA, **{t: dict for t in _OPTIONAL_TABLES}}, _OPTIONAL_TABLES)
    values: dict[str, dict[str, Any]] = {}
    for section, schema in _SCHEMA.items():
        _check_keys(path, f"[{section}]", tables[section], schema, _OPTIONAL_IN.get(section, set()))
        values[section] = {k: _number(path, f"{section}.{k}", tables[section][k], t) for k, t in schema.items()
                           if k in tables[section]}
    truth, table = values["wind_truth"], values["wind_table"]
    dof = values["vehicle"].get("dof", 6)
    if not _NAME.match(values["vehicle"]["model"]):
        raise ScenarioError(f"{path}: vehicle.model {values['vehicle']['model']!r} is not a vehicle name "
                            "(letters, digits and underscores: a file stem of simulator/vehicles/)")
    if dof not in VEHICLE_DOF:
        raise ScenarioError(f"{path}: vehicle.dof {dof} is not one of {', '.join(map(str, VEHICLE_DOF))}")
    turbulence = truth.get("turbulence", "none")
    if turbulence not in TURBULENCE_LEVELS:
        raise ScenarioError(f"{path}: wind_truth.turbulence {turbulence!r} is not one of {', '.join(TURBULENCE_LEVELS)}")
    for section, arrays in (("wind_truth", truth), ("wind_table", table)):
        lengths = {len(arrays["altitude_m"]), len(arrays["north_mps"]), len(arrays["east_mps"])}
        if len(lengths) != 1:
            raise ScenarioError(f"{path}: [{section}] altitude_m, north_mps and east_mps must be equally long")
    layers = tuple(WindLayer(a, n, e) for a, n, e in zip(table["altitude_m"], table["north_mps"], table["east_mps"]))
    truth_layers = tuple(WindLayer(a, n, e) for a, n, e in zip(truth["altitude_m"], truth["north_mps"], truth["east_mps"]))
    for section, lay in (("wind_table", layers), ("wind_truth", truth_layers)):
        try:
            validate_layers(lay)
        except WindTableError as exc:
            raise ScenarioError(f"{path}: [{section}] {exc}") from None
    try:
        check_version(table["version"], "wind_table.version")
    except WindTableError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    start, lp = values["start"], values["landing_point"]
    _in_range(path, "landing_point.alt_m", lp["alt_m"], LANDING_ALT_MIN_M, LANDING_ALT_MAX_M, "m",
              " above mean sea level")
    for key, value in (("start.heading_deg", start["heading_deg"]),
                       ("landing_point.ground_wind_from_deg", lp["ground_wind_from_deg"])):
        _in_range(path, key, value, -HEADING_MAX_DEG, HEADING_MAX_DEG, "deg")
    _in_range(path, "start.roll_deg", start.get("roll_deg", 0.0), -START_ROLL_MAX_DEG, START_ROLL_MAX_DEG, "deg")
    ceiling_m = START_ALTITUDE_MAX_AMSL_M - lp["alt_m"]
    _in_range(path, "start.altitude_m", start["altitude_m"], START_HEIGHT_MIN_M, ceiling_m, "m",
              f" above the landing point (at most {START_ALTITUDE_MAX_AMSL_M:g} m above mean sea level, "
              "the top of the atmosphere model)")
    for key in ("north_m", "east_m"):
        _in_range(path, f"start.{key}", start[key], -START_DISTANCE_MAX_M, START_DISTANCE_MAX_M, "m")
    distance_m = math.hypot(start["north_m"], start["east_m"])
    if distance_m > START_DISTANCE_MAX_M:
        raise ScenarioError(f"{path}: [start] is {distance_m:.0f} m from the landing point, farther than "
                            f"{START_DISTANCE_MAX_M:g} m")
    try:
        landing_point = LandingPoint(lp["lat_deg"], lp["lon_deg"], lp["alt_m"], lp["ground_wind_from_deg"] % 360.0)
    except ValueError as exc:
        raise ScenarioError(f"{path}: [landing_point] {exc}") from None
    seed = check_seed(_number(path, "seed", top["seed"], int), f"{path}: seed")
    duration = top.get("realtime_duration_s")
    if duration is not None:
        duration = _number(path, "realtime_duration_s", duration, float)
        if not 0.0 < duration <= REALTIME_DURATION_MAX_S:
            raise ScenarioError(f"{path}: realtime_duration_s = {duration!r} s is outside (0, {REALTIME_DURATION_MAX_S:g}] s")
    gnc = tuple((key, _gnc_value(path, key, value)) for key, value in tables.get("gnc", {}).items())
    zones = _no_fly_zones(path, zones_raw, landing_point)
    faults = tables.get("faults", {})
    kills = KILL_KEYS
    links = LINKS_WITH_FAULTS
    rows = tuple(FAULT_ROWS)
    _check_keys(path, "[faults]", faults, {**dict.fromkeys(rows, list), **dict.fromkeys(kills, float),
                                           **dict.fromkeys(links, dict)}, {*rows, *kills, *links})
    sensor_faults = {key: fault_rows(path, faults, key) for key in rows}
    link_faults = {f"{link}_faults": _link_faults(path, link, faults.get(link, {})) for link in links}
    kill_below = {}
    for name in kills:
        if (value := faults.get(name)) is not None:
            value = _number(path, f"faults.{name}", value, float)
            _in_range(path, f"faults.{name}", value, 0.0, START_ALTITUDE_MAX_AMSL_M, "m")
        kill_below[name] = value
    return Scenario(
        path=path, name=_number(path, "name", top["name"], str), seed=seed,
        model=values["vehicle"]["model"], dof=dof, start_ned_m=(start["north_m"], start["east_m"], -start["altitude_m"]),
        start_heading_deg=start["heading_deg"], landing_point=landing_point, start_roll_deg=start.get("roll_deg", 0.0),
        truth_altitude_m=truth["altitude_m"], truth_north_mps=truth["north_mps"], truth_east_mps=truth["east_mps"],
        wind_table_version=table["version"], wind_table=layers,
        turbulence=turbulence, shear=truth.get("shear", True),
        description=_number(path, "description", top.get("description", ""), str),
        realtime_duration_s=duration, gnc=gnc, no_fly_zones_ne_m=zones,
        **sensor_faults, **kill_below, **link_faults,
    )


def _link_faults(path: Path, link: str, raw) -> LinkFaults:
    """``[faults.<link>]``: the relay's fault settings (links/faultrelay.py), checked."""
    where = f"[faults.{link}]"
    if not isinstance(raw, dict):
        raise ScenarioError(f"{path}: {where} must be a table")
    _check_keys(path, where, raw, dict.fromkeys(FAULT_NAMES, float), set(FAULT_NAMES))
    try:
        return LinkFaults(**{k: _number(path, f"faults.{link}.{k}", v, float) for k, v in raw.items()})
    except FaultError as exc:
        raise ScenarioError(f"{path}: faults.{link}.{exc}") from None


FAULT_ROWS = {
    "gps_dropouts": ("start_s", "duration_s"),
    "gps_jumps": ("start_s", "duration_s", "north_m", "east_m"),
    "radalt_spikes": ("t_s", "height_m"),
    "radalt_invalid": ("start_s", "duration_s"),
    "gyro_bias_steps": ("t_s", "x_deg_s", "y_deg_s", "z_deg_s"),
    "fsw_stalls": ("t_s", "duration_s"),
}
"""The row faults of ``[faults]``: the simulator's sensor faults, and the launcher's stalls of
the flight software; key -> the fields of each row (times in s of flight, a duration in
(0, GPS_DROPOUT_MAX_S], offsets and heights within +-SENSOR_FAULT_MAX)."""
SENSOR_FAULT_MAX = 10000.0
"""Largest offset (m) or bias (deg/s) a sensor fault row may give, and largest |height| (m)."""


def fault_rows(path: Path, faults: dict, key: str) -> tuple[tuple[float, ...], ...]:
    """The ``[faults]`` table's ``key`` rows (FAULT_ROWS), checked field by field."""
    names = FAULT_ROWS[key]
    raw = faults.get(key, [])
    shape = "[" + ", ".join(names) + "]"
    if not isinstance(raw, list):
        raise ScenarioError(f"{path}: faults.{key} must be a list of {shape} rows")
    out = []
    for k, row in enumerate(raw):
        where = f"faults.{key}[{k}]"
        if not isinstance(row, list) or len(row) != len(names):
            raise ScenarioError(f"{path}: {where} must be {shape}, got {row!r}")
        values = tuple(_number(path, f"{where}[{i}]", v, float) for i, v in enumerate(row))
        for i, (name, value) in enumerate(zip(names, values)):
            if name in ("start_s", "t_s"):
                _in_range(path, f"{where}[{i}]", value, 0.0, REALTIME_DURATION_MAX_S, "s")
            elif name == "duration_s":
                if not 0.0 < value <= GPS_DROPOUT_MAX_S:
                    raise ScenarioError(f"{path}: {where}[{i}] = {value!r} s is outside (0, {GPS_DROPOUT_MAX_S:g}] s")
            else:
                _in_range(path, f"{where}[{i}]", value, -SENSOR_FAULT_MAX, SENSOR_FAULT_MAX,
                          "deg/s" if name.endswith("deg_s") else "m")
        out.append(values)
    return tuple(out)


def _no_fly_zones(path: Path, raw: Any, landing_point: LandingPoint) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The ``[[no_fly_zone]]`` array of tables, checked as the flight software will check the
    fence it becomes (links/fence.py), with the zone named."""
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ScenarioError(f"{path}: no_fly_zone must be an array of tables ([[no_fly_zone]] with north_m and east_m)")
    zones = []
    for z, table in enumerate(raw):
        where = f"no_fly_zone[{z}]"
        _check_keys(path, f"[[no_fly_zone]] {z}", table, {"north_m": list, "east_m": list})
        north = _number(path, f"{where}.north_m", table["north_m"], list)
        east = _number(path, f"{where}.east_m", table["east_m"], list)
        if len(north) != len(east):
            raise ScenarioError(f"{path}: {where}: north_m has {len(north)} values and east_m {len(east)}")
        for n, e in zip(north, east):
            if math.hypot(n, e) > START_DISTANCE_MAX_M:
                raise ScenarioError(f"{path}: {where}: vertex ({n:g}, {e:g}) m is farther than "
                                    f"{START_DISTANCE_MAX_M:g} m from the landing point")
        zones.append(tuple(zip(north, east)))
    try:
        fence_from_ne(zones, landing_point)
    except FenceError as exc:
        raise ScenarioError(f"{path}: [[no_fly_zone]] {exc}") from None
    return tuple(zones)


def _gnc_value(path: Path, key: str, value: Any) -> int | float:
    if not _NAME.match(key):
        raise ScenarioError(f"{path}: gnc key {key!r} is not a parameter name (letters, digits and underscores)")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{path}: gnc.{key} must be a number, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{path}: gnc.{key} must be a finite number, got {value!r}")
    if isinstance(value, int) and abs(value) > GNC_INT_MAX:
        raise ScenarioError(f"{path}: gnc.{key} must be a 64-bit integer, got one of {value.bit_length()} bits")
    return value
