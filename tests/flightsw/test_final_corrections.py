"""The Final Corrections law (flightsw/guidance/final.py), on the pure core."""

from __future__ import annotations

import math

import pytest

from flightsw.config import GncConfig
from flightsw.guidance.final import FinalCorrections
from flightsw.guidance.interface import GuidanceInput
from flightsw.modes.submode import Submode
from links.messages import NavState
from links.wind_table import NO_TABLE

APPROACH_DEG = 30.0


def _inp(along_m, right_m, h_m=300.0, wind_ne=(0.0, 0.0)):
    """The vehicle ``along_m`` along the approach line from the landing point (negative: before
    it) and ``right_m`` to its right, heading along the approach."""
    a = math.radians(APPROACH_DEG)
    n = along_m * math.cos(a) - right_m * math.sin(a)
    e = along_m * math.sin(a) + right_m * math.cos(a)
    nav = NavState(0.0, True, (n, e, -h_m), (14.0 * math.cos(a), 14.0 * math.sin(a), 4.4), (0.0, 0.0, a),
                   (0.0, 0.0, 0.0), h_m, "radalt", wind_ne, a)
    return GuidanceInput(nav, Submode.FINAL, a, NO_TABLE, 150.0)


def _relative_deg(out) -> float:
    return math.degrees(out.hdg_cmd_rad) - APPROACH_DEG


def test_on_the_line_in_still_air_it_flies_the_approach_and_brakes_only_for_an_overshoot():
    c = GncConfig()
    law = FinalCorrections(c)
    glide_m = 300.0 * c.airspeed_mps / c.sink_mps  # about 1130 m ahead at this height
    short = law.update(_inp(-glide_m - 300.0, 0.0))
    long = law.update(_inp(-glide_m + 60.0, 0.0))  # the brakes take out about 115 m from 300 m
    very_long = law.update(_inp(-100.0, 0.0))
    assert _relative_deg(short) == pytest.approx(0.0, abs=1e-9)
    assert short.delta_s_cmd == c.delta_s_terminal  # an undershoot is not flown out with brakes
    assert c.delta_s_terminal < long.delta_s_cmd < c.fc_delta_s_max
    assert very_long.delta_s_cmd == c.fc_delta_s_max


def test_a_lateral_offset_is_steered_out_towards_the_line_within_the_intercept_angle():
    c = GncConfig()
    law = FinalCorrections(c)
    right = law.update(_inp(-1000.0, 60.0))
    far_left = law.update(_inp(-1000.0, -2000.0))
    assert -c.fc_intercept_max_deg < _relative_deg(right) < 0.0  # to the left, back to the line
    assert _relative_deg(far_left) == pytest.approx(c.fc_intercept_max_deg, abs=1e-6)


def test_it_crabs_into_a_crosswind_on_the_line():
    law = FinalCorrections(GncConfig())
    a = math.radians(APPROACH_DEG)
    from_right = (-4.0 * -math.sin(a), -4.0 * math.cos(a))  # 4 m/s towards the left of the approach
    out = law.update(_inp(-1000.0, 0.0, wind_ne=from_right))
    assert _relative_deg(out) == pytest.approx(math.degrees(math.asin(4.0 / 16.9)), abs=1.5)  # into the wind, right
