"""The mission's first part on the pure cores: deployment and trim, Waypoint Acquisition, the
ground-fixed loiter, the loiter's end and the reachability guard (PMNG and the simple law)."""

import dataclasses
import math

import pytest

from flightsw.config import GncConfig
from flightsw.guidance.interface import GuidanceInput
from flightsw.guidance.simple import SimpleGuidance, air_heading_for_course
from flightsw.modes.submode import ModeInput, Submode, SubmodeManager
from links.messages import NavState
from links.wind_table import NO_TABLE, WindTable

C = GncConfig()


def nav(h_m, north_m=0.0, east_m=-5000.0, heading_deg=90.0, roll_deg=0.0, rate_deg_s=0.0, wind=(0.0, 0.0),
        table_wind=(0.0, 0.0), v_ne=(0.0, 15.0)):
    r = math.radians
    return NavState(0.0, True, (north_m, east_m, -h_m), (v_ne[0], v_ne[1], 4.0), (r(roll_deg), 0.0, r(heading_deg)),
                    (r(rate_deg_s), 0.0, 0.0), h_m, "gps", wind, r(heading_deg), table_wind)


@pytest.mark.parametrize("course_deg, wind", [(0.0, (0.0, 8.0)), (90.0, (-12.0, 0.0)), (225.0, (5.0, -7.0)),
                                              (30.0, (0.0, 0.0))])
def test_the_wind_triangle_makes_good_the_course(course_deg, wind):
    v = C.airspeed_mps
    psi = air_heading_for_course(math.radians(course_deg), wind, v)
    ground = (v * math.cos(psi) + wind[0], v * math.sin(psi) + wind[1])
    assert math.degrees(math.atan2(ground[1], ground[0])) % 360.0 == pytest.approx(course_deg % 360.0, abs=1e-6)
    assert math.hypot(*ground) > 0.0


def _modes(m, inp, frames=None):
    for _ in range(frames or C.transition_confirm_frames):
        mode = m.update(inp)
    return mode


def test_deployment_trim_waypoints_loiter_homing():
    m = SubmodeManager(C)
    assert _modes(m, ModeInput(nav(4000.0, roll_deg=25.0), 0.0, math.nan, math.nan)) == Submode.DEPLOY
    assert _modes(m, ModeInput(nav(3990.0, rate_deg_s=12.0), 0.0, math.nan, math.nan)) == Submode.DEPLOY
    assert _modes(m, ModeInput(nav(3980.0, roll_deg=4.0, rate_deg_s=3.0), 0.0, math.nan, math.nan)) == Submode.WPACQ
    assert _modes(m, ModeInput(nav(3500.0), 0.0, math.nan, 500.0, loiter_excess_m=900.0,
                               reach_margin_m=4000.0)) == Submode.WPACQ
    assert _modes(m, ModeInput(nav(3400.0), 0.0, math.nan, 0.0, loiter_excess_m=800.0,
                               reach_margin_m=4000.0)) == Submode.LOITER
    assert _modes(m, ModeInput(nav(2600.0), 0.0, math.nan, 0.0, loiter_excess_m=20.0,
                               reach_margin_m=4000.0)) == Submode.LOITER
    assert _modes(m, ModeInput(nav(2500.0), 0.0, math.nan, 0.0, loiter_excess_m=-1.0,
                               reach_margin_m=4000.0)) == Submode.HOMING


def test_deploy_ends_after_its_time_even_if_the_rates_never_settle():
    m = SubmodeManager(C)

    def rough(t_s):
        return ModeInput(dataclasses.replace(nav(4000.0, rate_deg_s=20.0), t_s=t_s), 0.0, math.nan, math.nan)

    for k in range(C.transition_confirm_frames):
        m.update(rough(0.04 * k))
    assert m.submode == Submode.DEPLOY
    t = [0.04 * k for k in range(3, int(C.deploy_max_s / 0.04) + 10)]
    modes = [m.update(rough(s)) for s in t]
    first = next(s for s, mode in zip(t, modes) if mode != Submode.DEPLOY)
    assert modes[-1] == Submode.WPACQ and C.deploy_max_s <= first <= C.deploy_max_s + 0.2


def test_the_reachability_guard_ends_the_waypoint_phase_at_once():
    m = SubmodeManager(C)
    _modes(m, ModeInput(nav(4000.0), 0.0, math.nan, math.nan))
    assert m.submode == Submode.WPACQ
    assert _modes(m, ModeInput(nav(3900.0), 0.0, math.nan, 800.0, loiter_excess_m=1500.0,
                               reach_margin_m=-10.0)) == Submode.HOMING


def test_low_starts_skip_the_waypoints_and_the_loiter_is_forced_into_terguid_at_800_m():
    m = SubmodeManager(C)
    assert _modes(m, ModeInput(nav(1500.0), 0.0, math.nan, math.nan)) == Submode.HOMING
    loiter = SubmodeManager(C)
    _modes(loiter, ModeInput(nav(4000.0), 0.0, math.nan, math.nan))
    _modes(loiter, ModeInput(nav(3000.0), 0.0, math.nan, 0.0, loiter_excess_m=500.0, reach_margin_m=900.0))
    assert loiter.submode == Submode.LOITER
    assert _modes(loiter, ModeInput(nav(790.0), 0.0, math.nan, 0.0, loiter_excess_m=500.0,
                                    reach_margin_m=900.0)) == Submode.TERGUID


def _guide(submode, n, **kw):
    return SimpleGuidance(C).update(GuidanceInput(n, submode, 0.0, kw.pop("table", NO_TABLE), 150.0))


def test_waypoint_acquisition_heads_for_wp1_upwind_of_the_landing_point():
    out = _guide(Submode.WPACQ, nav(3500.0, north_m=0.0, east_m=-5000.0))
    # WP1 is wp1_upwind_m along the approach (north here); no wind: the heading is the bearing
    assert math.degrees(out.hdg_cmd_rad) == pytest.approx(math.degrees(math.atan2(5000.0, C.wp1_upwind_m)))
    assert out.dist_to_aim_m == pytest.approx(math.hypot(5000.0, C.wp1_upwind_m) - C.loiter_radius_m
                                              - C.loiter_enter_radii * C.plan_radius_m)
    # the height after homing from here, with the margin: h - h_ThrsE2T - d sink / V - margin
    d = math.hypot(0.0, 5000.0)
    assert out.loiter_excess_m == pytest.approx(3500.0 - C.h_terguid_m - d * C.sink_mps / C.airspeed_mps
                                                - C.loiter_exit_margin_m)
    assert out.reach_margin_m == pytest.approx(3500.0 * C.airspeed_mps / C.sink_mps - d - C.reach_reserve_m)


def test_the_loiter_circle_is_ground_fixed_and_flown_clockwise():
    wp = (C.wp1_upwind_m, 0.0)
    r = C.loiter_radius_m
    # on the circle, west of the centre: clockwise is north; in a 10 m/s wind from the east the
    # vehicle crabs right of north so that its ground track runs north
    out = _guide(Submode.LOITER, nav(3000.0, north_m=wp[0], east_m=wp[1] - r, wind=(0.0, -10.0), v_ne=(15.0, 0.0)))
    assert out.dist_to_aim_m == 0.0
    psi = out.hdg_cmd_rad
    ground = (C.airspeed_mps * math.cos(psi), C.airspeed_mps * math.sin(psi) - 10.0)
    assert math.atan2(ground[1], ground[0]) == pytest.approx(0.0, abs=1e-9)
    assert math.degrees(psi) == pytest.approx(math.degrees(math.asin(10.0 / C.airspeed_mps)))
    # outside the circle the course turns in towards it
    wide = _guide(Submode.LOITER, nav(3000.0, north_m=wp[0], east_m=wp[1] - 2 * r))
    assert 0.0 < wide.hdg_cmd_rad < math.radians(90.0)
    assert out.hdr_ff_rad_s == pytest.approx(15.0 / r)


def test_the_guard_uses_the_wind_the_vehicle_measures_not_only_the_table():
    """6 km downwind of the landing point at 2600 m: the table says 3 m/s from the north, the
    vehicle measures 14 m/s. By the table the landing point's air position is within the glide's
    reach with the reserve to spare; with the measured knowledge error (fading below the vehicle,
    wind_bias_correlation_m) it is not: the guard trips on the measured wind."""
    table = WindTable.from_columns([0.0, 4000.0], [-3.0, -3.0], [0.0, 0.0])
    where = dict(north_m=-6000.0, east_m=0.0)
    told = _guide(Submode.WPACQ, nav(2600.0, **where, wind=(-3.0, 0.0), table_wind=(-3.0, 0.0)), table=table)
    measured = _guide(Submode.WPACQ, nav(2600.0, **where, wind=(-14.0, 0.0), table_wind=(-3.0, 0.0)), table=table)
    assert told.reach_margin_m > 0.0 > measured.reach_margin_m
    assert measured.drift_ne_m[0] < told.drift_ne_m[0] < 0.0  # the measured wind carries it further south
