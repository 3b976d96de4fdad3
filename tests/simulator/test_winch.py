"""Winches: first-order lag, rate limit, saturation; the WinchPair API."""

from __future__ import annotations

import math

import pytest

from links.deflection import LineDeflection
from simulator.actuators.winch import WinchPair, WinchParams


def test_small_steps_follow_a_first_order_lag():
    winch = WinchPair(WinchParams(rate_limit_per_s=10.0, time_constant_s=0.5))
    for _ in range(25):  # 0.5 s = one time constant
        pos = winch.step(LineDeflection(0.0, 0.2), 0.02)
    assert pos.right == pytest.approx(0.2 * (1.0 - math.exp(-1.0)), rel=1e-9)
    assert pos.left == 0.0


def test_large_steps_are_rate_limited():
    winch = WinchPair(WinchParams(rate_limit_per_s=0.5, time_constant_s=0.2))
    pos = winch.step(LineDeflection(1.0, 0.0), 0.04)
    assert pos.left == pytest.approx(0.02)
    for _ in range(100):
        pos = winch.step(LineDeflection(1.0, 0.0), 0.04)
    assert pos.left == pytest.approx(1.0, abs=1e-3)


def test_commands_are_saturated_and_nan_is_neutral():
    winch = WinchPair(WinchParams(time_constant_s=0.0, rate_limit_per_s=100.0), LineDeflection(0.5, 0.5))
    pos = winch.step(LineDeflection(2.0, float("nan")), 0.04)
    assert pos == LineDeflection(1.0, 0.0)


def test_zero_time_constant_is_the_pure_rate_limiter():
    winch = WinchPair(WinchParams(rate_limit_per_s=0.5, time_constant_s=0.0))
    assert winch.step(LineDeflection(0.01, 0.0), 0.04).left == pytest.approx(0.01)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="time_constant_s"):
        WinchParams(time_constant_s=-1.0)
    with pytest.raises(ValueError, match="rate_limit_per_s"):
        WinchParams(rate_limit_per_s=0.0)
