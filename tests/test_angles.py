"""The one angle wrap (links/angles.py): range, identity modulo 2 pi, floats and arrays alike."""

import math

import numpy as np
import pytest

from links.angles import angle_diff_rad, wrap_2pi, wrap_pi


def test_wrap_pi_range_and_identity_modulo_two_pi():
    a = np.random.default_rng(3).uniform(-50.0, 50.0, 10_000)
    w = wrap_pi(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)


def test_float_and_array_give_the_same_bits():
    a = np.random.default_rng(4).uniform(-20.0, 20.0, 500)
    assert [wrap_pi(float(x)) for x in a] == wrap_pi(a).tolist()
    assert [wrap_2pi(float(x)) for x in a] == wrap_2pi(a).tolist()
    assert isinstance(wrap_pi(1.0), float)


def test_angle_difference_is_four_quadrant():
    assert angle_diff_rad(0.0, math.pi) == pytest.approx(-math.pi)        # opposite: pi, never 0
    assert angle_diff_rad(math.radians(350), math.radians(10)) == pytest.approx(math.radians(-20))
    assert angle_diff_rad(math.radians(-170), math.radians(170)) == pytest.approx(math.radians(20))
    assert angle_diff_rad(2 * math.pi, 0.0) == pytest.approx(0.0)
    assert wrap_2pi(-0.5) == pytest.approx(2 * math.pi - 0.5)
