"""The navigation filter (flightsw/nav/estimator.py) against the simulator's truth.

Each test flies the real world model (simulator/world.py: 6DOF, wind truth, seeded sensors) with
a fixed line command, without the flight software, and feeds the samples to the filter as the
frame inputs would carry them (the newest fix until the next one). Pure cores, no links.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flightsw.config import GncConfig
from flightsw.nav.estimator import FilterNav
from flightsw.nav.passthrough import NavInput, PassThroughNav
from links.atmosphere import density_ratio
from links.deflection import LineDeflection
from links.messages import INVALID
from links.scenario import load
from links.wind_table import NO_TABLE, WindLayer, make_table
from simulator.campaign.config import load as load_campaign
from simulator.campaign.dispersions import draw_shot
from simulator.campaign.inprocess import uplinked_landing_point
from simulator.world import World

WIND_NE_MPS = (-6.0, 5.0)
"""Truth wind at every height (m/s, 7.8 m/s from the north-east)."""
TABLE_NE_MPS = (-3.0, 2.0)
"""The uplinked table: 4.2 m/s off the truth."""
SPIRAL = LineDeflection(0.0, 0.35)
"""A steady right turn (about 2.5 deg/s): the loiter's kind of flight, wind and airspeed separate."""


def _world(seed: int = 3, turbulence: str = "none") -> World:
    scn = load("default")
    scn = dataclasses.replace(scn, seed=seed, truth_altitude_m=(0.0, 3000.0), truth_north_mps=(WIND_NE_MPS[0],) * 2,
                              truth_east_mps=(WIND_NE_MPS[1],) * 2, turbulence=turbulence, shear=False)
    return World(scn)


def fly(world: World, nav, seconds: float, command: LineDeflection = SPIRAL, gps_gap_s: tuple[float, float] | None = None,
        gps_delay_frames: int = 0):
    """Fly ``seconds`` with ``command``; returns per-frame (truth, nav state) pairs. GPS fixes
    inside ``gps_gap_s`` (t0, t1) are dropped; ``gps_delay_frames`` delivers each fix that many
    frames after its measurement time (as a late receiver would)."""
    lp = uplinked_landing_point(world.scn.landing_point)
    table = make_table(1, [WindLayer(0.0, *TABLE_NE_MPS), WindLayer(3000.0, *TABLE_NE_MPS)])
    queue, gps, out = [], None, []
    for _ in range(int(round(seconds / world.dt_s))):
        truth = world.truth()
        s = world.samples(truth)
        if s.gps is not None and not (gps_gap_s and gps_gap_s[0] <= s.gps.t_s < gps_gap_s[1]):
            queue.append((world.k + gps_delay_frames, s.gps))
        while queue and queue[0][0] <= world.k:
            gps = queue.pop(0)[1]
        out.append((truth, world.scn.landing_point.alt_m, nav.update(NavInput(world.t_s, gps, s.imu, s.radalt, lp, table))))
        world.step(command)
    return out


def _wind_error_mps(truth, nav_state) -> float:
    return math.hypot(nav_state.wind_ne_mps[0] - WIND_NE_MPS[0], nav_state.wind_ne_mps[1] - WIND_NE_MPS[1])


@pytest.mark.parametrize("kind", [PassThroughNav, FilterNav])
def test_every_navigation_is_invalid_until_a_fix_then_valid_and_finite(kind):
    """The PNAV contract (flightsw/pgnc.py takes either, ``GncConfig.nav_filter``)."""
    world = _world()
    nav = kind(GncConfig())
    lp = uplinked_landing_point(world.scn.landing_point)
    s = world.samples(world.truth())
    assert nav.update(NavInput(0.0, None, s.imu, s.radalt, lp, NO_TABLE)) is INVALID
    state = nav.update(NavInput(0.0, s.gps, s.imu, s.radalt, lp, NO_TABLE))
    assert state.valid and all(map(math.isfinite, (*state.pos_ned_m, *state.v_ned_mps, *state.euler_rad,
                                                    state.height_agl_m, *state.wind_ne_mps, state.air_heading_rad)))
    assert state.height_agl_m == pytest.approx(-float(world.truth().pos_ned_m[2]), abs=10.0)
    nav.reset()
    assert nav.update(NavInput(0.0, None, s.imu, s.radalt, lp, NO_TABLE)) is INVALID
    if kind is FilterNav:
        assert all(map(math.isfinite, state.pos_sigma_ned_m))


def test_wind_converges_within_1_5_mps_in_a_turning_flight_from_a_table_4_mps_off():
    out = fly(_world(), FilterNav(GncConfig()), 90.0)
    first = _wind_error_mps(*out[0][::2])
    errors = [_wind_error_mps(t, n) for t, _, n in out[-25 * 30:]]  # the last 30 s
    assert first > 2.0  # it starts near the table (4.2 m/s off; the first fix has moved it)
    assert max(errors) < 1.5, max(errors)
    # the pass-through's low-passed wind on the same flight, for comparison: the sideslip of the turn biases it
    pt = fly(_world(), PassThroughNav(GncConfig()), 90.0)
    assert max(_wind_error_mps(t, n) for t, _, n in pt[-25 * 30:]) > max(errors)


def test_air_data_estimate_is_the_truth_of_the_vehicle_that_flies():
    out = fly(_world(), FilterNav(GncConfig()), 90.0)
    truth, lp_alt, state = out[-1]
    sqrt_sigma = math.sqrt(density_ratio(lp_alt - float(truth.pos_ned_m[2])))
    air_ne = truth.v_ned_mps[:2] - np.array(WIND_NE_MPS)
    # in the turn the airspeed is a little higher than straight; the estimate is of straight flight
    assert state.airspeed_sl_mps == pytest.approx(float(np.hypot(*air_ne)) * sqrt_sigma, abs=0.8)
    assert abs(state.sink_sl_mps - GncConfig().sink_mps) < 1.0


def test_position_stays_bounded_through_a_5_s_gps_dropout_and_the_covariance_covers_it():
    out = fly(_world(), FilterNav(GncConfig()), 60.0, gps_gap_s=(30.0, 35.0))
    in_gap = [(t, n) for t, _, n in out if 30.0 <= n.t_s < 35.2]
    errors = [float(np.linalg.norm(np.array(n.pos_ned_m) - t.pos_ned_m)) for t, n in in_gap]
    sigma_before = out[int(29.0 / 0.04)][2].pos_sigma_ned_m[0]
    sigma_end = in_gap[-6][1].pos_sigma_ned_m[0]
    assert all(n.valid for _, n in in_gap)
    assert max(errors) < 5.0, max(errors)
    assert sigma_end > sigma_before  # the filter knows it is coasting


def test_position_errors_are_consistent_with_the_covariance_nees():
    """Mean normalised estimation error squared of the position (3 dof), over 30 s of flight of
    each of eight shots with the windy campaign's sensor noise and biases: about 3 for a
    consistent filter; below 1 it is too pessimistic, above 9 overconfident. The GPS bias, which
    a single receiver cannot observe, dominates, hence eight draws."""
    config = load_campaign("windy")
    nees = []
    for index in range(8):
        shot = draw_shot(config, 7, index)
        world = World(shot.scenario, vehicle=shot.vehicle, sensor_noise=shot.sensor_noise, sensor_bias=shot.sensor_bias)
        out = fly(world, FilterNav(GncConfig()), 30.0)
        nees += [float(np.sum(((np.array(n.pos_ned_m) - t.pos_ned_m) / np.array(n.pos_sigma_ned_m)) ** 2))
                 for t, _, n in out[25 * 5:]]
    assert 1.0 < float(np.mean(nees)) < 9.0, float(np.mean(nees))


def test_late_fixes_are_fused_at_their_own_time():
    """Fixes delivered 0.2 s late: fused at their measurement time, the velocity is as good as
    with fixes on time; taken as current, a fix would be 0.2 s x 16 m/s = 3 m behind."""
    on_time = fly(_world(), FilterNav(GncConfig()), 40.0)
    late = fly(_world(), FilterNav(GncConfig()), 40.0, gps_delay_frames=5)

    def pos_rms(out):
        return float(np.sqrt(np.mean([np.sum((np.array(n.pos_ned_m) - t.pos_ned_m) ** 2) for t, _, n in out[250:]])))

    assert pos_rms(late) < 1.5 * pos_rms(on_time) + 0.3
    assert pos_rms(late) < 2.5


def test_a_gps_jump_is_refused_by_the_gate_and_counted():
    world = _world()
    nav = FilterNav(GncConfig())
    fly(world, nav, 10.0)
    lp = uplinked_landing_point(world.scn.landing_point)
    truth = world.truth()
    s = world.samples(truth)
    while s.gps is None:
        world.step(SPIRAL)
        truth = world.truth()
        s = world.samples(truth)
    jumped = dataclasses.replace(s.gps, lat_deg=s.gps.lat_deg + 0.001)  # 111 m north
    state = nav.update(NavInput(world.t_s, jumped, s.imu, s.radalt, lp, NO_TABLE))
    assert nav.translation.refused["gps"] == 1
    assert float(np.linalg.norm(np.array(state.pos_ned_m) - truth.pos_ned_m)) < 5.0


def test_the_chain_flies_the_default_scenario_on_the_filter_with_its_air_data():
    """The whole in-process chain (executive, guidance, trackers) on ``nav_filter = 1``: it lands
    near the landing point without a core fault, and the state the chain flew on carries the
    filter's covariance and air data (the default scenario's canopy is the planning one)."""
    from simulator.campaign.inprocess import InProcessFlight

    scn = load("default")
    config = GncConfig.from_mapping({**dict(scn.gnc), "nav_filter": 1})
    flight = InProcessFlight(scn, config=config)
    result = flight.run()
    nav = flight.last_outputs.nav
    assert result.touchdown is not None and result.touchdown["miss_m"] < 100.0, result.touchdown
    assert all(t["faults"] == 0 for t in result.books["tasks"].values())
    assert nav.airspeed_sl_mps == pytest.approx(GncConfig().airspeed_mps, rel=0.1)
    assert math.isfinite(nav.pos_sigma_ned_m[0]) and nav.pos_sigma_ned_m[0] < 3.0


@pytest.mark.parametrize("kind", [PassThroughNav, FilterNav])
def test_both_navigations_find_the_sink_of_a_canopy_that_sinks_faster_than_configured(kind):
    """A dispersed canopy of the calm campaign (seed 1, shot 0) sinks about 25 % faster than the
    configured 4.37 m/s: in 60 s of straight flight in still air each navigation's sea-level sink
    comes within 0.25 m/s of the true one, from the configured value as its prior, and a reset
    (after a fault) starts it again from there."""
    shot = draw_shot(load_campaign("calm"), 1, 0)
    world = World(shot.scenario, vehicle=shot.vehicle, sensor_noise=shot.sensor_noise, sensor_bias=shot.sensor_bias)
    nav = kind(GncConfig())
    out = fly(world, nav, 60.0, command=LineDeflection(0.0, 0.0))
    true_sl = [float(t.v_ned_mps[2]) * math.sqrt(density_ratio(lp_alt - float(t.pos_ned_m[2])))
               for t, lp_alt, _ in out[-25 * 10:]]  # the last 10 s
    estimate = out[-1][2].sink_sl_mps
    assert float(np.mean(true_sl)) > GncConfig().sink_mps + 0.8  # the canopy is the fast one
    assert out[0][2].sink_sl_mps == pytest.approx(GncConfig().sink_mps, abs=0.3)
    assert estimate == pytest.approx(float(np.mean(true_sl)), abs=0.25)

    # after a fault (PNAV reset) the estimate starts again from the configured sink
    nav.reset()
    again = fly(world, nav, 0.2, command=LineDeflection(0.0, 0.0))[0][2].sink_sl_mps
    assert again == pytest.approx(GncConfig().sink_mps, abs=0.3)


def test_the_sink_filter_tells_still_air_from_vertical_gusts():
    """The running RMS of the vertical velocity about the sink model (``rough_mps``): starts at
    the rough prior, falls towards the receiver's noise in still air within two minutes of 5 Hz fixes,
    and stays near the gusts' sigma in gusty air; a restart goes back to the prior."""
    from flightsw.nav.air_data import SinkFilter
    from flightsw.nav.params import NavParams

    params = NavParams()
    rng = np.random.default_rng(7)

    def rough_after(sigma_mps: float, fixes: int = 600) -> SinkFilter:
        f = SinkFilter(params, 4.37, 3.49)
        f.start()
        assert f.rough_mps == pytest.approx(params.sink_rough_prior_mps)
        for _ in range(fixes):  # 120 s at 5 Hz, straight flight at sea level
            f.predict(0.2)
            f.update(3.9 + sigma_mps * float(rng.standard_normal()), 0.0, 1.0)
        return f

    still, gusty = rough_after(0.05), rough_after(1.0)
    assert still.rough_mps < 0.35 < 0.7 < gusty.rough_mps < 1.3
    assert still.sink_sl_mps == pytest.approx(3.9, abs=0.1)
    still.start()
    assert still.rough_mps == pytest.approx(params.sink_rough_prior_mps)
