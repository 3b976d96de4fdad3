"""PCON (flightsw/control/heading.py), the simple guidance (flightsw/guidance/simple.py) and the
PGNC chain (flightsw/pgnc.py) on their own, without a simulator."""

import math

import pytest

from flightsw.config import GncConfig
from flightsw.control.heading import NEUTRAL_OUTPUT, ControlInput, HeadingControl
from flightsw.guidance.interface import GuidanceInput, GuidanceOutput
from flightsw.guidance.simple import SimpleGuidance
from flightsw.modes.submode import Submode
from flightsw.pgnc import FrameInputs, Pgnc
from links.geodesy import ned_to_geodetic
from links.messages import INVALID, GpsSample, ImuSample, LandingPoint, NavState, RadaltSample
from links.wind_table import NO_TABLE

LP = LandingPoint(43.6, 1.37, 150.0, 0.0)


def nav(north_m=-800.0, east_m=0.0, h_m=1000.0, heading_deg=0.0, t_s=0.0):
    hdg = math.radians(heading_deg)
    return NavState(t_s, True, (north_m, east_m, -h_m), (16.0 * math.cos(hdg), 16.0 * math.sin(hdg), 4.4),
                    (0.0, 0.0, hdg), (0.0, 0.0, 0.0), h_m, "gps", (0.0, 0.0), hdg)


def pursuit(target_ne_m, t_plan_s=0.0, wind=(0.0, 0.0)):
    return GuidanceOutput(float("nan"), 0.0, target_ne_m, t_plan_s, wind, 0.0, 0.0, (0.0, 0.0), ())


def hold(hdg_deg, hdr_ff=0.0):
    return GuidanceOutput(math.radians(hdg_deg), hdr_ff, None, 0.0, (0.0, 0.0), 0.0, 0.0, (0.0, 0.0), ())


@pytest.fixture
def pcon():
    """PCON with the pursuit law in TERGUID (gnc.tracker 0; the default is the LQR)."""
    return HeadingControl(GncConfig(tracker=0))


def test_pcon_turns_towards_a_target_on_the_right_with_the_right_line(pcon):
    out = pcon.update(ControlInput(nav(heading_deg=0.0), Submode.TERGUID, pursuit((-800.0 + 200.0, 100.0))))
    assert out.hdr_cmd_rad_s > 0.0 and out.command.delta_a > 0.0
    assert out.lines.right > out.lines.left  # positive delta_a = right line pulled (links/deflection.py)
    left = pcon.update(ControlInput(nav(heading_deg=0.0), Submode.TERGUID, pursuit((-800.0 + 200.0, -100.0))))
    assert left.hdr_cmd_rad_s == pytest.approx(-out.hdr_cmd_rad_s) and left.lines.left > left.lines.right


def test_pcon_saturates_the_heading_rate_and_the_deflection(pcon):
    c = GncConfig()
    behind = pcon.update(ControlInput(nav(heading_deg=0.0), Submode.TERGUID, pursuit((-800.0, 25.0))))  # abeam, close
    assert behind.hdr_cmd_rad_s == pytest.approx(math.radians(c.hdr_max_deg_s))
    assert abs(behind.command.delta_a) <= 1.0 and 0.0 <= behind.lines.right <= 1.0


def test_pcon_moves_the_pursuit_point_with_the_wind_since_the_plan(pcon):
    # the target straight ahead in the plan's air frame; 10 s of 5 m/s east wind since then
    # moves the vehicle's air position 50 m west of its ground position: the target is now right
    out = pcon.update(ControlInput(nav(heading_deg=0.0, t_s=10.0), Submode.TERGUID,
                                   pursuit((-600.0, 0.0), t_plan_s=0.0, wind=(0.0, 5.0))))
    assert out.hdr_cmd_rad_s > 0.0


def test_pcon_holds_a_heading_and_adds_the_feed_forward(pcon):
    c = GncConfig()
    out = pcon.update(ControlInput(nav(heading_deg=0.0), Submode.ENEMNG, hold(10.0, hdr_ff=0.01)))
    assert out.hdr_cmd_rad_s == pytest.approx(0.01 + c.k_heading_per_s * math.sin(math.radians(10.0)))


def test_pcon_flare_is_wings_level_full_pull_and_nothing_without_navigation(pcon):
    c = GncConfig()
    flare = pcon.update(ControlInput(nav(h_m=5.0), Submode.FLARE, pursuit((0.0, 500.0))))
    assert flare.command.delta_a == 0.0 and flare.command.delta_s == c.delta_s_flare
    assert flare.lines.left == flare.lines.right == c.delta_s_flare
    assert pcon.update(ControlInput(INVALID, Submode.TERGUID, pursuit((0.0, 0.0)))) == NEUTRAL_OUTPUT
    assert pcon.update(ControlInput(nav(), Submode.LANDED, pursuit((0.0, 0.0)))) == NEUTRAL_OUTPUT


def test_simple_guidance_is_idle_before_flight_and_loses_height_far_above_the_approach():
    g = SimpleGuidance(GncConfig())
    assert g.update(GuidanceInput(nav(), Submode.STANDBY, 0.0, NO_TABLE)).target_ne_m is None
    high = g.update(GuidanceInput(nav(north_m=-300.0, h_m=1400.0), Submode.HOMING, 0.0, NO_TABLE))
    assert high.energy_excess_m > GncConfig().energy_margin_m  # 1400 m above, 300 m out: height to lose
    low = g.update(GuidanceInput(nav(north_m=-3000.0, h_m=700.0), Submode.TERGUID, 0.0, NO_TABLE))
    assert low.target_ne_m is not None and low.energy_excess_m < high.energy_excess_m


def samples(t_s, north_m, h_m):
    lat, lon, alt = ned_to_geodetic(north_m, 0.0, -h_m, LP.lat_deg, LP.lon_deg, LP.alt_m)
    gps = GpsSample(t_s, lat, lon, alt, (16.0, 0.0, 4.4), 3)
    imu = ImuSample(t_s, (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 900.0)
    return gps, imu, RadaltSample(t_s, h_m, True)


def test_the_chain_goes_from_standby_to_homing_and_steers_once_navigation_is_valid():
    chain = Pgnc(GncConfig())
    out, _ = chain.step(0, FrameInputs(0.0))
    assert out.submode == Submode.STANDBY and out.control == NEUTRAL_OUTPUT  # no navigation yet
    for k in range(1, 60):
        t = 0.04 * k
        gps, imu, radalt = samples(t, -2000.0 + 16.0 * t, 1400.0 - 4.4 * t)
        out, _ = chain.step(k, FrameInputs(t, gps, imu, radalt, LP, NO_TABLE))
    assert out.nav.valid and out.submode in (Submode.HOMING, Submode.ENEMNG, Submode.TERGUID)
    assert out.guidance.target_ne_m is not None  # guidance taken up from its own rate group
    assert not out.faulted and chain.executive.faults == 0
    assert chain.executive.books["pgui"].timing.count == 5  # slots 10..50 took up cycles 0..40


def test_the_navigation_is_handed_the_symmetric_deflection_commanded_on_the_frame_before():
    """The pass-through wind estimate takes the airspeed the brakes leave (``nav_brake_airspeed``):
    each frame's navigation input carries the previous frame's commanded symmetric deflection."""
    from flightsw.control.heading import ControlOutput
    from links.deflection import SymAsym, to_lines

    chain = Pgnc(GncConfig())
    seen = []
    update = chain.nav.update
    chain.nav.update = lambda inp: seen.append(inp.delta_s) or update(inp)
    for k, delta_s in enumerate((0.0, 0.3, 0.45)):
        t = 0.04 * (k + 1)
        command = SymAsym(delta_s=delta_s, delta_a=0.0)
        chain._control_out = ControlOutput(0.0, command, to_lines(command))
        gps, imu, radalt = samples(t, -2000.0 + 16.0 * t, 1400.0 - 4.4 * t)
        chain.step(k, FrameInputs(t, gps, imu, radalt, LP, NO_TABLE))
    assert seen == [0.0, 0.3, 0.45]
