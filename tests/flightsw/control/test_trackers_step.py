"""A 30 deg heading step tracked in closed loop on the discretised linear model by each tracker
(issue 10, "must hold"): overshoot and 2 % settling time, printed (``-s``) and bounded.

Both ends of the first-order range the trackers must serve (T = 0.08 s, the old Space-Rider-class
fit, and a slow canopy's T = 3 s), a reduced 4-state model (``parafoil-sim linearize``), and the
fitted (phi, psi, p, r) model of the vehicle that flies (flightsw/control/heading_model_data.py,
with its roll-yaw oscillation). The step starts at 170 deg, so it crosses north.
With K = 6.806 deg/s at full deflection no tracker can settle a 30 deg step in under
30 / 6.806 = 4.4 s: a figure below that means a broken plant or measure.

Run ``python -m pytest tests/flightsw/control/test_trackers_step.py -s`` for the table.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from closed_loop import nav_of, step_response
from flightsw.control.factory import TRACKERS, make_tracker
from flightsw.control.heading import shipped_heading_model
from flightsw.control.linear_model import HeadingModel
from flightsw.control.params import TrackerParams
from flightsw.control.pid import PidTracker
from flightsw.control.tracker import TrackerInput
from test_trackers_contract import SRC_A, SRC_B

STEP_DEG = 30.0
PSI0_RAD = math.radians(170.0)
CASES = {
    "T 0.08 s": lambda: HeadingModel.first_order(6.806, 0.08),
    "T 3 s": lambda: HeadingModel.first_order(6.806, 3.0),
    "reduced 4-state": lambda: HeadingModel.reduced(SRC_A, SRC_B),
    "SRC fitted": shipped_heading_model,
}
BOUNDS = {  # tracker -> (largest overshoot %, latest 2 % settling s)
    "pid": (15.0, 20.0),
    "lqr": (5.0, 15.0),
    "mpc": (5.0, 15.0),
}
RATE_BOUND_SETTLING_S = STEP_DEG / 6.806


def figures() -> dict[tuple[str, str], object]:
    """(case, tracker) -> StepFigures, default parameters (the model's T set in them too)."""
    out = {}
    for case, build in CASES.items():
        model = build()
        t_psi = 3.0 if case == "T 3 s" else 0.08
        params = TrackerParams(t_psi_s=t_psi)
        for name in TRACKERS:
            tracker = make_tracker(name, params, model)
            fig = step_response(tracker, model, STEP_DEG, duration_s=40.0, psi0_rad=PSI0_RAD,
                                horizon=params.horizon_steps)
            out[(case, name)] = (fig, getattr(tracker, "fallbacks", 0))
    return out


@pytest.fixture(scope="module")
def table():
    result = figures()
    print("\n30 deg heading step on the discretised linear model (25 Hz, H_p 30)")
    print(f"{'case':16} {'tracker':7} {'overshoot %':>11} {'settling 2% s':>13} {'peak |da|':>9} {'max |dda|/step':>14} {'fallbacks':>9}")
    for (case, name), (fig, fallbacks) in result.items():
        print(f"{case:16} {name:7} {fig.overshoot_pct:11.1f} {fig.settling_s:13.2f} {fig.peak_delta_a:9.2f} "
              f"{fig.max_step_delta_a:14.3f} {fallbacks:9d}")
    return result


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("name", TRACKERS)
def test_heading_step_overshoot_and_settling(table, case, name):
    fig, _ = table[(case, name)]
    max_overshoot, max_settling = BOUNDS[name]
    assert fig.overshoot_pct <= max_overshoot
    assert RATE_BOUND_SETTLING_S < fig.settling_s <= max_settling
    assert fig.peak_delta_a <= 1.0


@pytest.mark.parametrize("case", ["T 3 s", "SRC fitted"])
def test_on_slow_plants_the_model_based_trackers_settle_no_later_than_the_pid(table, case):
    """Where the heading rate takes seconds to build (a slow first-order canopy, the vehicle that
    flies), the model-based trackers see the end of the turn coming: they settle no later than
    the PID and overshoot less. (On the fast first-order plants the PID, tuned for the vehicle
    that flies, is the quicker one: not claimed.)"""
    pid = table[(case, "pid")][0]
    for name in ("lqr", "mpc"):
        fig = table[(case, name)][0]
        assert fig.settling_s <= pid.settling_s
        assert fig.overshoot_pct < pid.overshoot_pct


def test_without_the_terminal_weight_a_big_canopy_lags_the_step():
    """Why the Riccati terminal weight (lqr.py): with T = 3 s the 1.2 s horizon cannot see the
    end of a turn; eq. (224) alone (with the default R) barely moves and has not settled the
    step after a minute, where the terminal weight settles it."""
    model = HeadingModel.first_order(6.806, 3.0)
    with_p = step_response(make_tracker("lqr", TrackerParams(t_psi_s=3.0), model), model, STEP_DEG, 60.0)
    without = step_response(make_tracker("lqr", TrackerParams(t_psi_s=3.0, terminal_weight=0.0), model), model,
                            STEP_DEG, 60.0)
    print(f"\nT 3 s LQR: with terminal weight {with_p.overshoot_pct:.1f} % / {with_p.settling_s:.2f} s, "
          f"without {without.overshoot_pct:.1f} % / {without.settling_s:.2f} s")
    assert with_p.settling_s < 20.0
    assert without.settling_s > with_p.settling_s + 10.0


@pytest.mark.parametrize("t_psi_s", [0.08, 3.0])
def test_backup_pid_on_the_constant_heading_to_the_target(t_psi_s):
    """Item 8 (section 6.1.3): the backup flies the PID on a constant window, the heading to the
    target. From 100 deg to -120 deg (240 deg) the short way is 140 deg to the right, through
    south: the heading must rise all along (never turn left through north), then settle."""
    model = HeadingModel.first_order(6.806, t_psi_s)
    fig = step_response(make_tracker("pid", TrackerParams(t_psi_s=t_psi_s), model), model, step_deg=140.0,
                        duration_s=60.0, psi0_rad=math.radians(100.0))
    print(f"\nbackup PID, 140 deg through south, T {t_psi_s} s: overshoot {fig.overshoot_pct:.1f} %, "
          f"settling {fig.settling_s:.2f} s")
    assert fig.delta_a[: int(10.0 / 0.04)].min() > 0.0  # right turn, the short way
    final_deg = math.degrees(math.remainder(fig.headings_rad[-1], 2 * math.pi))
    assert abs(math.remainder(math.radians(final_deg + 120.0), 2 * math.pi)) < math.radians(0.5)
    assert fig.overshoot_pct < 5.0 and fig.settling_s < 40.0


def test_pid_integrator_is_clamped_while_saturated():
    """Anti-windup by clamping: through a 90 deg step the output saturates for seconds; the
    integrator does not move while it is saturated toward the error, so the PID does not
    overshoot more than with no integrator at all (plus a little)."""
    model = HeadingModel.first_order(6.806, 3.0)
    plant = model.discretise(0.04)
    pid = PidTracker(TrackerParams(t_psi_s=3.0), model)
    x = np.zeros(2)
    target = np.full(31, math.radians(90.0))
    saturated_frames = 0
    for k in range(400):
        before = pid.integral_rad_s
        out = pid.update(TrackerInput(0.04 * k, nav_of(x, model.state_names, 0.04 * k), target, np.zeros(31)))
        if out.saturated and out.delta_a > 0:
            saturated_frames += 1
            assert pid.integral_rad_s == before
        x = plant.ad @ x + plant.bd * out.delta_a
    assert saturated_frames > 100
    with_i = step_response(PidTracker(TrackerParams(t_psi_s=3.0), model), model, 90.0, 60.0)
    without_i = step_response(PidTracker(TrackerParams(t_psi_s=3.0, pid_ki_per_rad_s=0.0), model), model, 90.0, 60.0)
    assert with_i.overshoot_pct <= without_i.overshoot_pct + 2.0


def _steady_turn_lag_deg(name, params, model, rate_deg_s=5.0, duration_s=60.0):
    """Mean heading error (deg, negative = behind) over the last 10 s of a steady turn."""
    plant = model.discretise(params.dt_s)
    tracker = make_tracker(name, params, model)
    w = math.radians(rate_deg_s)
    n = params.horizon_steps + 1
    x = np.zeros(len(model.state_names))
    errors = []
    for k in range(int(round(duration_s / params.dt_s))):
        t = k * params.dt_s
        hdg = w * (t + params.dt_s * np.arange(n))
        out = tracker.update(TrackerInput(t, nav_of(x, model.state_names, t), hdg, np.full(n, w)))
        x = plant.ad @ x + plant.bd * out.delta_a
        errors.append(math.remainder(x[model.state_names.index("psi")] - w * (t + params.dt_s), 2 * math.pi))
    return math.degrees(float(np.mean(errors[-int(10.0 / params.dt_s):])))


@pytest.mark.parametrize("t_psi_s", [0.08, 3.0])
def test_a_steady_turn_is_tracked_without_lag(t_psi_s):
    """With R on the deflection beyond the planned turn's (r_reference_ff = 1) the LQR and MPC
    follow a 5 deg/s turn without lag; with eq. (207) as printed (0) they trail it."""
    model = HeadingModel.first_order(6.806, t_psi_s)
    lags = {}
    for name in TRACKERS:
        lags[name] = _steady_turn_lag_deg(name, TrackerParams(t_psi_s=t_psi_s), model)
        assert abs(lags[name]) < 0.1, name
    printed = _steady_turn_lag_deg("lqr", TrackerParams(t_psi_s=t_psi_s, r_reference_ff=0.0), model)
    print(f"\n5 deg/s turn, T {t_psi_s} s, lag deg: " + ", ".join(f"{n} {v:.3f}" for n, v in lags.items())
          + f"; LQR with eq. 207 as printed {printed:.3f}")
    assert printed < -0.5
