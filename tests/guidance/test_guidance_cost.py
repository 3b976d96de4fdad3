"""Cost (198), angle difference, no-fly zones, classification thresholds, parameters."""

import math

import numpy as np
import pytest

from flightsw.guidance.cost import DEG, classify, cost_terms
from flightsw.guidance.zones import crosses_any_zone
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.problem import CircleZone, PolygonZone
from links.angles import angle_diff_rad

P = GuidanceParams()


def test_angle_difference_is_four_quadrant():
    assert abs(angle_diff_rad(0.0, math.pi)) == pytest.approx(math.pi)
    assert abs(angle_diff_rad(math.pi / 2, -math.pi / 2)) == pytest.approx(math.pi)
    assert abs(angle_diff_rad(3 * math.pi / 4, -math.pi / 4)) == pytest.approx(math.pi)
    assert angle_diff_rad(2 * math.pi, 0.0) == pytest.approx(0.0)
    assert angle_diff_rad(170 * DEG, -170 * DEG) == pytest.approx(-20 * DEG)
    assert angle_diff_rad(-170 * DEG, 170 * DEG) == pytest.approx(20 * DEG)
    a = np.random.default_rng(0).uniform(-10, 10, 1000)
    d = angle_diff_rad(a, a + math.pi)
    assert np.allclose(np.abs(d), math.pi)


def test_zone_crossing_checks_whole_segments_not_only_samples():
    square = PolygonZone(((0, 0), (0, 100), (100, 100), (100, 0)))
    # one path per row: through the middle, beside it, across with no sample inside
    north = np.array([[50.0, 50.0, 50.0], [150.0, 150.0, 150.0], [50.0, 50.0, 50.0]])
    east = np.array([[-50.0, 50.0, 150.0], [-50.0, -30.0, -10.0], [-50.0, 150.0, 350.0]])
    assert crosses_any_zone(north, east, [square]).tolist() == [True, False, True]
    corner = (np.array([-10.0, 30.0]), np.array([90.0, 130.0]))   # cuts the corner (0, 100): ends outside
    assert crosses_any_zone(*corner, [square])
    concave = PolygonZone(((0, 0), (100, 0), (100, 100), (50, 10), (0, 100)))
    assert not crosses_any_zone(np.array([60.0, 60.0]), np.array([40.0, 60.0]), [concave])   # in the notch
    assert crosses_any_zone(np.array([5.0, 5.0]), np.array([40.0, 60.0]), [concave])
    c = CircleZone(10, 10, 5)
    # a chord passing 2.9 m from the centre between samples 20 m away from it
    assert crosses_any_zone(np.array([-4.1, 17.9]), np.array([2.0, 24.0]), [c])
    assert not crosses_any_zone(np.array([0.0, 0.0]), np.array([-10.0, 30.0]), [c])   # 10 m away
    hits = crosses_any_zone(np.array([[50.0], [13.0], [500.0]]), np.array([[50.0], [13.0], [500.0]]), [square, c])
    assert hits.tolist() == [True, True, False]
    assert crosses_any_zone(np.array([0.0, np.nan]), np.array([500.0, 500.0]), [c])   # unknown track
    assert not crosses_any_zone(north, east, []).any()


def _terms(rates_deg, heading_i=0.0, heading_f=0.0, zones=(), time=300.0):
    n = np.linspace(0, 1000, 5)
    e = np.zeros(5)
    return cost_terms(n, e, time, np.asarray(rates_deg) * DEG, heading_i, heading_f, 0.0, 0.0, 300.0, P, zones)


def test_rate_penalty_uses_the_absolute_rate_beyond_lim2():
    right = _terms([0, 11, 2, 0])
    left = _terms([0, -11, 2, 0])
    assert right.total == pytest.approx(left.total) and right.total == pytest.approx(P.k_psidot * 11)
    assert _terms([0, 9.9, -9.9, 0]).total == pytest.approx(0.0)
    assert _terms([10, -10, 0, 0]).rate_sum_deg_s == pytest.approx(20)


def test_heading_time_and_nfz_terms():
    assert _terms([0] * 4, heading_i=math.pi).total == pytest.approx(P.k_psi * math.pi ** 2)
    assert _terms([0] * 4, time=303.0).total == pytest.approx(9.0)
    zone = CircleZone(500, 0, 10)
    assert _terms([0] * 4, zones=(zone,)).total == pytest.approx(P.k_nfz)


@pytest.mark.parametrize("tr, rate, expected", [
    (0.0, 6.99, 0), (0.0099, 0.0, 0), (0.0, 7.0, 1), (0.0, 9.99, 1), (0.0, 10.0, 2),
    (0.01, 0.0, 2), (0.02, 3.0, 2)])
def test_classes_follow_the_errata_thresholds(tr, rate, expected):
    assert int(classify(tr * 300.0, rate, 0.0, 0.0, False, 300.0, P)) == expected


def test_unphysical_and_nfz_are_unacceptable():
    assert int(classify(0.0, 1.0, math.pi, 0.0, False, 300.0, P)) == 2
    assert int(classify(0.0, 1.0, 0.0, 0.0, True, 300.0, P)) == 2


def test_params_defaults_and_validation():
    assert (P.tr_max, P.psidot_lim1_deg_s, P.psidot_lim2_deg_s, P.nodes) == (0.01, 7.0, 10.0, 20)
    with pytest.raises(KeyError, match="psidot_lim3"):
        GuidanceParams.from_mapping({"psidot_lim3_deg_s": 1.0})
    with pytest.raises(TypeError):
        GuidanceParams.from_mapping({"nodes": 20.5})
    with pytest.raises(ValueError):
        GuidanceParams.from_mapping({"tr_max": -1.0})
    with pytest.raises(ValueError):
        GuidanceParams.from_mapping({"psidot_lim1_deg_s": 12.0})
    assert GuidanceParams.from_mapping({"nodes": 30}).nodes == 30
    assert all(unit and doc for _, _, unit, doc in GuidanceParams.fields_table())
