"""PGUI's typed interface: what every guidance law takes and returns, and the wind knowledge error.

The simple approach (flightsw/guidance/simple.py) and the direct-method TERGUID logic
(flightsw/guidance/terminal.py) both return GuidanceOutput, which PCON tracks at 25 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsw.guidance.plan import Plan
from flightsw.guidance.problem import PolygonZone
from flightsw.modes.submode import Submode
from links.messages import NavState
from links.wind_table import WindTable


@dataclass(frozen=True, slots=True)
class GuidanceInput:
    nav: NavState
    submode: Submode
    approach_heading_rad: float
    wind_table: WindTable
    landing_alt_m: float = 0.0
    """Altitude of the landing point above mean sea level (m): the air density of the descent."""
    no_fly_zones: tuple[PolygonZone, ...] = ()
    """The uplinked no-fly zones, landing-point NED (m), grown by ``GncConfig.nfz_margin_m``
    (flightsw/guidance/zones.py): the direct-method plans keep out of them."""


@dataclass(frozen=True, slots=True)
class GuidanceOutput:
    hdg_cmd_rad: float
    """Air-heading command (rad from north); NaN when pursuing ``target_ne_m``."""
    hdr_ff_rad_s: float
    """Heading-rate feed-forward (rad/s, positive right)."""
    target_ne_m: tuple[float, float] | None
    """Point to pursue (air frame of ``t_plan_s``, landing-point NED, m), or None."""
    t_plan_s: float
    """Time the plan was made; the air frame drifts with ``wind_ne_mps`` from then on (s)."""
    wind_ne_mps: tuple[float, float]
    energy_excess_m: float
    """Air path available minus needed (m)."""
    dist_to_aim_m: float
    aim_ne_m: tuple[float, float]
    """Aim point in the air frame, relative to the current air position origin (m)."""
    planned_path_ne_m: tuple[tuple[float, float], ...]
    """Planned air path, coarse samples, landing-point NED (m) (for telemetry)."""
    drift_ne_m: tuple[float, float] = (0.0, 0.0)
    """Wind drift over the remaining descent from the cycle's state (m): the uplinked table plus
    the knowledge error, through the ISA fall time (wind_frame.descent_drift_ne_m, the one drift
    function). The simple approach and Point-to-Target aim at minus it; TERGUID solves with the
    same function at its maneuver time. For telemetry: the ground sees the wind the guidance uses."""
    plan: Plan | None = None
    """The TERGUID plan in force when one is followed (not in the backup): its heading and
    heading-rate sequences on the control grid are what the trackers track (PCON)."""
    plan_tau_s: float = float("nan")
    """The vehicle's place on ``plan`` at ``t_plan_s`` (s of plan time, by progress along it);
    PCON advances it with the frame time between guidance cycles (idle cycles, section 6.3)."""
    delta_s_cmd: float = float("nan")
    """Symmetric deflection the guidance asks for (fraction of stroke; Final Corrections' brakes,
    flightsw/guidance/final.py); NaN: the submode's schedule (flightsw/control/heading.py)."""
    loiter_excess_m: float = float("nan")
    """WPACQ and LOITER: height to spare above the loiter's end (m): the height left after homing
    to the landing point's air position, minus h_ThrsE2T and ``loiter_exit_margin_m``; at or
    below 0 the waypoint phase ends (PMNG). NaN outside the waypoint phase."""
    reach_margin_m: float = float("nan")
    """WPACQ and LOITER: the reachability guard, air path the height allows minus the air path to
    the landing point's air position (the table plus the measured knowledge error) minus
    ``reach_reserve_m`` (m); below 0 the waypoint phase ends at once. NaN outside it."""
    orbit_clear: bool = True
    """HOMING and ENEMNG: the energy-management orbit (flightsw/guidance/simple.py) keeps out of
    every no-fly zone. False: the energy hold gives way (``GncConfig.terguid_excess_max_m``,
    PMNG) and TERGUID's plans, which go round the zones, take over as the thesis has it."""
    law: str = "simple law"
    """The law that made this output (telemetry: the label of the path in force): "simple law"
    (flightsw/guidance/simple.py), "plan" (the TERGUID plan in force, ``plan``), "backup"
    (TERGUID's Point-to-Target) or "final corrections" (flightsw/guidance/final.py)."""


IDLE = GuidanceOutput(0.0, 0.0, None, 0.0, (0.0, 0.0), float("nan"), float("nan"), (0.0, 0.0), ())


def wind_bias_ne_mps(nav: NavState) -> tuple[float, float]:
    """Estimated minus uplinked wind at the vehicle (m/s): the table's knowledge error here,
    assumed to hold over the rest of the descent."""
    return (nav.wind_ne_mps[0] - nav.wind_table_ne_mps[0], nav.wind_ne_mps[1] - nav.wind_table_ne_mps[1])



def bias_correlation_m(config) -> float:
    """The knowledge error's correlation length in height the guidance assumes (m):
    ``config.wind_bias_correlation_m``, 0 meaning infinite (the bias holds to the ground)."""
    return config.wind_bias_correlation_m if config.wind_bias_correlation_m > 0.0 else math.inf


def still_air(config, nav: NavState) -> bool:
    """The navigation finds the air vertically still: its ``sink_rough_mps`` below
    ``config.sink_still_air_rms_mps`` (False when either is 0 or NaN)."""
    return 0.0 < nav.sink_rough_mps < config.sink_still_air_rms_mps


def planning_air_data(config, nav: NavState, floor: bool = True) -> tuple[float, float]:
    """Sea-level (airspeed_mps, sink_mps) TERGUID plans with (``config`` a flightsw.config.GncConfig):
    each the navigation's estimate when ``config.nav_air_data`` is on and the navigation has one
    (finite, positive), else the configured ``airspeed_mps`` or ``sink_mps``; with
    ``config.sink_plan_floor``, the estimated sink only when it is faster than ``sink_mps`` by
    more than ``sink_plan_band_mps``, or by more than ``sink_plan_band_still_mps`` where the air
    is vertically still (:func:`still_air`; the config fields say why). ``floor`` False: the
    estimate as it is, for a prediction that must not lean either way (Final Corrections' brakes)."""
    airspeed, sink = config.airspeed_mps, config.sink_mps
    if config.nav_air_data:
        if math.isfinite(nav.airspeed_sl_mps) and nav.airspeed_sl_mps > 0.0:
            airspeed = nav.airspeed_sl_mps
        if math.isfinite(nav.sink_sl_mps) and nav.sink_sl_mps > 0.0:
            band = config.sink_plan_band_still_mps if still_air(config, nav) else config.sink_plan_band_mps
            faster = nav.sink_sl_mps > sink + band
            sink = nav.sink_sl_mps if faster or not (floor and config.sink_plan_floor) else sink
    return airspeed, sink
