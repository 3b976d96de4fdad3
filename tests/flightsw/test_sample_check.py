"""Input checks at the link boundary (flightsw/nav/sample_check.py): one case per refusal reason."""

import math

import pytest

from flightsw.config import GncConfig
from flightsw.nav.sample_check import SampleCheck, Verdict
from links.geodesy import ned_to_geodetic
from links.messages import GpsSample, ImuSample, LandingPoint, RadaltSample

LP = LandingPoint(43.6, 1.37, 150.0, 0.0)
LEVEL = (1.0, 0.0, 0.0, 0.0)


def gps(t_s, north_m=-800.0, alt_above_lp_m=500.0, v=(16.0, 0.0, 4.4)):
    lat, lon, alt = ned_to_geodetic(north_m, 0.0, -alt_above_lp_m, LP.lat_deg, LP.lon_deg, LP.alt_m)
    return GpsSample(t_s, lat, lon, alt, v, 3)


def imu(t_s, quat=LEVEL, accel=(0.0, 0.0, -9.8), gyro=(0.0, 0.0, 0.01), p_hpa=950.0):
    return ImuSample(t_s, accel, gyro, quat, p_hpa)


def radalt(t_s, h_m):
    return RadaltSample(t_s, h_m, True)


@pytest.fixture
def check():
    return SampleCheck(GncConfig())


def test_good_samples_pass_and_a_resend_is_a_repeat_not_a_refusal(check):
    assert check.gps(gps(0.0), None) is Verdict.ACCEPT
    assert check.imu(imu(0.0), None) is Verdict.ACCEPT
    assert check.radalt(radalt(0.0, 500.0), None, LP) is Verdict.ACCEPT
    assert check.imu(imu(0.0), 0.0) is Verdict.REPEAT
    assert check.imu(imu(0.04), 0.0) is Verdict.ACCEPT
    assert sum(check.refused.values()) == 0


@pytest.mark.parametrize("sample, reason", [
    (imu(1.0, quat=(math.nan,) * 4), "non_finite"),
    (imu(1.0, quat=(0.9, 0.0, 0.0, 0.0)), "bad_quaternion"),
    (imu(1.0, accel=(0.0, 0.0, -500.0)), "out_of_range"),
    (imu(1.0, gyro=(0.0, 0.0, 30.0)), "out_of_range"),
    (imu(1.0, p_hpa=0.0), "out_of_range"),
    (imu(1.0, accel=(math.inf, 0.0, 0.0)), "non_finite"),
    (imu(1e6), "time_future"),
    (imu(0.5), "time_order"),
])
def test_imu_refusals_are_counted_by_reason(check, sample, reason):
    assert check.imu(imu(0.96), None) is Verdict.ACCEPT
    assert check.imu(sample, 0.96) is Verdict.REFUSE
    assert check.refused == {reason: 1}
    assert check.imu(imu(1.0), 0.96) is Verdict.ACCEPT  # the refused sample did not become the new time


def test_an_attitude_message_is_checked_on_arrival(check):
    assert check.attitude((math.nan,) * 4, (0.0, 0.0, 0.0)) is Verdict.REFUSE
    assert check.attitude((0.5, 0.5, 0.5, 0.5), (0.0, 0.0, 0.0)) is Verdict.ACCEPT
    assert check.refused == {"non_finite": 1}


def test_a_gps_fix_out_of_reach_of_the_last_one_is_refused_until_a_consistent_pair_reanchors(check):
    c = GncConfig()
    assert check.gps(gps(0.0), None) is Verdict.ACCEPT
    assert check.gps(gps(0.2, north_m=-796.8), 0.2) is Verdict.ACCEPT
    assert check.gps(gps(0.4, north_m=5000.0), 0.4) is Verdict.REFUSE  # 5.8 km in 0.2 s
    assert check.refused == {"gps_jump": 1}
    # the vehicle really is somewhere else (the last good fix was wrong): after the
    # configured refusals in a row, two fixes consistent with each other are believed
    verdicts = [check.gps(gps(0.4 + 0.2 * k, north_m=5000.0 + 3.2 * k), 0.4 + 0.2 * k)
                for k in range(1, c.gps_jump_reanchor + 2)]
    assert verdicts[-1] is Verdict.ACCEPT and Verdict.REFUSE in verdicts


@pytest.mark.parametrize("sample, reason", [
    (gps(1.0, v=(500.0, 0.0, 0.0)), "out_of_range"),
    (GpsSample(1.0, math.nan, 1.37, 650.0, (16.0, 0.0, 4.4), 3), "non_finite"),
    (GpsSample(1.0, 43.6, 1.37, 1e6, (16.0, 0.0, 4.4), 3), "out_of_range"),
])
def test_gps_field_refusals(check, sample, reason):
    assert check.gps(sample, 0.96) is Verdict.REFUSE and check.refused == {reason: 1}


def test_a_radar_height_far_from_the_gps_height_is_refused(check):
    assert check.gps(gps(0.0, alt_above_lp_m=275.0), None) is Verdict.ACCEPT
    assert check.radalt(radalt(0.04, 0.3), 0.0, LP) is Verdict.REFUSE  # one wild sample at 275 m
    assert check.radalt(radalt(0.08, 272.0), 0.04, LP) is Verdict.ACCEPT
    assert check.radalt(radalt(0.12, 1e4), 0.08, LP) is Verdict.REFUSE
    assert check.refused == {"radalt_inconsistent": 1, "out_of_range": 1}
    assert check.radalt(RadaltSample(0.16, math.nan, False), 0.12, LP) is Verdict.ACCEPT  # not valid: no height
