"""Lissaman-Brown apparent mass (eqs. 35-40) and the eq. (80) mass matrix."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.dynamics.apparent_mass import (
    apparent_matrices_body,
    canopy_rotation,
    generalized_mass_matrix,
    lissaman_brown_volumes,
    skew,
)
from simulator.vehicles.loader import load_vehicle


def test_heavy_apparent_mass_reproduces_the_published_numbers():
    p = load_vehicle("heavy")
    vol = lissaman_brown_volumes(p.span_m, p.chord_m, p.thickness_m, p.arc_height_m)
    rho = 1.225
    published = {"a_m3": 9.39, "b_m3": 18.75, "c_m3": 336.64, "ia_m5": 4720.0, "ib_m5": 440.0, "ic_m5": 180.0}
    for field, value in published.items():
        assert rho * getattr(vol, field) == pytest.approx(value, rel=0.015), field


def test_flat_thin_canopy_limits():
    # no arc, no thickness: only the heave mass C and the roll/pitch inertias remain
    vol = lissaman_brown_volumes(10.0, 2.0, 1e-9, 0.0)
    assert vol.a_m3 == pytest.approx(0.0, abs=1e-12) and vol.b_m3 == pytest.approx(0.0, abs=1e-12)
    assert vol.c_m3 == pytest.approx(0.785 * (5.0 / 6.0) * 10.0 * 4.0)
    assert vol.ic_m5 == pytest.approx(0.0, abs=1e-9)


def test_rigging_rotation_mixes_surge_and_heave():
    vol = lissaman_brown_volumes(14.3, 5.8, 0.87, 2.16)
    i_am, i_ai = apparent_matrices_body(vol, math.radians(-12.0), 1.225)
    assert np.allclose(i_am, i_am.T) and np.allclose(i_ai, i_ai.T)
    assert i_am[0, 2] != 0.0 and i_am[0, 1] == 0.0
    assert np.trace(i_am) == pytest.approx(1.225 * (vol.a_m3 + vol.b_m3 + vol.c_m3))
    r = canopy_rotation(0.3)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)


def test_skew_is_the_cross_product():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b))


def test_mass_matrix_without_apparent_mass_is_block_diagonal():
    inertia = np.diag([3.0, 4.0, 5.0])
    zero = np.zeros((3, 3))
    m = generalized_mass_matrix(2.0, inertia, zero, zero, np.array([0.0, 0.0, -1.0]))
    np.testing.assert_allclose(m, np.block([[2.0 * np.eye(3), zero], [zero, inertia]]))
