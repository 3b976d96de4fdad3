"""The direct method: coefficients of system (155) (ERRATA eq. 157), nodes, time, heading."""

import math

import numpy as np
import pytest

from flightsw.guidance import direct_method as dm
from links.angles import wrap_pi


def _random_bc(rng, count):
    return dm.boundary_conditions(rng.normal(0, 2000, (count, 2)), rng.uniform(-np.pi, np.pi, count),
                                  rng.normal(0, 0.1, count), rng.normal(0, 500, (count, 2)),
                                  rng.uniform(-np.pi, np.pi, count), rng.normal(0, 0.05, count),
                                  rng.uniform(10, 20, count))


def test_coefficients_meet_all_twelve_boundary_conditions():
    rng = np.random.default_rng(0)
    bc = _random_bc(rng, 2000)
    tau = rng.uniform(5.0, 1500.0, 2000)
    coef = dm.coefficients(bc, tau)
    got = dm.boundary_values(coef, tau)          # (count, 2 axes, 6 conditions) = 12 per member
    scale = np.maximum(1.0, np.abs(bc))
    assert got.shape == bc.shape == (2000, 2, 6)
    assert np.max(np.abs(got - bc) / scale) < 1e-9
    # and absolutely (m, m/s, m/s^2) over the tau_f the solver meets (about 0.05-4 T_m)
    typical = tau <= 600.0
    assert np.max(np.abs(got - bc)[typical]) < 1e-9


def test_closed_form_equals_solving_system_155():
    rng = np.random.default_rng(1)
    bc = _random_bc(rng, 200)
    tau = rng.uniform(5.0, 1500.0, 200)
    scale = np.stack([np.ones(200), np.ones(200), tau, tau, tau ** 2, tau ** 2], -1)[:, None, :]
    solved = np.linalg.solve(dm.SYSTEM_155, (bc * scale)[..., None])[..., 0]
    assert np.allclose(dm.coefficients(bc, tau), solved, rtol=1e-10, atol=1e-7)


def test_a1_uses_the_corrected_sign_of_eq_157():
    x0, xf, v0, vf, acc0, accf, tau = 100.0, 700.0, 3.0, -2.0, 0.02, -0.01, 250.0
    bc = np.array([[x0, xf, v0, vf, acc0, accf], [0, 0, 0, 0, 0, 0]], dtype=float)
    a1 = dm.coefficients(bc, tau)[0, 1]
    assert a1 == pytest.approx((xf - x0) - tau ** 2 * (2 * acc0 + accf) / 6)
    assert a1 != pytest.approx(-(x0 - xf) + tau ** 2 * (2 * acc0 + accf) / 6)  # the printed sign


def test_polynomial_in_tau_and_chord_model_agree_with_direct_evaluation():
    rng = np.random.default_rng(2)
    bc = _random_bc(rng, 4)
    tau = rng.uniform(20, 900, (4, 7))
    poly = dm.coefficient_polynomial(bc)
    coef = dm.coefficients(bc[:, None], tau)
    assert np.allclose(poly[0][:, None] + tau[..., None, None] * poly[1][:, None]
                       + tau[..., None, None] ** 2 * poly[2][:, None], coef)
    u = dm.virtual_grid(20, 4)
    model = dm.ChordModel(bc, u, 15.0)
    assert np.allclose(model.total_time_s(tau), dm.total_time_s(coef, 15.0, dm.basis(u)[0]))


def test_nodes_time_and_heading_of_a_straight_member():
    # straight along north at V: tau_f = T gives the linear member, u evenly spaced in time
    v, t_m = 15.0, 300.0
    bc = dm.boundary_conditions((0.0, 0.0), 0.0, 0.0, (v * t_m, 0.0), 0.0, 0.0, v)
    coef = dm.coefficients(bc, t_m)
    traj = dm.evaluate(coef, v, dm.virtual_grid(20))
    assert traj.north_m.shape == (20,)
    assert np.allclose(traj.dt_s, t_m / 19)                # (178): chord / V
    assert traj.total_time_s == pytest.approx(t_m)         # (180)
    assert np.allclose(traj.heading_rad, 0.0)              # (187)
    assert np.allclose(traj.hdr_rad_s, 0.0)                # (189)


def test_heading_at_the_end_nodes_is_the_boundary_heading_and_negative_tau_reverses_it():
    rng = np.random.default_rng(3)
    bc = _random_bc(rng, 50)
    psi_i = np.arctan2(bc[:, 1, 2], bc[:, 0, 2])
    psi_f = np.arctan2(bc[:, 1, 3], bc[:, 0, 3])
    tau = rng.uniform(50, 900, 50)
    u = dm.virtual_grid(20, 2)
    traj = dm.evaluate(dm.coefficients(bc, tau), 15.0, u, tau_f=tau)
    assert np.allclose(wrap_pi(traj.heading_rad[:, 0] - psi_i), 0, atol=1e-9)
    assert np.allclose(wrap_pi(traj.heading_rad[:, -1] - psi_f), 0, atol=1e-9)
    # the unphysical members of Fig. 4-5: a negative tau_f flies every boundary backwards
    back = dm.evaluate(dm.coefficients(bc, -tau), 15.0, u, tau_f=-tau)
    assert np.allclose(np.abs(wrap_pi(back.heading_rad[:, 0] - psi_i)), math.pi, atol=1e-9)


def test_heading_rate_is_the_finite_difference_of_the_heading():
    rng = np.random.default_rng(4)
    bc = _random_bc(rng, 3)
    traj = dm.evaluate(dm.coefficients(bc, 400.0), 15.0, dm.virtual_grid(20, 3))
    expected = wrap_pi(np.diff(traj.heading_rad, axis=-1)) / traj.dt_s
    assert np.allclose(traj.hdr_rad_s, expected)
