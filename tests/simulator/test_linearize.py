"""Linearisation about trim: numerical (linmod-like) vs analytical (eqs. 117/119), ZOH."""

from __future__ import annotations

import math

import numpy as np
import pytest

from links.deflection import SymAsym
from simulator.dynamics import StartState, make_model
from simulator.linearize import (
    ANALYTICAL_FORMS,
    analytical_reduced,
    numerical_9state,
    numerical_reduced,
    table5_comparison,
    zoh,
)

RHO = 1.225


@pytest.mark.parametrize("vehicle", ["snowflake", "space_rider_class", "heavy"])
def test_complete_analytical_model_matches_the_numerical_one(vehicle):
    result = table5_comparison(vehicle, form="complete")
    print(f"\n{vehicle} analytical A\n{result['a_analytical']}\nnumerical A\n{result['a_numerical']}")
    np.testing.assert_allclose(result["a_analytical"], result["a_numerical"], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(result["b_analytical"], result["b_numerical"], rtol=1e-5, atol=1e-7)


def test_eq116_matches_the_large_vehicle_but_the_yaw_from_roll_rate_term():
    """Eq. (116), all four rate derivatives through J^-1, like Table 5 (matrix entries 1-based,
    A_ij = row i, column j of the (phi, psi, p, r) model): kinematic rows exact, the roll and yaw
    damping (A33, A44) and the roll-from-yaw-rate term A34 within a few %, B within 1 %. A43
    (yaw acceleration from roll rate) is off by about 10 %: it holds the apparent-mass velocity
    coupling ``S(omega) I_AM v`` that eq. (116) leaves out (the ``complete`` form keeps it)."""
    result = table5_comparison("space_rider_class", form="eq116")
    err = result["a_error_percent"]
    assert np.all(err[0:2] < 1e-6)
    # A34 1.6 % since the strip-theory Cn_r (issue 10 item 10; 0.5 % with the old Cn_r -0.27)
    assert err[2, 2] < 5.0 and err[2, 3] < 2.0 and err[3, 3] < 1.0
    assert 5.0 < err[3, 2] < 20.0
    assert np.all(result["b_error_percent"] < 1.0)


def test_printed_eq117_drops_the_cross_rate_terms_of_the_large_vehicle():
    """Eq. (117) as printed keeps Clp in the p column and Cnr in the r column only: the roll damping
    stays within 10 %, the yaw damping within 25 % (17.5 %: with the strip-theory Cn_r -0.038 of
    issue 10 item 10, the yaw acceleration from Cl_r through J31i is no longer small beside
    J33i K Cn_r; it was within 10 % with Cn_r -0.27), the cross terms A34 and A43 are far off
    (Clr, Cnp dropped)."""
    err = table5_comparison("space_rider_class", form="eq117")["a_error_percent"]
    assert err[2, 2] < 10.0 and err[3, 3] < 25.0
    assert err[2, 3] > 20.0 and err[3, 2] > 100.0


def test_printed_eq117_misses_the_apparent_mass_coupling_of_the_small_vehicle():
    """The thesis' simplification drops first-order apparent-mass terms; for Snowflake they matter."""
    result = table5_comparison("snowflake", form="eq117")
    assert result["a_error_percent"][2, 2] > 20.0
    assert result["a_error_percent"][3, 3] < 2.0  # yaw damping still right
    assert np.all(result["b_error_percent"] < 0.1)


def test_unknown_analytical_form_is_refused():
    model = make_model("snowflake")
    with pytest.raises(ValueError, match="form must be one of"):
        analytical_reduced(model, model.glide_trim(0.0, RHO), RHO, form="eq118")
    assert ANALYTICAL_FORMS == ("eq117", "eq116", "complete")


def test_nine_state_model_has_the_kinematics_of_eq_6_and_predicts_the_nonlinear_response():
    model = make_model("space_rider_class")
    x0 = model.initial_state(StartState((0.0, 0.0, -2000.0), 0.0, 0.0), np.zeros(3), RHO)
    lin = numerical_9state(model, x0, (0.0, 0.0), RHO)
    theta0 = x0[4]
    assert lin.a[2, 5] == pytest.approx(1.0 / math.cos(theta0), rel=1e-6)  # psi' = r / cos(theta)
    assert lin.a[0, 5] == pytest.approx(math.tan(theta0), rel=1e-6)
    assert lin.a[1, 4] == pytest.approx(1.0, rel=1e-6)
    # small asymmetric step: the ZOH-discretised linear model tracks the nonlinear one
    dt, steps, da = 0.04, 100, 0.02
    ad, bd = zoh(lin.a, lin.b, dt)
    z = np.zeros(9)
    x = x0.copy()
    for _ in range(steps):
        z = ad @ z + bd @ np.array([0.0, da])
        x = model.step(x, dt, SymAsym(0.0, da), np.zeros(3), RHO)
    nonlinear = np.array([x[3], x[4] - theta0, x[5], *x[9:12]])
    linear = z[[0, 1, 2, 3, 4, 5]]
    assert abs(linear[2]) > 1e-3  # it turned
    np.testing.assert_allclose(linear, nonlinear, rtol=0.05, atol=2e-4)


def test_zoh_of_a_scalar_lag_is_exact():
    a = np.array([[-2.0]])
    b = np.array([[3.0]])
    ad, bd = zoh(a, b, 0.1)
    assert ad[0, 0] == pytest.approx(math.exp(-0.2))
    assert bd[0, 0] == pytest.approx(3.0 / 2.0 * (1.0 - math.exp(-0.2)))


def test_reduced_block_is_cut_from_the_nine_state_model():
    model = make_model("snowflake")
    x0 = model.initial_state(StartState((0.0, 0.0, -100.0), 0.0, 0.0), np.zeros(3), RHO)
    nine = numerical_9state(model, x0, (0.0, 0.0), RHO)
    red = numerical_reduced(nine)
    assert red.a.shape == (4, 4) and red.b.shape == (4, 1)
    assert red.a[2, 2] == nine.a[3, 3] and red.b[3, 0] == nine.b[5, 1]


def test_linearize_command_prints_both_matrices_and_the_error():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "simulator.app", "linearize", "--vehicle", "snowflake", "--form",
                          "complete"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for header in ("a_analytical (complete)", "a_numerical (central differences)", "a_error_percent", "9-state A"):
        assert header in out.stdout
    bad = subprocess.run([sys.executable, "-m", "simulator.app", "linearize", "--vehicle", "nope"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown vehicle 'nope'" in bad.stderr
