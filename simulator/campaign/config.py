"""Campaign configuration: what a Monte Carlo campaign flies and how every shot is dispersed.

One TOML file, loaded strictly: an unknown key or table, a value of the wrong type, an
impossible range (a minimum above its maximum, a negative sigma, a probability above 1, zero
shots, ...) is refused with :class:`CampaignConfigError` naming the file and the key, before
any shot flies. Shipped configs live in ``simulator/campaign/configs/`` and are named by file
stem (``calm``, ``windy``, ``smoke``); any path to a ``.toml`` file works too.

The dispersions are those the thesis lists for its campaign (section 7.1: initial conditions,
mass properties, sensor errors, aerodynamic uncertainty, a wind profile per shot); the thesis
gives no magnitudes (its vehicle is proprietary), so every magnitude is the config's. Normal
draws are truncated at ``TRUNCATION_SIGMAS`` (redrawn beyond it), so a relative sigma must stay
below ``1 / TRUNCATION_SIGMAS`` for a mass or a coefficient to keep its sign.

    name = "windy"                      # optional: the file stem
    description = "..."                 # optional
    scenario = "default"                # base scenario: a shipped name or a .toml path (relative
                                        # to this file), links/scenario.py: landing point, start
    vehicle = "space_rider_class"       # optional: vehicle name or .toml path (default: the scenario's)
    dof = 6                             # optional: 3, 4 or 6 (default: the scenario's)
    shots = 1000                        # default shot count (parafoil-mc run --shots overrides)

    [gnc]                               # optional: GncConfig keys (flightsw/config.py) over the
    h_final_m = 350.0                   # scenario's own [gnc] table

    [start]                             # all optional; the start is the scenario's plus a draw
    altitude_m = 600.0                  # overrides of the scenario's start (m, m, m, deg)
    north_sigma_m = 150.0               # 1-sigma of the start position about it (m)
    east_sigma_m = 150.0
    altitude_sigma_m = 30.0
    heading_sigma_deg = 30.0            # start air heading (deg)
    roll_sigma_deg = 2.0                # trimmed-glide attitude perturbation (deg)
    pitch_sigma_deg = 1.0
    velocity_sigma_mps = 0.5            # body-axis velocity perturbation, per axis (m/s)

    [mass]                              # all optional
    mass_sigma_rel = 0.05               # relative 1-sigma of the mass (-)
    com_sigma_m = 0.1                   # centre-of-mass shift along body x and z (m)
    inertia_sigma_rel = 0.1             # relative 1-sigma of each inertia entry (-)

    [aerodynamics]
    sigma_rel = 0.05                    # relative 1-sigma of every coefficient of eqs. (29)-(30)

    [sensors]                           # all optional
    noise_sigma_rel = 0.2               # each noise sigma of SensorNoise scaled by 1 + this * N(0, 1)
    gps_pos_bias_sigma_m = 1.0          # constant biases per flight, 1-sigma per axis
    gps_alt_bias_sigma_m = 2.0
    gps_vel_bias_sigma_mps = 0.02
    gyro_bias_sigma_deg_s = 0.05
    accel_bias_sigma_mps2 = 0.02
    attitude_bias_sigma_deg = 0.3
    baro_bias_sigma_hpa = 0.2
    radalt_bias_sigma_m = 0.3

    [wind]                              # the wind truth of each shot; all optional (default calm)
    speed_min_mps = 0.0                 # wind speed at the profile top, uniform in [min, max]
    speed_max_mps = 12.0
    ground_fraction_min = 0.4           # speed at the ground / speed at the top, uniform
    ground_fraction_max = 1.0
    veer_max_deg = 30.0                 # direction change from the ground to the top, uniform +-
    top_m = 3000.0                      # profile top above the landing point (m)
    layer_spacing_m = 250.0             # profile layers (m)
    shear_probability = 0.5             # MIL-F-8785C log shear below 300 m on with this probability
    turbulence = ["none", "light", "moderate"]   # Dryden levels, drawn with these weights
    turbulence_weights = [0.4, 0.4, 0.2]

    [faults]                            # optional: sensor faults every shot flies (links/scenario.py
    gps_dropouts = [[120.0, 5.0]]       # rows, at fixed flight times); each key given replaces the
                                        # base scenario's row list (gps_dropouts, gps_jumps,
                                        # radalt_spikes, radalt_invalid, gyro_bias_steps)

    [knowledge_error]                   # the uploaded table: truth plus a Gauss-Markov error in
    sigma_mps = 2.0                     # altitude (simulator/environment/wind.py:
    max_mps = 5.0                       # knowledge_error_profile), clipped to max_mps per layer
    correlation_m = 500.0
    spacing_m = 100.0

The wind direction is always drawn uniform over the compass (where the wind blows from at the
ground); the approach heading of the landing point is into that ground wind (the thesis'
landing-point frame: x into the ground wind). With ``speed_max_mps = 0`` there is no wind and the
approach heading is the scenario's.

Faults: a shot flies its scenario's sensor faults (those of the base scenario, or the
config's ``[faults]`` rows instead). A base scenario with faults that act on the launched
processes (``fsw_stalls``, ``kill_*_below_m``) is refused: an in-process shot has no process to
stop. Link faults (``[faults.sensor_link]``, ``[faults.ground_link]``, ``[faults.can]``) are
taken and cost nothing in-process: through them a lockstep flight is the flight without them,
bit for bit (tests/e2e/test_faults.py), so the shot is that flight.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from flightsw.config import ConfigError, GncConfig
from links.scenario import (
    FAULT_ROWS,
    KILL_KEYS,
    START_ALTITUDE_MAX_AMSL_M,
    START_DISTANCE_MAX_M,
    START_HEIGHT_MIN_M,
    TURBULENCE_LEVELS,
    VEHICLE_DOF,
    Scenario,
    ScenarioError,
    fault_rows,
)
from links.scenario import load as load_scenario
from links.textfile import TextFileError, read_text, shipped_or_path
from links.wind_table import MAX_LAYERS, MAX_WIND_SPEED_MPS
from simulator.vehicles.loader import VehicleFileError, load_vehicle
from simulator.vehicles.params import VehicleParams

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
"""Folder of the shipped campaign configs."""
TRUNCATION_SIGMAS = 3.0
"""Normal draws beyond this many sigmas are redrawn (-)."""
SHOTS_MAX = 10_000_000
"""Most shots one campaign may ask for."""
VELOCITY_SIGMA_MAX_MPS = 3.0
"""Largest 1-sigma of the start's body-axis velocity perturbation (m/s): 3 sigma stays well
below the trim airspeed (about 16 m/s), so the start is a glide, not a stall."""
ATTITUDE_SIGMA_MAX_DEG = 10.0
"""Largest 1-sigma of the start's roll and pitch perturbation (deg)."""
HEADING_SIGMA_MAX_DEG = 180.0
"""Largest 1-sigma of the start heading (deg)."""
COM_SIGMA_MAX_M = 2.0
"""Largest 1-sigma of the centre-of-mass shift (m; the Space-Rider-class canopy flies about
20 m above the payload, a 6 m shift at 3 sigma is already a different vehicle)."""
CORRELATION_MIN_M = 1.0
"""Shortest correlation length of the table's knowledge error (m)."""


class CampaignConfigError(ValueError):
    """The campaign config is malformed; the message names the file and the key."""


@dataclass(frozen=True)
class StartDispersion:
    """1-sigma of the start about the scenario's (m, deg, m/s)."""

    north_sigma_m: float = 0.0
    east_sigma_m: float = 0.0
    altitude_sigma_m: float = 0.0
    heading_sigma_deg: float = 0.0
    roll_sigma_deg: float = 0.0
    pitch_sigma_deg: float = 0.0
    velocity_sigma_mps: float = 0.0


@dataclass(frozen=True)
class MassDispersion:
    mass_sigma_rel: float = 0.0
    """Relative 1-sigma of the mass (-)."""
    com_sigma_m: float = 0.0
    """1-sigma of the centre-of-mass shift along body x and along body z (m)."""
    inertia_sigma_rel: float = 0.0
    """Relative 1-sigma of each of ixx, iyy, izz, ixz (-)."""


@dataclass(frozen=True)
class AeroDispersion:
    sigma_rel: float = 0.0
    """Relative 1-sigma of every aerodynamic coefficient of eqs. (29)-(30) (-)."""


@dataclass(frozen=True)
class SensorDispersion:
    noise_sigma_rel: float = 0.0
    """Each noise sigma of ``SensorNoise`` scaled by ``1 + noise_sigma_rel * z`` (-)."""
    gps_pos_bias_sigma_m: float = 0.0
    gps_alt_bias_sigma_m: float = 0.0
    gps_vel_bias_sigma_mps: float = 0.0
    gyro_bias_sigma_deg_s: float = 0.0
    accel_bias_sigma_mps2: float = 0.0
    attitude_bias_sigma_deg: float = 0.0
    baro_bias_sigma_hpa: float = 0.0
    radalt_bias_sigma_m: float = 0.0


@dataclass(frozen=True)
class WindDispersion:
    speed_min_mps: float = 0.0
    speed_max_mps: float = 0.0
    """Wind speed at ``top_m``, uniform in [min, max] (m/s); 0 and 0: no wind."""
    ground_fraction_min: float = 1.0
    ground_fraction_max: float = 1.0
    """Speed at the ground over speed at the top, uniform in [min, max] (-); linear in between."""
    veer_max_deg: float = 0.0
    """Direction change from the ground to the top, uniform in [-veer, veer] (deg), linear in height."""
    top_m: float = 3000.0
    """Top of the drawn profile above the landing point (m); held constant above it."""
    layer_spacing_m: float = 250.0
    shear_probability: float = 0.0
    """MIL-F-8785C log shear below 300 m is on with this probability (-)."""
    turbulence: tuple[str, ...] = ("none",)
    turbulence_weights: tuple[float, ...] = (1.0,)


@dataclass(frozen=True)
class KnowledgeErrorDispersion:
    sigma_mps: float = 0.0
    """1-sigma of the Gauss-Markov error per horizontal axis (m/s)."""
    max_mps: float = 0.0
    """The error's horizontal magnitude is clipped to this per layer (m/s)."""
    correlation_m: float = 500.0
    """Correlation length of the error in altitude (m)."""
    spacing_m: float = 100.0
    """Layer spacing of the uploaded table (m)."""


@dataclass(frozen=True)
class CampaignConfig:
    """A loaded, validated campaign config (see the module doc for the file)."""

    path: Path
    text: str
    """The file's text, as read (what ``sha256`` hashes and a campaign folder keeps)."""
    name: str
    description: str
    shots: int
    scenario: Scenario
    """The base scenario with the config's start overrides applied."""
    vehicle: VehicleParams
    vehicle_source: str
    """Where the vehicle came from: a shipped name or a file path."""
    gnc: GncConfig
    gnc_table: tuple[tuple[str, int | float], ...]
    """The scenario's [gnc] with the config's [gnc] over it, as flown."""
    start: StartDispersion
    mass: MassDispersion
    aero: AeroDispersion
    sensors: SensorDispersion
    wind: WindDispersion
    knowledge: KnowledgeErrorDispersion

    @property
    def sha256(self) -> str:
        """SHA-256 of the config text (hex)."""
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    def input_files(self) -> dict[str, str]:
        """SHA-256 (hex) of the other files a shot depends on: the scenario and vehicle files."""
        out = {"scenario": _file_sha256(self.scenario.path)}
        vehicle = Path(self.vehicle_source)
        if vehicle.suffix == ".toml":
            out["vehicle"] = _file_sha256(vehicle)
        else:
            from simulator.vehicles.loader import vehicle_path

            out["vehicle"] = _file_sha256(vehicle_path(self.vehicle_source))
        return out


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ---------------------------------------------------------------------------------------------- schema

_FLOAT, _INT, _STR, _BOOL, _STRS, _FLOATS = "number", "integer", "string", "boolean", "list of strings", "list of numbers"

_TOP: dict[str, str] = {"name": _STR, "description": _STR, "scenario": _STR, "vehicle": _STR, "dof": _INT,
                        "shots": _INT}
_START_OVERRIDES = ("north_m", "east_m", "altitude_m", "heading_deg")
_TABLES: dict[str, dict[str, str]] = {
    "start": {**{k: _FLOAT for k in _START_OVERRIDES}, **{f.name: _FLOAT for f in fields(StartDispersion)}},
    "mass": {f.name: _FLOAT for f in fields(MassDispersion)},
    "aerodynamics": {f.name: _FLOAT for f in fields(AeroDispersion)},
    "sensors": {f.name: _FLOAT for f in fields(SensorDispersion)},
    "wind": {**{f.name: _FLOAT for f in fields(WindDispersion)}, "turbulence": _STRS, "turbulence_weights": _FLOATS},
    "knowledge_error": {f.name: _FLOAT for f in fields(KnowledgeErrorDispersion)},
    "gnc": {},
    "faults": {},
}
"""Table -> key -> kind (``[gnc]`` is checked by flightsw/config.py's GncConfig.from_mapping,
``[faults]`` by links/scenario.py's fault_rows)."""
SHOT_FAULT_ROWS = tuple(key for key in FAULT_ROWS if key != "fsw_stalls")
"""The ``[faults]`` rows a shot flies in-process (what the simulator's sensors report)."""
PROCESS_FAULTS = ("fsw_stalls", *KILL_KEYS)
"""Scenario faults that act on launched processes: refused in a campaign's base scenario."""


def resolve(name_or_path: str | Path) -> Path:
    """A shipped config name (file stem of ``CONFIG_DIR``) or a path to a TOML file."""
    try:
        return shipped_or_path(name_or_path, CONFIG_DIR, "campaign config")
    except TextFileError as exc:
        raise CampaignConfigError(str(exc)) from None


def load(name_or_path: str | Path) -> CampaignConfig:
    """Read and validate a campaign config (CampaignConfigError naming the file and the key)."""
    path = resolve(name_or_path)
    try:
        text = read_text(path, "a campaign TOML file")
    except TextFileError as exc:
        raise CampaignConfigError(str(exc)) from None
    return parse(text, path)


def _value(path: Path, key: str, value: Any, kind: str) -> Any:
    def bad() -> CampaignConfigError:
        return CampaignConfigError(f"{path}: {key} must be a {kind}, got {value!r}")

    if kind == _FLOAT:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad()
        try:
            value = float(value)
        except OverflowError:
            raise bad() from None
        if not math.isfinite(value):
            raise CampaignConfigError(f"{path}: {key} must be a finite number, got {value!r}")
        return value
    if kind == _INT:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad()
        return value
    if kind == _STR:
        if not isinstance(value, str):
            raise bad()
        return value
    if kind == _STRS:
        if not isinstance(value, list) or not value:
            raise CampaignConfigError(f"{path}: {key} must be a non-empty list of strings, got {value!r}")
        return tuple(_value(path, f"{key}[{i}]", v, _STR) for i, v in enumerate(value))
    if kind == _FLOATS:
        if not isinstance(value, list) or not value:
            raise CampaignConfigError(f"{path}: {key} must be a non-empty list of numbers, got {value!r}")
        return tuple(_value(path, f"{key}[{i}]", v, _FLOAT) for i, v in enumerate(value))
    raise AssertionError(kind)


def _at_least(path: Path, key: str, value: float, low: float, unit: str = "") -> None:
    if value < low:
        unit = f" {unit}" if unit else ""
        raise CampaignConfigError(f"{path}: {key} = {value!r}{unit} must be at least {low:g}{unit}")


def _within(path: Path, key: str, value: float, low: float, high: float, unit: str = "", why: str = "") -> None:
    if not low <= value <= high:
        unit = f" {unit}" if unit else ""
        raise CampaignConfigError(f"{path}: {key} = {value!r}{unit} is outside [{low:g}, {high:g}]{unit}{why}")


def _check_order(path: Path, table: str, low_key: str, high_key: str, values: dict[str, float]) -> None:
    if values[low_key] > values[high_key]:
        raise CampaignConfigError(f"{path}: {table}.{low_key} = {values[low_key]!r} is above "
                                  f"{table}.{high_key} = {values[high_key]!r} (min > max)")


def parse(text: str, path: Path) -> CampaignConfig:
    """Validate the campaign config ``text`` read from ``path`` (relative paths inside it are
    resolved against ``path``'s folder). CampaignConfigError naming ``path`` and the key."""
    path = Path(path)
    try:
        data = tomllib.loads(text)
    except ValueError as exc:
        raise CampaignConfigError(f"{path}: not valid TOML: {exc}") from None
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    unknown = sorted(set(top) - set(_TOP)) + sorted(f"[{t}]" for t in set(tables) - set(_TABLES))
    if unknown:
        raise CampaignConfigError(f"{path}: unknown key(s) {', '.join(unknown)} (known: {', '.join(_TOP)}, "
                                  f"tables {', '.join(f'[{t}]' for t in _TABLES)})")
    if "scenario" not in top:
        raise CampaignConfigError(f"{path}: missing key scenario (the base scenario: a shipped name or a .toml path)")
    values = {k: _value(path, k, v, _TOP[k]) for k, v in top.items()}

    shots = values.get("shots", 1000)
    _within(path, "shots", shots, 1, SHOTS_MAX)
    scenario = _base_scenario(path, values["scenario"])
    dof = values.get("dof", scenario.dof)
    if dof not in VEHICLE_DOF:
        raise CampaignConfigError(f"{path}: dof = {dof} is not one of {', '.join(map(str, VEHICLE_DOF))}")
    vehicle_source = values.get("vehicle", scenario.model)
    vehicle = _vehicle(path, vehicle_source)

    parsed: dict[str, dict[str, Any]] = {}
    for table, schema in _TABLES.items():
        if table in ("gnc", "faults"):
            continue
        given = tables.get(table, {})
        bad = sorted(set(given) - set(schema))
        if bad:
            raise CampaignConfigError(f"{path}: unknown key(s) in [{table}]: {', '.join(bad)} "
                                      f"(known: {', '.join(schema)})")
        parsed[table] = {k: _value(path, f"{table}.{k}", v, schema[k]) for k, v in given.items()}

    start_values = parsed["start"]
    overrides = {k: start_values.pop(k) for k in _START_OVERRIDES if k in start_values}
    scenario = _with_start(path, scenario, overrides)
    scenario = replace(scenario, model=Path(vehicle_source).stem, dof=dof, **_faults(path, tables.get("faults", {})))

    start = StartDispersion(**start_values)
    mass = MassDispersion(**parsed["mass"])
    aero = AeroDispersion(**parsed["aerodynamics"])
    sensors = SensorDispersion(**parsed["sensors"])
    wind = WindDispersion(**parsed["wind"])
    knowledge = KnowledgeErrorDispersion(**parsed["knowledge_error"])
    _check_start(path, start, scenario)
    _check_mass_aero_sensors(path, mass, aero, sensors)
    _check_wind(path, wind, knowledge)

    gnc_given = tables.get("gnc", {})
    try:
        GncConfig.from_mapping(dict(scenario.gnc), where=f"{scenario.path}: gnc")
    except ConfigError as exc:
        raise CampaignConfigError(f"{path}: scenario {values['scenario']!r}: {exc}") from None
    merged = {**dict(scenario.gnc), **gnc_given}
    try:
        gnc = GncConfig.from_mapping(merged, where=f"{path}: gnc")
    except ConfigError as exc:
        raise CampaignConfigError(str(exc)) from None

    return CampaignConfig(
        path=path, text=text, name=values.get("name", path.stem), description=values.get("description", ""),
        shots=shots, scenario=scenario, vehicle=vehicle, vehicle_source=str(vehicle_source), gnc=gnc,
        gnc_table=tuple(merged.items()), start=start, mass=mass, aero=aero, sensors=sensors, wind=wind,
        knowledge=knowledge)


def _relative(path: Path, name_or_path: str) -> str:
    """A .toml path given relative to the config file, resolved against its folder."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" and not candidate.is_absolute():
        return str(path.resolve().parent / candidate)
    return name_or_path


def _base_scenario(path: Path, name_or_path: str) -> Scenario:
    try:
        scn = load_scenario(_relative(path, name_or_path))
    except ScenarioError as exc:
        raise CampaignConfigError(f"{path}: scenario {name_or_path!r}: {exc}") from None
    for name in PROCESS_FAULTS:
        if getattr(scn, name) not in (None, ()):
            raise CampaignConfigError(f"{path}: scenario {name_or_path!r}: [faults] {name} acts on the launched "
                                      "processes; an in-process shot has none to stop (fly it with parafoil-gcs launch)")
    return scn


def _faults(path: Path, given: dict) -> dict[str, tuple]:
    """The config's ``[faults]`` rows (each replaces the base scenario's list of that key)."""
    bad = sorted(set(given) - set(SHOT_FAULT_ROWS))
    if bad:
        raise CampaignConfigError(f"{path}: unknown key(s) in [faults]: {', '.join(bad)} "
                                  f"(known: {', '.join(SHOT_FAULT_ROWS)})")
    try:
        return {key: fault_rows(path, given, key) for key in given}
    except ScenarioError as exc:
        raise CampaignConfigError(str(exc)) from None


def _vehicle(path: Path, name_or_path: str) -> VehicleParams:
    try:
        return load_vehicle(_relative(path, name_or_path))
    except (VehicleFileError, OSError) as exc:
        raise CampaignConfigError(f"{path}: vehicle {name_or_path!r}: {exc}") from None


def _with_start(path: Path, scn: Scenario, overrides: dict[str, float]) -> Scenario:
    north, east, down = scn.start_ned_m
    north, east = overrides.get("north_m", north), overrides.get("east_m", east)
    altitude = overrides.get("altitude_m", -down)
    heading = overrides.get("heading_deg", scn.start_heading_deg)
    ceiling = START_ALTITUDE_MAX_AMSL_M - scn.landing_point.alt_m
    _within(path, "start.altitude_m", altitude, START_HEIGHT_MIN_M, ceiling, "m", " above the landing point")
    _within(path, "start.heading_deg", heading, -360.0, 360.0, "deg")
    for key, value in (("start.north_m", north), ("start.east_m", east)):
        _within(path, key, value, -START_DISTANCE_MAX_M, START_DISTANCE_MAX_M, "m")
    return replace(scn, start_ned_m=(north, east, -altitude), start_heading_deg=heading)


def _check_start(path: Path, start: StartDispersion, scn: Scenario) -> None:
    for f in fields(start):
        _at_least(path, f"start.{f.name}", getattr(start, f.name), 0.0)
    _within(path, "start.heading_sigma_deg", start.heading_sigma_deg, 0.0, HEADING_SIGMA_MAX_DEG, "deg")
    for key in ("roll_sigma_deg", "pitch_sigma_deg"):
        _within(path, f"start.{key}", getattr(start, key), 0.0, ATTITUDE_SIGMA_MAX_DEG, "deg")
    _within(path, "start.velocity_sigma_mps", start.velocity_sigma_mps, 0.0, VELOCITY_SIGMA_MAX_MPS, "m/s")
    altitude = -scn.start_ned_m[2]
    lowest = altitude - TRUNCATION_SIGMAS * start.altitude_sigma_m
    if lowest < START_HEIGHT_MIN_M:
        raise CampaignConfigError(
            f"{path}: start.altitude_sigma_m = {start.altitude_sigma_m!r} m lets a start {TRUNCATION_SIGMAS:g} sigma "
            f"low fall to {lowest:.1f} m, below the lowest start ({START_HEIGHT_MIN_M:g} m above the landing point)")


def _check_relative(path: Path, key: str, value: float) -> None:
    high = 1.0 / TRUNCATION_SIGMAS
    if not 0.0 <= value < high:
        raise CampaignConfigError(f"{path}: {key} = {value!r} must be within [0, {high:.4g}) (a relative sigma: "
                                  f"{TRUNCATION_SIGMAS:g} sigma must not flip the sign of the value)")


def _check_mass_aero_sensors(path: Path, mass: MassDispersion, aero: AeroDispersion, sensors: SensorDispersion) -> None:
    _check_relative(path, "mass.mass_sigma_rel", mass.mass_sigma_rel)
    _check_relative(path, "mass.inertia_sigma_rel", mass.inertia_sigma_rel)
    _within(path, "mass.com_sigma_m", mass.com_sigma_m, 0.0, COM_SIGMA_MAX_M, "m")
    _check_relative(path, "aerodynamics.sigma_rel", aero.sigma_rel)
    _check_relative(path, "sensors.noise_sigma_rel", sensors.noise_sigma_rel)
    for f in fields(sensors):
        _at_least(path, f"sensors.{f.name}", getattr(sensors, f.name), 0.0)


def _check_wind(path: Path, wind: WindDispersion, knowledge: KnowledgeErrorDispersion) -> None:
    w = {f.name: getattr(wind, f.name) for f in fields(wind)}
    for key in ("speed_min_mps", "speed_max_mps", "veer_max_deg"):
        _at_least(path, f"wind.{key}", w[key], 0.0)
    _check_order(path, "wind", "speed_min_mps", "speed_max_mps", w)
    for key in ("ground_fraction_min", "ground_fraction_max", "shear_probability"):
        _within(path, f"wind.{key}", w[key], 0.0, 1.0)
    _check_order(path, "wind", "ground_fraction_min", "ground_fraction_max", w)
    _within(path, "wind.veer_max_deg", wind.veer_max_deg, 0.0, 180.0, "deg")
    if wind.top_m <= 0.0:
        raise CampaignConfigError(f"{path}: wind.top_m = {wind.top_m!r} m must be positive")
    if wind.layer_spacing_m <= 0.0:
        raise CampaignConfigError(f"{path}: wind.layer_spacing_m = {wind.layer_spacing_m!r} m must be positive")
    if wind.top_m / wind.layer_spacing_m + 1 > MAX_LAYERS:
        raise CampaignConfigError(f"{path}: wind.layer_spacing_m = {wind.layer_spacing_m!r} m gives more than "
                                  f"{MAX_LAYERS} layers up to wind.top_m = {wind.top_m!r} m")
    for i, level in enumerate(wind.turbulence):
        if level not in TURBULENCE_LEVELS:
            raise CampaignConfigError(f"{path}: wind.turbulence[{i}] = {level!r} is not one of "
                                      f"{', '.join(TURBULENCE_LEVELS)}")
    if len(wind.turbulence_weights) != len(wind.turbulence):
        raise CampaignConfigError(f"{path}: wind.turbulence_weights has {len(wind.turbulence_weights)} entries, "
                                  f"wind.turbulence {len(wind.turbulence)}: one weight per level")
    for i, weight in enumerate(wind.turbulence_weights):
        _at_least(path, f"wind.turbulence_weights[{i}]", weight, 0.0)
    if sum(wind.turbulence_weights) <= 0.0:
        raise CampaignConfigError(f"{path}: wind.turbulence_weights must not all be zero")
    k = knowledge
    for key in ("sigma_mps", "max_mps"):
        _at_least(path, f"knowledge_error.{key}", getattr(k, key), 0.0, "m/s")
    _at_least(path, "knowledge_error.correlation_m", k.correlation_m, CORRELATION_MIN_M, "m")
    if k.spacing_m <= 0.0:
        raise CampaignConfigError(f"{path}: knowledge_error.spacing_m = {k.spacing_m!r} m must be positive")
    if wind.top_m / k.spacing_m + 2 > MAX_LAYERS:
        raise CampaignConfigError(f"{path}: knowledge_error.spacing_m = {k.spacing_m!r} m gives more than "
                                  f"{MAX_LAYERS} table layers (the uplink's limit) up to wind.top_m = {wind.top_m!r} m")
    if wind.speed_max_mps + k.max_mps > MAX_WIND_SPEED_MPS:
        raise CampaignConfigError(f"{path}: wind.speed_max_mps + knowledge_error.max_mps = "
                                  f"{wind.speed_max_mps + k.max_mps:g} m/s exceeds the uplink's "
                                  f"{MAX_WIND_SPEED_MPS:g} m/s")
