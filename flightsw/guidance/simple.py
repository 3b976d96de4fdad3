"""PGUI, simple version: homing, energy management and a Dubins final approach in the air.

Planning happens in the wind-fixed (air) frame of thesis section 4.4.2: the vehicle will
drift with the air by D(h) = integral of wind / sink over the remaining descent, so it aims
its air path at the landing point minus that drift. The approach is a curvature-bounded
(Dubins) path to a final-approach fix ``final_leg_m`` before the aim point on the approach
heading, then straight in. Energy: the air path still available is airspeed * time to go;
while it exceeds the needed path by more than the margin the vehicle homes and then
circles (ENEMNG); once it does not, it commits (TERGUID) and follows the path by pure
pursuit of a look-ahead point. Runs at 2.5 Hz; the heading loop in PCON runs at 25 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsw.config import GncConfig
from flightsw.guidance.dubins import lengthened_path, shortest_path
from flightsw.modes.submode import Submode, angle_diff_rad
from links.messages import NavState
from links.wind_table import WindTable

DRIFT_STEP_M = 25.0
"""Altitude step of the wind-drift integration (m)."""
ON_FINAL_CROSS_TRACK_M = 40.0
"""Within this distance of the final line, heading within ON_FINAL_HDG_DEG, the vehicle
follows the final line itself instead of the planned path (m)."""
ON_FINAL_HDG_DEG = 30.0
LOITER_BEHIND_AIM_RADII = 2.0
"""Centre of the energy-management orbit, this many planning turn radii before the aim
point on the approach line (-)."""
LENGTHEN_SCAN_POINTS = 65
"""Scan resolution of the lengthened-path search (fewer points, shorter guidance slot)."""
PATH_SAMPLES = 24
"""Points of the planned path kept for telemetry."""


@dataclass(frozen=True, slots=True)
class GuidanceInput:
    nav: NavState
    submode: Submode
    approach_heading_rad: float
    wind_table: WindTable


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


def wind_drift_ne_m(table: WindTable, height_m: float, sink_mps: float) -> tuple[float, float]:
    """Drift over the remaining descent, integral of wind(h) dh / sink from 0 to height (m)."""
    if not table.layers or height_m <= 0.0:
        return (0.0, 0.0)
    steps = max(1, math.ceil(height_m / DRIFT_STEP_M))
    dh = height_m / steps
    dn = de = 0.0
    for i in range(steps):
        wn, we = table.wind_ne_mps((i + 0.5) * dh)
        dn += wn * dh / sink_mps
        de += we * dh / sink_mps
    return (dn, de)


def height_needed_m(config: GncConfig, path) -> float:
    """Height the vehicle loses flying ``path``: straight flight sinks at ``sink_mps``,
    turning at the planning rate ``sink_per_hdr_m * rate`` faster (thesis eq. 50)."""
    c = config
    turn_m = sum(seg.length_m for seg in path.segments if seg.kind != "S")
    extra_sink_mps = c.sink_per_hdr_m * math.radians(c.hdr_plan_deg_s)
    return (path.length_m * c.sink_mps + turn_m * extra_sink_mps) / c.airspeed_mps


def path_length_for_height_m(config: GncConfig, height_m: float, turn_fraction: float) -> float:
    """Air-path length that uses up ``height_m`` when ``turn_fraction`` of it is turning."""
    c = config
    sink = c.sink_mps + turn_fraction * c.sink_per_hdr_m * math.radians(c.hdr_plan_deg_s)
    return c.airspeed_mps * height_m / sink


class SimpleGuidance:
    def __init__(self, config: GncConfig) -> None:
        self.config = config

    def update(self, inp: GuidanceInput) -> GuidanceOutput:
        c, nav = self.config, inp.nav
        if not nav.valid or inp.submode in (Submode.STANDBY, Submode.LANDED):
            return IDLE
        n, e, _ = nav.pos_ned_m
        h_avail = max(nav.height_agl_m, 0.0)  # the flare glides on about as far as straight flight would
        drift_n, drift_e = wind_drift_ne_m(inp.wind_table, max(nav.height_agl_m, 0.0), c.sink_mps)
        aim = (-drift_n, -drift_e)
        chi_f = inp.approach_heading_rad
        radius = c.plan_radius_m
        shortest = shortest_path((n, e), nav.air_heading_rad, aim, chi_f, radius)
        excess_m = (h_avail - height_needed_m(c, shortest)) * c.airspeed_mps / c.sink_mps

        if inp.submode in (Submode.HOMING, Submode.ENEMNG) and excess_m > c.energy_margin_m:
            return self._lose_height(nav, aim, chi_f, excess_m, shortest)

        # committed: a curvature-bounded path to the aim point exactly as long as the height allows
        shortest_turn_m = sum(seg.length_m for seg in shortest.segments if seg.kind != "S")
        length_m = path_length_for_height_m(c, h_avail, shortest_turn_m / max(shortest.length_m, 1.0))
        path = lengthened_path((n, e), nav.air_heading_rad, aim, chi_f, radius, length_m, rel_tol=1e-3,
                               scan_points=LENGTHEN_SCAN_POINTS) or shortest
        lookahead_m = c.airspeed_mps * c.lookahead_s
        along_m = (n - aim[0]) * math.cos(chi_f) + (e - aim[1]) * math.sin(chi_f)
        cross_m = -(n - aim[0]) * math.sin(chi_f) + (e - aim[1]) * math.cos(chi_f)
        on_final = (along_m < 0.0 and abs(cross_m) < ON_FINAL_CROSS_TRACK_M and -along_m > 0.9 * path.length_m
                    and abs(angle_diff_rad(nav.air_heading_rad, chi_f)) < math.radians(ON_FINAL_HDG_DEG))
        if on_final or lookahead_m >= path.length_m or inp.submode in (Submode.FINAL, Submode.FLARE):
            ahead_m = along_m + lookahead_m
            target = (aim[0] + ahead_m * math.cos(chi_f), aim[1] + ahead_m * math.sin(chi_f))
        else:
            ln, le, _ = path.sample(lookahead_m)
            target = (float(ln[0]), float(le[0]))
        return GuidanceOutput(float("nan"), 0.0, target, nav.t_s, nav.wind_ne_mps, excess_m,
                              math.hypot(aim[0] - n, aim[1] - e), aim, _samples(path))

    def _lose_height(self, nav: NavState, aim, chi_f: float, excess_m: float, shortest) -> GuidanceOutput:
        """HOMING to, then ENEMNG on, a right-hand orbit before the aim point on the approach line."""
        c = self.config
        n, e, _ = nav.pos_ned_m
        offset = LOITER_BEHIND_AIM_RADII * c.plan_radius_m
        centre = (aim[0] - offset * math.cos(chi_f), aim[1] - offset * math.sin(chi_f))
        radius_m = c.airspeed_mps / math.radians(c.hdr_loiter_deg_s)
        dist_m = math.hypot(centre[0] - n, centre[1] - e)
        if dist_m > radius_m + c.loiter_enter_radii * c.plan_radius_m:
            return GuidanceOutput(float("nan"), 0.0, centre, nav.t_s, nav.wind_ne_mps, excess_m, dist_m, aim,
                                  _samples(shortest))
        bearing = math.atan2(e - centre[1], n - centre[0])
        hdg = bearing + 0.5 * math.pi + math.atan((dist_m - radius_m) / radius_m)
        return GuidanceOutput(hdg, math.radians(c.hdr_loiter_deg_s), None, nav.t_s, nav.wind_ne_mps, excess_m, 0.0,
                              aim, _samples(shortest))


def _samples(path) -> tuple[tuple[float, float], ...]:
    s = [k * path.length_m / (PATH_SAMPLES - 1) for k in range(PATH_SAMPLES)]
    pn, pe, _ = path.sample(s)
    return tuple((float(a), float(b)) for a, b in zip(pn, pe))
