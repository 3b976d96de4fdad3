"""Shots drawn from (config, seed, index) (simulator/campaign/dispersions.py) and what they fly:
pure, reproducible, with the configured magnitudes, and reaching the world they are meant for."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from links.wind_table import make_table
from simulator.campaign.config import TRUNCATION_SIGMAS, load, parse
from simulator.campaign.dispersions import AERO_COEFFICIENTS, draw_shot, wind_profile
from simulator.campaign.inprocess import InProcessFlight
from simulator.sensors.models import SensorBias, SensorSuite
from simulator.world import StartPerturbation, World

WINDY = load("windy")


def test_a_shot_depends_on_the_seed_and_its_index_only():
    a = draw_shot(WINDY, 5, 17)
    for index in (3, 90, 0):
        draw_shot(WINDY, 5, index)  # other shots drawn in between change nothing
    b = draw_shot(WINDY, 5, 17)
    assert a.drawn == b.drawn and a.scenario == b.scenario and a.vehicle == b.vehicle
    assert a.sensor_bias == b.sensor_bias and a.sensor_noise == b.sensor_noise
    assert draw_shot(WINDY, 5, 18).drawn != a.drawn
    assert draw_shot(WINDY, 6, 17).drawn != a.drawn


def test_the_drawn_columns_are_the_same_for_every_config():
    names = [list(draw_shot(load(c), 0, 0).drawn) for c in ("calm", "windy", "smoke")]
    assert names[0] == names[1] == names[2]
    assert all(name.startswith("d_") for name in names[0])


def test_draws_follow_the_configured_magnitudes():
    shots = [draw_shot(WINDY, 1, i) for i in range(400)]
    north = np.array([s.drawn["d_start_north_m"] for s in shots])
    assert abs(north.std() / WINDY.start.north_sigma_m - 1.0) < 0.12
    assert np.max(np.abs(north)) <= TRUNCATION_SIGMAS * WINDY.start.north_sigma_m
    cl = np.array([s.drawn["d_clift_0_rel"] for s in shots])
    assert abs(cl.std() / WINDY.aero.sigma_rel - 1.0) < 0.12
    speed = np.array([s.drawn["d_wind_speed_top_mps"] for s in shots])
    assert speed.min() >= WINDY.wind.speed_min_mps and speed.max() <= WINDY.wind.speed_max_mps
    assert abs(speed.mean() - 6.0) < 0.6  # uniform in [0, 12]
    shear = np.mean([s.drawn["d_wind_shear"] for s in shots])
    assert abs(shear - WINDY.wind.shear_probability) < 0.08
    levels = [s.drawn["d_wind_turbulence"] for s in shots]
    assert set(levels) == {"none", "light", "moderate"} and abs(levels.count("moderate") / 400 - 0.2) < 0.06


def test_the_wind_truth_and_the_table_are_what_was_drawn():
    for index in range(30):
        shot = draw_shot(WINDY, 2, index)
        d, scn = shot.drawn, shot.scenario
        north, east = np.array(scn.truth_north_mps), np.array(scn.truth_east_mps)
        speed = np.hypot(north, east)
        assert speed.max() <= WINDY.wind.speed_max_mps + 1e-9
        assert math.isclose(speed[-1], d["d_wind_speed_top_mps"], abs_tol=1e-9)
        assert math.isclose(speed[0], d["d_wind_speed_top_mps"] * d["d_wind_ground_fraction"], abs_tol=1e-9)
        # it blows from d_wind_from_deg at the ground, and the approach is into it
        from_deg = math.degrees(math.atan2(-east[0], -north[0])) % 360.0
        assert math.isclose(from_deg, d["d_wind_from_deg"], abs_tol=1e-6) or speed[0] < 1e-6
        assert scn.landing_point.approach_heading_deg == d["d_wind_from_deg"]
        assert scn.turbulence == d["d_wind_turbulence"] and scn.shear == d["d_wind_shear"]
        # the uploaded table: the truth plus an error no larger than max_mps per layer
        layers = scn.wind_table
        make_table(1, layers)  # one the uplink takes
        alt = np.array([l.altitude_m for l in layers])
        err = np.hypot([l.wind_north_mps for l in layers] - np.interp(alt, scn.truth_altitude_m, north),
                       [l.wind_east_mps for l in layers] - np.interp(alt, scn.truth_altitude_m, east))
        assert err.max() <= WINDY.knowledge.max_mps + 1e-9
        assert math.isclose(err.max(), d["d_table_error_max_mps"], rel_tol=1e-12)


def test_wind_profile_by_hand():
    p = wind_profile(90.0, 10.0, 0.5, 20.0, 1000.0, 400.0)  # from the east, veering to 110 deg at 1000 m
    assert list(p.altitude_m) == [0.0, 400.0, 800.0, 1000.0]
    assert np.allclose([p.north_mps[0], p.east_mps[0]], [0.0, -5.0], atol=1e-12)  # 5 m/s towards the west
    a = math.radians(110.0)
    assert np.allclose([p.north_mps[-1], p.east_mps[-1]], [-10.0 * math.cos(a), -10.0 * math.sin(a)])


def test_a_calm_config_keeps_the_scenario_approach_and_a_still_table():
    calm = load("calm")
    shot = draw_shot(calm, 0, 3)
    assert shot.scenario.landing_point.approach_heading_deg == calm.scenario.landing_point.approach_heading_deg
    assert all(v == 0.0 for v in shot.scenario.truth_north_mps + shot.scenario.truth_east_mps)
    assert all(l.wind_north_mps == 0.0 and l.wind_east_mps == 0.0 for l in shot.scenario.wind_table)


def test_vehicle_and_start_draws_reach_the_world():
    shot = draw_shot(WINDY, 4, 2)
    d, base = shot.drawn, WINDY.vehicle
    world = World(shot.scenario, vehicle=shot.vehicle, start_perturbation=shot.start_perturbation)
    params = world.model.params
    assert params.mass_kg == pytest.approx(base.mass_kg * (1.0 + d["d_mass_rel"]), rel=1e-15)
    assert params.izz_kgm2 == pytest.approx(base.izz_kgm2 * (1.0 + d["d_izz_rel"]), rel=1e-15)
    assert params.apparent_mass_centre_z_m == pytest.approx(base.apparent_mass_centre_z_m - d["d_com_z_m"])
    for name in AERO_COEFFICIENTS:
        assert getattr(params, name) == pytest.approx(getattr(base, name) * (1.0 + d[f"d_{name}_rel"]), rel=1e-15)
    plain = World(shot.scenario, vehicle=shot.vehicle)
    delta = world.x - plain.x  # the 6DOF state [n e d phi theta psi u v w p q r]
    assert delta[3] == pytest.approx(math.radians(d["d_start_roll_deg"]))
    assert delta[4] == pytest.approx(math.radians(d["d_start_pitch_deg"]))
    assert np.allclose(delta[6:9], [d["d_start_u_mps"], d["d_start_v_mps"], d["d_start_w_mps"]])
    assert np.all(delta[[0, 1, 2, 5, 9, 10, 11]] == 0.0)
    base_start = WINDY.scenario.start_ned_m
    assert plain.x[0] == base_start[0] + d["d_start_north_m"]
    assert plain.x[2] == base_start[2] - d["d_start_altitude_m"]


def test_a_sensor_bias_is_added_to_every_sample_and_changes_no_noise_draw():
    shot = draw_shot(load("smoke"), 4, 2)  # 600 m up: within the radar's range
    world = World(shot.scenario)
    truth = world.truth()
    bias = shot.sensor_bias
    plain = SensorSuite(shot.scenario.landing_point, np.random.default_rng(1))
    biased = SensorSuite(shot.scenario.landing_point, np.random.default_rng(1), bias=bias)
    a, b = plain.imu(0.0, truth), biased.imu(0.0, truth)
    assert np.allclose(np.subtract(b.omega_body_rad_s, a.omega_body_rad_s), bias.gyro_rad_s, atol=1e-12)
    assert np.allclose(np.subtract(b.specific_force_body_mps2, a.specific_force_body_mps2), bias.accel_mps2, atol=1e-12)
    assert b.pressure_hpa - a.pressure_hpa == pytest.approx(bias.baro_hpa, abs=1e-9)
    ra, rb = plain.radalt(0.04, truth), biased.radalt(0.04, truth)
    assert rb.height_agl_m - ra.height_agl_m == pytest.approx(bias.radalt_m, abs=1e-9)
    assert SensorSuite(shot.scenario.landing_point, np.random.default_rng(1), bias=SensorBias()).imu(0.0, truth) \
        == SensorSuite(shot.scenario.landing_point, np.random.default_rng(1)).imu(0.0, truth)


def test_a_shot_without_dispersions_flies_its_scenario_bit_for_bit():
    """The dispersion plumbing (vehicle copy, noise scaled by 1, zero biases and perturbation)
    changes nothing when nothing is drawn: the same flight as the scenario alone."""
    config = parse('scenario = "short"\n', load("smoke").path)
    shot = draw_shot(config, 0, 0)
    assert shot.start_perturbation == StartPerturbation() and shot.sensor_bias == SensorBias()
    dispersed = InProcessFlight(shot.scenario, config=config.gnc, vehicle=shot.vehicle,
                                sensor_noise=shot.sensor_noise, sensor_bias=shot.sensor_bias,
                                start_perturbation=shot.start_perturbation).run()
    plain = InProcessFlight(shot.scenario, config=config.gnc).run()
    assert dispersed.touchdown is not None and dispersed.touchdown == plain.touchdown
    assert dispersed.submodes == plain.submodes and dispersed.plans == plain.plans
    assert dispersed.touchdown_v_ned_mps == plain.touchdown_v_ned_mps
    # and a drawn mass alone lands elsewhere (the vehicle really is the one flown)
    heavier = InProcessFlight(shot.scenario, config=config.gnc,
                              vehicle=replace(shot.vehicle, mass_kg=shot.vehicle.mass_kg * 1.1)).run()
    assert heavier.touchdown != plain.touchdown
