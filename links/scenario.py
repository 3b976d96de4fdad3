"""Scenarios: TOML files with the vehicle, start state, landing point, ground wind, wind truth
and the wind table the ground uploads. Loading is strict: unknown or missing keys and bad
values are refused with the file and key named.

Shipped scenarios live in groundstation/scenarios/ and are named by file stem
(``default``, ``windy``, ...); any path to a .toml file works too.

    name = "default"
    seed = 1                        # every random draw of the flight comes from it
    [vehicle]
XX
    [start]
    north_m = -1000.0               # NED from the landing point (m)
    east_m = 0.0
    altitude_m = 1500.0             # above the landing point (m)
    heading_deg = 40.0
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
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from links.messages import LandingPoint
from links.wind_table import WindLayer, WindTableError, validate_layers

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "groundstation" / "scenarios"

_SCHEMA: dict[str, dict[str, type | tuple[type, ...]]] = {
    "vehicle": {"model": str, "dof": int},
    "start": {"north_m": float, "east_m": float, "altitude_m": float, "heading_deg": float},
    "landing_point": {"lat_deg": float, "lon_deg": float, "alt_m": float, "ground_wind_from_deg": float},
    "wind_truth": {"altitude_m": list, "north_mps": list, "east_mps": list, "turbulence": str, "shear": bool},
    "wind_table": {"version": int, "altitude_m": list, "north_mps": list, "east_mps": list},
}
_TOP = {"name": str, "seed": int, "description": str, "realtime_duration_s": float}
_OPTIONAL = {"description", "realtime_duration_s"}
_OPTIONAL_IN = {"wind_truth": {"turbulence", "shear"}, "vehicle": {"dof"}}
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


def resolve(name_or_path: str) -> Path:
    """A shipped scenario name (file stem) or a path to a TOML file."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    candidate = SCENARIO_DIR / f"{name_or_path}.toml"
    if candidate.exists():
        return candidate
    known = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
    raise ScenarioError(f"unknown scenario {name_or_path!r} (shipped: {known}; or give a .toml path)")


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
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ScenarioError(f"{path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    _check_keys(path, "the top level", top, _TOP, _OPTIONAL)
    _check_keys(path, "the file", tables, _SCHEMA)
    values: dict[str, dict[str, Any]] = {}
    for section, schema in _SCHEMA.items():
        _check_keys(path, f"[{section}]", tables[section], schema, _OPTIONAL_IN.get(section, set()))
        values[section] = {k: _number(path, f"{section}.{k}", tables[section][k], t) for k, t in schema.items()
                           if k in tables[section]}
    truth, table = values["wind_truth"], values["wind_table"]
    dof = values["vehicle"].get("dof", 6)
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
    if table["version"] <= 0:
        raise ScenarioError(f"{path}: wind_table.version must be positive")
    start, lp = values["start"], values["landing_point"]
    if start["altitude_m"] <= 0:
        raise ScenarioError(f"{path}: start.altitude_m must be above the landing point")
    try:
        landing_point = LandingPoint(lp["lat_deg"], lp["lon_deg"], lp["alt_m"], lp["ground_wind_from_deg"] % 360.0)
    except ValueError as exc:
        raise ScenarioError(f"{path}: [landing_point] {exc}") from None
    duration = top.get("realtime_duration_s")
    return Scenario(
        path=path, name=_number(path, "name", top["name"], str), seed=_number(path, "seed", top["seed"], int),
        model=values["vehicle"]["model"], dof=dof, start_ned_m=(start["north_m"], start["east_m"], -start["altitude_m"]),
        start_heading_deg=start["heading_deg"], landing_point=landing_point,
        truth_altitude_m=truth["altitude_m"], truth_north_mps=truth["north_mps"], truth_east_mps=truth["east_mps"],
        wind_table_version=table["version"], wind_table=layers,
        turbulence=turbulence, shear=truth.get("shear", True),
        description=_number(path, "description", top.get("description", ""), str),
        realtime_duration_s=None if duration is None else _number(path, "realtime_duration_s", duration, float),
    )
