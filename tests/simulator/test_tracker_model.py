"""The trackers' fitted heading model (simulator/tracker_model.py): the one the flight software
ships is the vehicle file's, it follows the 6DOF's heading-rate step where the first-order model
does not, and PCON's trackers stand on it by default."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsw.config import GncConfig
from flightsw.control import heading_model_data
from flightsw.control.heading import HeadingControl, shipped_heading_model
from flightsw.control.linear_model import HeadingModel
from simulator.app import main as sim_main
from simulator.dynamics import make_model
from simulator.step_response import heading_rate_step as six_dof_step
from simulator.tracker_model import MODEL_STATES, FittedHeadingModel, fit_heading_model, step_error_deg_s


@pytest.fixture(scope="module")
def model():
    return make_model(heading_model_data.VEHICLE)


@pytest.fixture(scope="module")
def refitted(model):
    return fit_heading_model(model, heading_model_data.RHO_KGPM3)


def test_the_shipped_model_is_the_vehicle_files(refitted):
    assert heading_model_data.STATE_NAMES == MODEL_STATES
    assert np.array(heading_model_data.A) == pytest.approx(refitted.a, rel=1e-7, abs=1e-9)
    assert np.array(heading_model_data.B) == pytest.approx(refitted.b, rel=1e-7, abs=1e-9)


def test_the_fit_follows_the_6dof_step_and_the_first_order_model_does_not(model, refitted):
    """The roll-yaw oscillation: the 6DOF's heading rate dips after its first rise (about 4 deg/s
    at 5 s on a full step); the fitted model keeps it within 0.3 deg/s, the first-order model of
    the same gain misses it by more than 2 deg/s."""
    assert step_error_deg_s(model, refitted) < 0.3
    six = six_dof_step(model, 1.0, 40.0, heading_model_data.RHO_KGPM3).hdr_6dof_deg_s
    first = HeadingModel.first_order(GncConfig().hdr_per_delta_a_deg_s, GncConfig().t_hdr_s)
    as_fitted = FittedHeadingModel(_first_order_a4(first), _first_order_b4(first), heading_model_data.RHO_KGPM3)
    assert step_error_deg_s(model, as_fitted) > 2.0
    dip = six[int(2.0 / 0.04):int(8.0 / 0.04)].min()
    assert dip < 0.8 * six[-1]  # the dip the fit must keep is there


def _first_order_a4(first: HeadingModel) -> np.ndarray:
    """Jann's first-order model written in the (phi, psi, p, r) states: r follows delta_a with T."""
    a = np.zeros((4, 4))
    a[1, 3] = 1.0
    a[3, 3] = first.a[1, 1]
    return a


def _first_order_b4(first: HeadingModel) -> np.ndarray:
    b = np.zeros(4)
    b[3] = first.b[1]
    return b


def test_the_fitted_model_is_stable_and_turns_right_for_positive_delta_a(refitted):
    lateral = np.delete(np.delete(refitted.a, 1, axis=0), 1, axis=1)
    assert np.all(np.linalg.eigvals(lateral).real < 0.0)
    _, u_per_rate = shipped_heading_model().steady_turn()
    assert 1.0 / u_per_rate == pytest.approx(math.radians(GncConfig().hdr_per_delta_a_deg_s), rel=0.05)


def test_the_trackers_stand_on_it_by_default_and_on_the_first_order_model_when_asked():
    fitted = HeadingControl(GncConfig(tracker=2))
    assert fitted.tracker.model.continuous.state_names == MODEL_STATES
    first = HeadingControl(GncConfig(tracker=2, tracker_model=0))
    assert first.tracker.model.continuous.state_names == ("psi", "psi_dot")


def test_the_cli_prints_the_model_and_writes_the_module(tmp_path, capsys):
    module = tmp_path / "model.py"
    assert sim_main(["tracker-model", "--vehicle", "space_rider_class", "--write-module", str(module)]) == 0
    out = capsys.readouterr().out
    assert "largest difference from the 6DOF" in out
    namespace: dict = {}
    exec(module.read_text(), namespace)
    assert np.array(namespace["A"]) == pytest.approx(np.array(heading_model_data.A), rel=1e-7, abs=1e-9)


def test_the_cli_refuses_a_bad_density_and_vehicle(capsys):
    assert sim_main(["tracker-model", "--vehicle", "space_rider_class", "--rho", "-1"]) == 2
    assert "--rho" in capsys.readouterr().err
    assert sim_main(["tracker-model", "--vehicle", "no_such_vehicle"]) == 2
    assert "tracker-model" in capsys.readouterr().err
