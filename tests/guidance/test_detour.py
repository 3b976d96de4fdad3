"""The simple law's way round the no-fly zones (flightsw/guidance/zones.py: detour_point_ne_m)."""

import numpy as np
import pytest

from flightsw.guidance.problem import PolygonZone
from flightsw.guidance.zones import DETOUR_CLEARANCE_M, crosses_any_zone, detour_point_ne_m

SQUARE = PolygonZone(((1000.0, -250.0), (1000.0, 250.0), (1500.0, 250.0), (1500.0, -250.0)))
WALL = PolygonZone(((400.0, -2000.0), (400.0, 100.0), (450.0, 100.0), (450.0, -2000.0)))


def _fly(start, goal, zones, steps=20):
    """Follow the detour's points to the goal; the legs flown."""
    legs, here = [], start
    for _ in range(steps):
        nxt = detour_point_ne_m(here, goal, zones) or goal
        legs.append((here, nxt))
        if nxt == goal:
            return legs
        here = nxt
    raise AssertionError("no way to the goal")


def test_a_clear_leg_needs_no_detour():
    assert detour_point_ne_m((2500.0, 400.0), (-500.0, 400.0), [SQUARE]) is None
    assert detour_point_ne_m((2500.0, 0.0), (0.0, 0.0), []) is None


@pytest.mark.parametrize("start, zones", [((2500.0, 100.0), [SQUARE]), ((2500.0, -100.0), [SQUARE]),
                                          ((2500.0, 0.0), [SQUARE, WALL])])
def test_the_way_round_goes_by_the_corners_and_crosses_nothing(start, zones):
    goal = (0.0, 0.0)
    corner = detour_point_ne_m(start, goal, zones)
    grown = [c for z in zones for c in z.vertices_ne_m]
    # a corner of a zone, pushed out by the clearance (the nearest corner of the short side)
    assert min(np.hypot(corner[0] - n, corner[1] - e) for n, e in grown) == pytest.approx(
        DETOUR_CLEARANCE_M * np.sqrt(2.0), rel=1e-6)
    legs = _fly(start, goal, zones)
    for a, b in legs:
        assert not crosses_any_zone([a[0], b[0]], [a[1], b[1]], zones)
    assert len(legs) >= (3 if len(zones) == 2 else 2)
    # the short side: starting east of the axis it goes round the east corner, and vice versa
    if len(zones) == 1:
        assert np.sign(corner[1]) == np.sign(start[1])


def test_from_inside_a_zone_the_way_out_is_the_nearest_and_into_one_there_is_none():
    out = detour_point_ne_m((1010.0, 0.0), (0.0, 0.0), [SQUARE])   # 10 m inside the south edge
    assert out == pytest.approx((1000.0 - DETOUR_CLEARANCE_M, 0.0))
    assert detour_point_ne_m((2500.0, 0.0), (1200.0, 0.0), [SQUARE]) is None
