"""PGUI's typed interface: what every guidance law takes and returns, and the wind drift.

The simple approach (flightsw/guidance/simple.py) and the direct-method TERGUID logic
(flightsw/guidance/terminal.py) both return GuidanceOutput, which PCON tracks at 25 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsw.modes.submode import Submode
from links.messages import NavState
from links.wind_table import WindTable

DRIFT_STEP_M = 25.0
"""Altitude step of the wind-drift integration (m)."""


@dataclass(frozen=True, slots=True)
class GuidanceInput:
    nav: NavState
    submode: Submode
    approach_heading_rad: float
    wind_table: WindTable
    landing_alt_m: float = 0.0
    """Altitude of the landing point above mean sea level (m): the air density of the descent."""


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


IDLE = GuidanceOutput(0.0, 0.0, None, 0.0, (0.0, 0.0), float("nan"), float("nan"), (0.0, 0.0), ())


def wind_bias_ne_mps(nav: NavState) -> tuple[float, float]:
    """Estimated minus uplinked wind at the vehicle (m/s): the table's knowledge error here,
    assumed to hold over the rest of the descent."""
    return (nav.wind_ne_mps[0] - nav.wind_table_ne_mps[0], nav.wind_ne_mps[1] - nav.wind_table_ne_mps[1])


def wind_drift_ne_m(table: WindTable, height_m: float, sink_mps: float,
                    bias_ne_mps: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """Drift over the remaining descent, integral of (wind(h) + bias) dh / sink from 0 to height (m)."""
    if height_m <= 0.0:
        return (0.0, 0.0)
    dn = bias_ne_mps[0] * height_m / sink_mps
    de = bias_ne_mps[1] * height_m / sink_mps
    if not table.layers:
        return (dn, de)
    steps = max(1, math.ceil(height_m / DRIFT_STEP_M))
    dh = height_m / steps
    for i in range(steps):
        wn, we = table.wind_ne_mps((i + 0.5) * dh)
        dn += wn * dh / sink_mps
        de += we * dh / sink_mps
    return (dn, de)
