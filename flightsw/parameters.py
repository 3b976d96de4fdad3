"""The GNC configuration as MAVLink parameters (pure): names, values, and a validated set.

Every :class:`~flightsw.config.GncConfig` field is a parameter, in the field order (its index
in PARAM_VALUE). Its id is the field name in capitals when that fits MAVLink's 16 characters,
else the short name of :data:`SHORT_IDS`. Values travel as float32, the way ArduPilot encodes
them (``MAV_PARAM_TYPE_INT32`` for the integer fields, their value cast to float: exact below
2^24; ``MAV_PARAM_TYPE_REAL32`` for the others).

A set (:func:`set_param`) is validated as the ``--gnc`` file is (``GncConfig.from_mapping``, the
cross-field rules included) and refused with the reason. Most parameters are live: the cores
read them each time they use them, so the new value holds from the next frame (the frame
cores) or the next guidance cycle (the guidance cores; flightsw/pgnc.py ``Pgnc.reconfigure``).
Those of :data:`AT_START` shape what the cores are built as (rates, the tracker and the filter
chosen, the trackers' gains, the air-data filter's priors): a set is kept (in the store) and
applies at the next start of the flight software, as PX4 and ArduPilot mark their
reboot-required parameters. The table of all of them, with units and what they do, is
``flightsw/PARAMETERS.md`` (``parafoil-fsw params``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from flightsw.config import ConfigError, GncConfig

PARAM_ID_LEN = 16
"""MAVLink's param_id: at most this many characters."""
PARAM_TYPE_INT32, PARAM_TYPE_REAL32 = 6, 9
"""MAV_PARAM_TYPE_INT32 and _REAL32 (common.xml; tests/flightsw/test_parameters.py checks them)."""

SHORT_IDS = {
    "guidance_budget_ms": "GUID_BUDGET_MS",
    "nav_brake_airspeed": "NAV_BRAKE_AIRSPD",
    "failure_injection": "FAILURE_INJECT",
    "hdr_per_delta_a_deg_s": "HDR_PER_DA_DEG_S",
    "wind_bias_correlation_m": "WIND_BIAS_CORR_M",
    "loiter_enter_radii": "LOIT_ENTER_RADII",
    "trim_rate_max_deg_s": "TRIM_RATE_MAX",
    "trim_roll_max_deg": "TRIM_ROLL_MAX",
    "h_waypoints_min_m": "H_WAYPOINTS_MIN",
    "loiter_exit_margin_m": "LOIT_EXIT_MARG_M",
    "terminal_guidance": "TERM_GUIDANCE",
    "terguid_excess_max_m": "TERGUID_EXCESS_M",
    "terminal_time_margin": "TERM_TIME_MARGIN",
    "terminal_time_margin_low": "TERM_MARGIN_LOW",
    "terminal_time_margin_low_still": "TERM_MARGIN_STL",
    "terminal_time_margin_calm_mps": "TERM_MARGIN_CALM",
    "terguid_final_leg": "TERGUID_FIN_LEG",
    "guidance_fallback": "GUID_FALLBACK",
    "fallback_margin_guard_s": "FALLBK_MARGIN_S",
    "fallback_margin_floor_mps": "FALLBK_FLOOR_MPS",
    "fallback_loiter_radii": "FALLBK_LOITER_R",
    "final_corrections": "FINAL_CORR",
    "suboptimal_trg_thrs": "SUBOPT_TRG_THRS",
    "fc_lateral_lookahead_m": "FC_LAT_LOOKAHEAD",
    "fc_intercept_max_deg": "FC_INTERCEPT_MAX",
    "fc_airspeed_per_delta_s_mps": "FC_AS_PER_DS_MPS",
    "preflare_delta_a_max": "PREFLARE_DA_MAX",
    "transition_confirm_frames": "TRANS_CONFIRM_FR",
    "sample_lead_max_s": "SAMPLE_LEAD_MAX",
    "gps_speed_max_mps": "GPS_SPEED_MAX",
    "gps_jump_tolerance_m": "GPS_JUMP_TOL_M",
    "gps_velocity_change_max_mps": "GPS_VEL_CHG_MAX",
    "gps_jump_reanchor": "GPS_JUMP_REANCH",
    "pressure_range_hpa": "PRESS_RANGE_HPA",
    "quat_norm_tolerance": "QUAT_NORM_TOL",
    "radalt_range_max_m": "RADALT_RANGE_MAX",
    "radalt_gps_tolerance_m": "RADALT_GPS_TOL_M",
    "radalt_gps_tolerance_fraction": "RADALT_GPS_TOLFR",
    "sink_plan_band_mps": "SINK_PLAN_BAND",
    "sink_still_air_rms_mps": "SINK_STILL_RMS",
    "sink_plan_band_still_mps": "SINK_BAND_STILL",
}
"""Parameter ids of the fields whose names do not fit 16 characters."""

AT_START = frozenset({
    "guidance_divider", "guidance_budget_ms",            # the task table's rates and budgets
    "nav_filter", "nav_air_data",                        # which navigation is built
    "airspeed_mps", "sink_mps", "sink_per_hdr_m",        # the air-data filter's priors (built at its reset)
    "wind_bias_correlation_m",
    "terminal_guidance", "guidance_fallback",            # whether and how terminal guidance is built
    "fallback_margin_guard_s", "fallback_margin_floor_mps", "fallback_loiter_radii",
    "tracker", "tracker_hdr", "tracker_model",           # which tracker, on which model
    "hdr_per_delta_a_deg_s", "t_hdr_s",                  # the trackers' model and gains
})
"""Parameters that apply at the next start of the flight software (kept in the store)."""

_UNITS = (("_per_s", "1/s"), ("_deg_s", "deg/s"), ("_rad_s", "rad/s"), ("_mps2", "m/s^2"), ("_mps", "m/s"), ("_hpa", "hPa"),
          ("_ms", "ms"), ("_deg", "deg"), ("_m", "m"), ("_s", "s"), ("_radii", "radii"),
          ("_frames", "frames"))
"""Unit of a field from its name's suffix (the house rule: names carry their unit)."""


class ParamError(ValueError):
    """A PARAM_SET refused; the message is the reason, for the operator."""


@dataclass(frozen=True, slots=True)
class Param:
    field: str
    """The GncConfig field."""
    param_id: str
    index: int
    is_int: bool
    unit: str

    @property
    def param_type(self) -> int:
        return PARAM_TYPE_INT32 if self.is_int else PARAM_TYPE_REAL32

    @property
    def at_start(self) -> bool:
        return self.field in AT_START


def _unit(name: str) -> str:
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return "-"


def _params() -> tuple[Param, ...]:
    defaults = GncConfig()
    return tuple(Param(f.name, SHORT_IDS.get(f.name, f.name.upper()), k, isinstance(getattr(defaults, f.name), int),
                       _unit(f.name))
                 for k, f in enumerate(dataclasses.fields(GncConfig)))


PARAMS = _params()
"""Every parameter, in index order."""
BY_ID = {p.param_id: p for p in PARAMS}
BY_FIELD = {p.field: p for p in PARAMS}


def value_of(config: GncConfig, p: Param) -> float:
    """The parameter's value as PARAM_VALUE carries it (float32-representable float)."""
    return float(getattr(config, p.field))


def lookup(param_id: str) -> Param:
    """The parameter of an id from the wire (NUL padding stripped, any case); ParamError if none."""
    name = param_id.rstrip("\x00").strip().upper()
    try:
        return BY_ID[name]
    except KeyError:
        raise ParamError(f"{name}: no such parameter") from None


def fields_of(config: GncConfig) -> dict[str, float]:
    """Every field of ``config``, by name."""
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(GncConfig)}


def with_field(config: GncConfig, field: str, value) -> GncConfig:
    """``config`` with one field changed, validated whole; ParamError with the reason otherwise."""
    try:
        return GncConfig.from_mapping({**fields_of(config), field: value}, where="gnc")
    except ConfigError as exc:
        reason = str(exc).removeprefix(f"gnc.{field}: ").removeprefix("gnc.")
        raise ParamError(f"{BY_FIELD[field].param_id}: {reason}") from None


def set_param(config: GncConfig, param_id: str, value: float) -> tuple[GncConfig, Param]:
    """``config`` with the parameter set to ``value`` (validated as a --gnc file is); ParamError
    with the reason otherwise. An integer parameter takes only whole values."""
    p = lookup(param_id)
    if not math.isfinite(value):
        raise ParamError(f"{p.param_id}: {value!r} is not a finite number")
    if p.is_int:
        if value != int(value):
            raise ParamError(f"{p.param_id}: {value!r} is not an integer")
        value = int(value)
    return with_field(config, p.field, value), p


def overrides(config: GncConfig, base: GncConfig) -> dict[str, float]:
    """The fields of ``config`` that differ from ``base`` (what the store keeps of the sets)."""
    mine, theirs = fields_of(config), fields_of(base)
    return {name: value for name, value in mine.items() if value != theirs[name]}
