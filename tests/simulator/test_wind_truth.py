"""Wind truth: MIL-F-8785C shear and Dryden turbulence, seeded; the ground's knowledge error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.environment.wind import (
    FT_M,
    KT_MPS,
    SHEAR_ROUGHNESS_M,
    SHEAR_TOP_M,
    DrydenTurbulence,
    WindProfile,
    WindTruth,
    dryden_scales,
    knowledge_error_profile,
    log_shear_factor,
)
from links.wind_table import WindTable, WindTableError


def _profile() -> WindProfile:
    return WindProfile(np.array([0.0, 1000.0, 3000.0]), np.array([4.0, 8.0, 12.0]), np.array([0.0, -3.0, 2.0]))


def test_log_shear_is_the_mil_f_8785c_law():
    # W(h)/W(top) = ln(h/z0)/ln(top/z0); 20 ft vs 300 m: about 0.556
    expected = math.log(20 * FT_M / SHEAR_ROUGHNESS_M) / math.log(SHEAR_TOP_M / SHEAR_ROUGHNESS_M)
    assert log_shear_factor(20 * FT_M) == pytest.approx(expected)
    assert log_shear_factor(SHEAR_TOP_M) == 1.0 and log_shear_factor(2000.0) == 1.0
    assert log_shear_factor(0.0) == 0.0
    heights = np.linspace(1.0, SHEAR_TOP_M, 50)
    assert np.all(np.diff([log_shear_factor(h) for h in heights]) > 0.0)


def test_truth_joins_the_table_continuously_at_the_top_of_the_shear_layer():
    truth = WindTruth(_profile())
    below = truth.mean_wind_ned_mps(SHEAR_TOP_M - 1e-6)
    above = truth.mean_wind_ned_mps(SHEAR_TOP_M + 1e-6)
    np.testing.assert_allclose(below, above, atol=1e-4)
    assert np.linalg.norm(truth.mean_wind_ned_mps(2.0)) < np.linalg.norm(above)
    no_shear = WindTruth(_profile(), shear=False)
    np.testing.assert_allclose(no_shear.mean_wind_ned_mps(50.0), _profile().wind_ned_mps(0.0, np.array([0, 0, -50.0])))


def test_dryden_scales_follow_the_low_altitude_formulas():
    h_ft = 500.0
    s = dryden_scales(h_ft * FT_M, "moderate")
    sigma_w = 0.1 * 30.0 * KT_MPS
    assert s.sigma_w_mps == pytest.approx(sigma_w)
    assert s.sigma_u_mps == pytest.approx(sigma_w / (0.177 + 0.000823 * h_ft) ** 0.4)
    assert s.l_w_m == pytest.approx(h_ft * FT_M)
    assert s.l_u_m == pytest.approx(h_ft / (0.177 + 0.000823 * h_ft) ** 1.2 * FT_M)
    assert dryden_scales(3000.0, "light").l_u_m == pytest.approx(1750.0 * FT_M)
    with pytest.raises(ValueError, match="turbulence intensity"):
        dryden_scales(100.0, "extreme")


@pytest.mark.parametrize("intensity", ["light", "moderate", "severe"])
def test_dryden_gusts_have_the_specified_intensity(intensity):
    altitude = 100.0
    turb = DrydenTurbulence(intensity, np.random.default_rng(1234))
    gusts = np.array([turb.step(0.04, altitude, 16.0, np.array([5.0, 0.0, 0.0])) for _ in range(60000)])
    s = dryden_scales(altitude, intensity)
    np.testing.assert_allclose(gusts.std(axis=0), [s.sigma_u_mps, s.sigma_v_mps, s.sigma_w_mps], rtol=0.15)
    assert abs(gusts.mean(axis=0)).max() < 0.25 * s.sigma_w_mps + 0.1


def test_turbulence_is_reproducible_from_the_seed_and_needs_one():
    def run(seed):
        truth = WindTruth(_profile(), "moderate", np.random.default_rng(seed))
        return np.array([truth.wind_ned_mps(0.04 * k, np.array([0.0, 0.0, -400.0])) for k in range(200)])
    np.testing.assert_array_equal(run(7), run(7))
    assert not np.allclose(run(7), run(8))
    with pytest.raises(ValueError, match="seeded"):
        WindTruth(_profile(), "light")


def test_same_time_gives_the_same_gust():
    truth = WindTruth(_profile(), "severe", np.random.default_rng(3))
    pos = np.array([0.0, 0.0, -200.0])
    truth.wind_ned_mps(0.0, pos)
    first = truth.wind_ned_mps(0.04, pos)
    np.testing.assert_array_equal(first, truth.wind_ned_mps(0.04, pos))


def test_knowledge_error_is_bounded_correlated_and_seeded():
    truth = _profile()
    believed = knowledge_error_profile(truth, np.random.default_rng(11), sigma_mps=3.0, correlation_m=800.0)
    alt = believed.altitude_m
    err = np.column_stack([believed.north_mps - np.interp(alt, truth.altitude_m, truth.north_mps),
                           believed.east_mps - np.interp(alt, truth.altitude_m, truth.east_mps)])
    assert np.hypot(err[:, 0], err[:, 1]).max() <= 5.0 + 1e-9
    assert np.abs(err).max() > 0.1
    lag1 = np.corrcoef(err[:-1, 0], err[1:, 0])[0, 1]
    assert lag1 > 0.6  # 50 m spacing, 800 m correlation: a = 0.94 (61-sample estimate)
    again = knowledge_error_profile(truth, np.random.default_rng(11), sigma_mps=3.0, correlation_m=800.0)
    np.testing.assert_array_equal(again.north_mps, believed.north_mps)
    # the table the ground uploads, in the uplink's own type, validated by its rules
    assert isinstance(believed, WindTable) and believed.version == 1 and len(believed.layers) == alt.size
    assert knowledge_error_profile(truth, np.random.default_rng(11), 3.0, 800.0, version=7).version == 7
    with pytest.raises(WindTableError, match="layers, the limit is"):
        knowledge_error_profile(truth, np.random.default_rng(11), 3.0, 800.0, spacing_m=10.0)
