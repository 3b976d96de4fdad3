"""PGUI, simple version: waypoint acquisition and loiter, homing, energy management, final
line, and a Dubins approach.

With the direct-method TERGUID enabled (the default) this law flies WPACQ, LOITER, HOMING and
ENEMNG; with ``GncConfig.terminal_guidance = 0`` it also flies TERGUID, FINAL and FLARE as below.

The waypoint phase (thesis 2.1) is ground-fixed: WPACQ flies the course to WP1, ``wp1_upwind_m``
upwind of the landing point, and LOITER a circle of ``loiter_radius_m`` about it; the air
heading that makes good the wanted course is solved from the wind triangle with the wind the
navigation measures at the vehicle. Both report the height to spare above the loiter's end and
the reachability guard's margin (see :meth:`SimpleGuidance._waypoints`), which PMNG acts on.

Planning happens in the wind-fixed (air) frame of thesis section 4.4.2: the vehicle will
drift with the air by D(h) = integral of wind / sink over the remaining descent (the one drift
function, wind_frame.descent_drift_ne_m: the sink through the ISA atmosphere), so it aims its
air path at the landing point minus that drift. The approach is a curvature-bounded
(Dubins) path to a final-approach fix ``final_leg_m`` before the aim point on the approach
heading, then straight in. Energy: the air path still available is airspeed * time to go;
while it exceeds the needed path by more than the margin the vehicle homes and then
circles (ENEMNG); once it does not, it commits (TERGUID) and follows the path by pure
pursuit of a look-ahead point. Runs at 2.5 Hz; the heading loop in PCON runs at 25 Hz.
"""

from __future__ import annotations

import math
from dataclasses import replace

from flightsw.config import GncConfig
from flightsw.guidance.dubins import lengthened_path, shortest_path
from flightsw.guidance.interface import IDLE, GuidanceInput, GuidanceOutput, bias_correlation_m, wind_bias_ne_mps
from flightsw.guidance.wind_frame import descent_drift_ne_m
from flightsw.guidance.zones import crosses_any_zone, detour_point_ne_m
from flightsw.modes.submode import Submode
from links.angles import angle_diff_rad
from links.messages import NavState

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
        nav = inp.nav
        if not nav.valid or inp.submode in (Submode.STANDBY, Submode.DEPLOY, Submode.LANDED):
            return IDLE
        h_avail = max(nav.height_agl_m, 0.0)  # the flare glides on about as far as straight flight would
        drift = descent_drift_ne_m(inp.wind_table, h_avail, self.config.sink_mps, inp.landing_alt_m,
                                   wind_bias_ne_mps(nav), bias_correlation_m(self.config))
        aim = (-drift[0], -drift[1])
        if inp.submode in (Submode.WPACQ, Submode.LOITER):
            return replace(self._waypoints(inp, h_avail, aim), drift_ne_m=drift)
        out = replace(self._guide(inp, h_avail, aim), drift_ne_m=drift)
        if inp.submode == Submode.HOMING and inp.no_fly_zones:
            out = self._around_zones(inp, out, aim)
        return out

    def _around_zones(self, inp: GuidanceInput, out: GuidanceOutput, goal) -> GuidanceOutput:
        """``out``, or, when the straight leg to ``goal`` crosses a no-fly zone, the ground course
        to the next corner of the shortest way round (flightsw/guidance/zones.py), the air heading
        from the wind triangle; when only the law's own path (a Dubins path) crosses one, the
        straight leg to the goal. The goal is where the leg ends: WP1 (ground-fixed), or for HOMING
        the landing point's air position, taken as the ground point under it now."""
        nav = inp.nav
        n, e, _ = nav.pos_ned_m
        corner = detour_point_ne_m((n, e), goal, inp.no_fly_zones)
        if corner is None:
            path = out.planned_path_ne_m
            if len(path) < 2 or not crosses_any_zone([p[0] for p in path], [p[1] for p in path], inp.no_fly_zones):
                return out
            corner = (float(goal[0]), float(goal[1]))  # the law's curved path crosses, the straight leg does not
        course = math.atan2(corner[1] - e, corner[0] - n)
        heading = air_heading_for_course(course, nav.wind_ne_mps, self.config.airspeed_mps)
        return replace(out, hdg_cmd_rad=heading, hdr_ff_rad_s=0.0, target_ne_m=None,
                       planned_path_ne_m=((n, e), corner, (float(goal[0]), float(goal[1]))))

    def _waypoints(self, inp: GuidanceInput, h_avail: float, aim: tuple[float, float]) -> GuidanceOutput:
        """WPACQ: the ground course to WP1; LOITER: the ground-fixed circle about it (right-hand).

        Both report, from the landing point's air position ``aim`` (the table plus the measured
        knowledge error, the drift over the whole descent) at the air distance ``d``:

        - ``loiter_excess_m = h - h_ThrsE2T - d sink / V - loiter_exit_margin_m``: homing to the
          aim from here takes ``d sink / V`` of height (the glide ratio), so at 0 the vehicle
          arrives over the landing point's air position at h_ThrsE2T with the margin to spare;
        - ``reach_margin_m = h V / sink - d - reach_reserve_m``: the glide's air path left beyond
          the aim; below 0 the aim is about to be out of reach (a wind stronger than the table
          said blowing the vehicle away): the waypoint phase ends at once."""
        c, nav = self.config, inp.nav
        n, e, _ = nav.pos_ned_m
        chi_f = inp.approach_heading_rad
        cos_f, sin_f = math.cos(chi_f), math.sin(chi_f)
        wp = (c.wp1_upwind_m * cos_f - c.wp1_cross_m * sin_f, c.wp1_upwind_m * sin_f + c.wp1_cross_m * cos_f)
        d_air = math.hypot(aim[0] - n, aim[1] - e)
        loiter_excess = h_avail - c.h_terguid_m - d_air * c.sink_mps / c.airspeed_mps - c.loiter_exit_margin_m
        reach = h_avail * c.airspeed_mps / c.sink_mps - d_air - c.reach_reserve_m
        dn, de = wp[0] - n, wp[1] - e
        dist_m = math.hypot(dn, de)
        radius = c.loiter_radius_m
        if inp.submode == Submode.WPACQ:
            course = math.atan2(de, dn)
            hdr_ff = 0.0
            to_circle = dist_m - radius - c.loiter_enter_radii * c.plan_radius_m
            path = ((n, e), wp)
        else:
            bearing = math.atan2(-de, -dn)  # of the vehicle from the centre
            course = bearing + 0.5 * math.pi + math.atan((dist_m - radius) / radius)
            hdr_ff = math.hypot(nav.v_ned_mps[0], nav.v_ned_mps[1]) / radius
            to_circle = 0.0
            path = tuple(zip(*_circle_ne_m(wp, radius)))
        heading = air_heading_for_course(course, nav.wind_ne_mps, c.airspeed_mps)
        out = GuidanceOutput(heading, hdr_ff, None, nav.t_s, nav.wind_ne_mps, float("nan"), to_circle, aim,
                             path, loiter_excess_m=loiter_excess, reach_margin_m=reach)
        return self._around_zones(inp, out, wp) if inp.submode == Submode.WPACQ and inp.no_fly_zones else out

    def _guide(self, inp: GuidanceInput, h_avail: float, aim: tuple[float, float]) -> GuidanceOutput:
        """The output for the aim point ``aim`` (the landing point's air position, -drift)."""
        c, nav = self.config, inp.nav
        n, e, _ = nav.pos_ned_m
        chi_f = inp.approach_heading_rad
        lookahead_m = c.airspeed_mps * c.lookahead_s
        along_m = (n - aim[0]) * math.cos(chi_f) + (e - aim[1]) * math.sin(chi_f)
        if inp.submode in (Submode.FINAL, Submode.FLARE):
            return self._final_line(nav, aim, chi_f, along_m + lookahead_m)
        radius = c.plan_radius_m
        shortest = shortest_path((n, e), nav.air_heading_rad, aim, chi_f, radius)
        excess_m = (h_avail - height_needed_m(c, shortest)) * c.airspeed_mps / c.sink_mps

        if inp.submode in (Submode.HOMING, Submode.ENEMNG) and excess_m > c.energy_margin_m:
            return self._lose_height(nav, aim, chi_f, excess_m, shortest, inp.no_fly_zones)

        # committed: a curvature-bounded path to the aim point exactly as long as the height allows
        shortest_turn_m = sum(seg.length_m for seg in shortest.segments if seg.kind != "S")
        length_m = path_length_for_height_m(c, h_avail, shortest_turn_m / max(shortest.length_m, 1.0))
        path = lengthened_path((n, e), nav.air_heading_rad, aim, chi_f, radius, length_m, rel_tol=1e-3,
                               scan_points=LENGTHEN_SCAN_POINTS) or shortest
        cross_m = -(n - aim[0]) * math.sin(chi_f) + (e - aim[1]) * math.cos(chi_f)
        on_final = (along_m < 0.0 and abs(cross_m) < ON_FINAL_CROSS_TRACK_M and -along_m > 0.9 * path.length_m
                    and abs(angle_diff_rad(nav.air_heading_rad, chi_f)) < math.radians(ON_FINAL_HDG_DEG))
        if on_final or lookahead_m >= path.length_m:
            return self._final_line(nav, aim, chi_f, along_m + lookahead_m, excess_m, _samples(path))
        ln, le, _ = path.sample(lookahead_m)
        return GuidanceOutput(float("nan"), 0.0, (float(ln[0]), float(le[0])), nav.t_s, nav.wind_ne_mps, excess_m,
                              math.hypot(aim[0] - n, aim[1] - e), aim, _samples(path))

    def _final_line(self, nav: NavState, aim, chi_f: float, ahead_m: float, excess_m: float = float("nan"),
                    path: tuple = ()) -> GuidanceOutput:
        """Pursue the point ``ahead_m`` along the final line (through the aim point, on the approach heading)."""
        target = (aim[0] + ahead_m * math.cos(chi_f), aim[1] + ahead_m * math.sin(chi_f))
        n, e, _ = nav.pos_ned_m
        return GuidanceOutput(float("nan"), 0.0, target, nav.t_s, nav.wind_ne_mps, excess_m,
                              math.hypot(aim[0] - n, aim[1] - e), aim, path or ((n, e), aim))

    def _lose_height(self, nav: NavState, aim, chi_f: float, excess_m: float, shortest,
                     zones: tuple = ()) -> GuidanceOutput:
        """HOMING to, then ENEMNG on, a right-hand orbit before the aim point on the approach line:
        ``LOITER_BEHIND_AIM_RADII`` planning radii before it, and with ``terguid_final_leg`` the
        final glide's air path further (``h_final V / sink``, about where the final approach fix
        lies), so the TERGUID plan that ends there starts near its end (m). ``orbit_clear``
        says whether that circle keeps out of the no-fly ``zones`` (segments checked)."""
        c = self.config
        n, e, _ = nav.pos_ned_m
        offset = LOITER_BEHIND_AIM_RADII * c.plan_radius_m
        if c.terguid_final_leg and c.final_corrections and c.terminal_guidance:
            offset += c.h_final_m * c.airspeed_mps / c.sink_mps
        centre = (aim[0] - offset * math.cos(chi_f), aim[1] - offset * math.sin(chi_f))
        radius_m = c.airspeed_mps / math.radians(c.hdr_loiter_deg_s)
        dist_m = math.hypot(centre[0] - n, centre[1] - e)
        clear = True
        if zones:
            clear = not crosses_any_zone(*_circle_ne_m(centre, radius_m), zones)
        if dist_m > radius_m + c.loiter_enter_radii * c.plan_radius_m:
            return GuidanceOutput(float("nan"), 0.0, centre, nav.t_s, nav.wind_ne_mps, excess_m, dist_m, aim,
                                  _samples(shortest), orbit_clear=clear)
        bearing = math.atan2(e - centre[1], n - centre[0])
        hdg = bearing + 0.5 * math.pi + math.atan((dist_m - radius_m) / radius_m)
        return GuidanceOutput(hdg, math.radians(c.hdr_loiter_deg_s), None, nav.t_s, nav.wind_ne_mps, excess_m, 0.0,
                              aim, _samples(shortest), orbit_clear=clear)


def air_heading_for_course(course_rad: float, wind_ne_mps: tuple[float, float], airspeed_mps: float) -> float:
    """The air heading (rad) whose air velocity plus the wind makes good the ground course
    ``course_rad``: ``psi = chi - asin(w_perp / V)`` with ``w_perp`` the wind across the course
    (positive to its right). A crosswind beyond the airspeed is clipped: the vehicle then heads
    straight into it (the course cannot be held)."""
    w_perp = -wind_ne_mps[0] * math.sin(course_rad) + wind_ne_mps[1] * math.cos(course_rad)
    return course_rad - math.asin(max(-1.0, min(1.0, w_perp / airspeed_mps)))


def _circle_ne_m(centre, radius_m: float) -> tuple[list[float], list[float]]:
    """``PATH_SAMPLES`` points round the circle of ``radius_m`` about ``centre`` (north, east m),
    closed: the north and the east coordinates."""
    angles = [2.0 * math.pi * k / (PATH_SAMPLES - 1) for k in range(PATH_SAMPLES)]
    return ([centre[0] + radius_m * math.cos(a) for a in angles],
            [centre[1] + radius_m * math.sin(a) for a in angles])


def _samples(path) -> tuple[tuple[float, float], ...]:
    s = [k * path.length_m / (PATH_SAMPLES - 1) for k in range(PATH_SAMPLES)]
    pn, pe, _ = path.sample(s)
    return tuple((float(a), float(b)) for a, b in zip(pn, pe))
