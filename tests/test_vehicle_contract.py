"""Contract every VehicleModel (3DOF, 4DOF, 6DOF) must pass, whatever its internals.

Checks the protocol of simulator/dynamics/protocol.py: a start state at the given position
and heading, steps that return a new finite state and leave the input alone, a truth whose
velocity is the derivative of its position, straight steady descent, the sign of the turn
(positive delta_a turns right, NED) and a tail wind adding to the ground speed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from links.deflection import SymAsym
from links.timebase import FRAME_PERIOD_S
from simulator.dynamics import StartState, VehicleModel, VehicleTruth, make_model
from simulator.dynamics.protocol import GRAVITY_MPS2

RHO = 1.225
CALM = np.zeros(3)
MODELS = [
    ("space_rider_class", 6), ("space_rider_class", 4), ("space_rider_class", 3),
    ("snowflake", 6), ("heavy", 6), ("snowflake", 4),
]


def _fly(model, x, seconds, command, wind=CALM):
    for _ in range(int(round(seconds / FRAME_PERIOD_S))):
        x = model.step(x, FRAME_PERIOD_S, command, wind, RHO)
    return x


@pytest.fixture(params=MODELS, ids=[f"{v}-{d}dof" for v, d in MODELS])
def model(request):
    vehicle, dof = request.param
    return make_model(vehicle, dof=dof)


def test_is_a_vehicle_model(model):
    assert isinstance(model, VehicleModel)
    assert model.name in {"3dof", "4dof", "6dof"}


def test_initial_state_is_at_the_start(model):
    start = StartState(pos_ned_m=(120.0, -40.0, -1500.0), heading_rad=0.7, delta_s=0.2)
    x = model.initial_state(start, CALM, RHO)
    truth = model.truth(x, SymAsym(0.2, 0.0), CALM, RHO)
    assert isinstance(truth, VehicleTruth)
    np.testing.assert_allclose(truth.pos_ned_m, start.pos_ned_m)
    assert truth.euler_rad[2] == pytest.approx(0.7, abs=1e-9)
    course = math.atan2(truth.v_ned_mps[1], truth.v_ned_mps[0])
    assert course == pytest.approx(0.7, abs=1e-6)


def test_step_returns_a_new_finite_state_and_leaves_the_input(model):
    x0 = model.initial_state(StartState((0.0, 0.0, -1000.0), 0.0, 0.0), CALM, RHO)
    before = x0.copy()
    x1 = model.step(x0, FRAME_PERIOD_S, SymAsym(0.1, 0.3), CALM, RHO)
    assert x1 is not x0
    np.testing.assert_array_equal(x0, before)
    assert x1.shape == x0.shape and np.all(np.isfinite(x1))
    again = model.step(x0, FRAME_PERIOD_S, SymAsym(0.1, 0.3), CALM, RHO)
    np.testing.assert_array_equal(x1, again)


def test_truth_velocity_is_the_rate_of_the_position(model):
    wind = np.array([3.0, -2.0, 0.0])
    x0 = model.initial_state(StartState((0.0, 0.0, -1000.0), 1.0, 0.0), wind, RHO)
    x0 = _fly(model, x0, 5.0, SymAsym(0.0, 0.4), wind)
    x1 = model.step(x0, FRAME_PERIOD_S, SymAsym(0.0, 0.4), wind, RHO)
    t0 = model.truth(x0, SymAsym(0.0, 0.4), wind, RHO)
    t1 = model.truth(x1, SymAsym(0.0, 0.4), wind, RHO)
    finite_difference = (t1.pos_ned_m - t0.pos_ned_m) / FRAME_PERIOD_S
    np.testing.assert_allclose(finite_difference, 0.5 * (t0.v_ned_mps + t1.v_ned_mps), atol=0.02)
    for field in ("pos_ned_m", "v_ned_mps", "euler_rad", "omega_body_rad_s", "specific_force_body_mps2"):
        assert getattr(t0, field).shape == (3,)


def test_glide_descends_steadily_with_one_g(model):
    x = model.initial_state(StartState((0.0, 0.0, -1000.0), 0.0, 0.0), CALM, RHO)
    x = _fly(model, x, 10.0, SymAsym(0.0, 0.0))
    truth = model.truth(x, SymAsym(0.0, 0.0), CALM, RHO)
    assert truth.v_ned_mps[2] > 0.5, "a glide sinks (positive down)"
    assert truth.v_ned_mps[0] > 1.0, "heading north flies north"
    assert abs(truth.v_ned_mps[1]) < 1e-6
    assert truth.airspeed_mps > 1.0
    assert np.linalg.norm(truth.specific_force_body_mps2) == pytest.approx(GRAVITY_MPS2, rel=0.01)
    assert truth.specific_force_body_mps2[2] < -0.9 * GRAVITY_MPS2


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_positive_asymmetric_deflection_turns_right(model, sign):
    x = model.initial_state(StartState((0.0, 0.0, -1500.0), 0.0, 0.0), CALM, RHO)
    x = _fly(model, x, 5.0, SymAsym(0.0, 0.5 * sign))
    truth = model.truth(x, SymAsym(0.0, 0.5 * sign), CALM, RHO)
    assert sign * truth.euler_rad[2] > math.radians(2.0), "heading moves the way delta_a says"
    assert sign * truth.v_ned_mps[1] > 0.0


def test_tail_wind_adds_to_ground_speed(model):
    command = SymAsym(0.0, 0.0)
    still = _fly(model, model.initial_state(StartState((0.0, 0.0, -1000.0), 0.0, 0.0), CALM, RHO), 5.0, command)
    wind = np.array([6.0, 0.0, 0.0])
    windy = model.initial_state(StartState((0.0, 0.0, -1000.0), 0.0, 0.0), wind, RHO)
    windy = _fly(model, windy, 5.0, command, wind)
    v_still = model.truth(still, command, CALM, RHO).v_ned_mps
    v_windy = model.truth(windy, command, wind, RHO).v_ned_mps
    assert v_windy[0] - v_still[0] == pytest.approx(6.0, abs=0.01)
    assert v_windy[2] == pytest.approx(v_still[2], abs=0.01)
