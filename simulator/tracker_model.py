"""The trackers' heading model of a vehicle: a (phi, psi, p, r) model fitted to its lateral dynamics.

The 9-state linearisation (simulator/linearize.py, thesis section 3.6.2) follows the 6DOF's
heading-rate response closely (tests/simulator/test_step_response.py), but its lateral part
needs the body side velocity ``v_a``, which the navigation cannot see (no air-data sensor:
flightsw/nav/passthrough.py). Its ``(phi, psi, p, r)`` block alone (eq. 120) has no sideslip
restoring moment and runs away in roll on a big canopy. The trackers need a model in states
they can read, so :func:`fit_heading_model` fits one (equation-error least squares, the
identification a flight-test engineer would do on recorded data, here on the linear model's):

1. the 9-state model about the straight glide (``delta_s = 0``, ``rho``), ZOH at the PGNC frame;
2. a seeded random-step ``delta_a`` sequence (each step held 0.5-8 s, amplitude in [-1, 1]);
3. the least-squares ``x_{k+1} = Ad x_k + Bd delta_a_k`` on ``x = (phi, p, r)`` of that run;
4. back to continuous time by the matrix logarithm of ``[[Ad, Bd], [0, 1]]``; the heading row is
   the 9-state one (``psi' = r / cos theta0``, eq. 117 with the ERRATA row).

The side-velocity mode is fast beside the roll-yaw oscillation and the spiral
(Space-Rider-class: -3.2 1/s against -0.41 +- 0.75j and -0.22 1/s), so three states keep the
response: the fitted model's heading-rate step stays within 0.1 deg/s of the 6DOF's
(:func:`step_error_deg_s`, tested), where the first-order model of eq. (48) misses the dip of
the roll-yaw oscillation by 2.5 deg/s.

The flight software cannot read the simulator: the model of the vehicle that flies is shipped as
generated source, ``flightsw/control/heading_model_data.py`` (:func:`module_text`, written by
``parafoil-sim tracker-model --vehicle space_rider_class --write-module FILE``);
tests/simulator/test_tracker_model.py refits it from the vehicle file and compares.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import logm

from links.timebase import FRAME_PERIOD_S, frames_in
from simulator.dynamics.sixdof import SixDofModel
from simulator.linearize import NINE_STATE_NAMES, numerical_9state, zoh
from simulator import step_response
from simulator.trim import SEA_LEVEL_RHO_KGPM3, glide_start_state
from simulator.vehicle_tool import run_on_vehicle

MODEL_STATES = ("phi", "psi", "p", "r")
"""State order of the fitted model (the flight software's ``HeadingModel.reduced`` order)."""
FIT_STATES = ("phi", "p", "r")
"""The states the least squares fits (the heading is their integral)."""
FIT_SEED = 20261217
"""Seed of the excitation (numpy Generator): the fit, and the shipped module, replay exactly."""
FIT_DURATION_S = 1200.0
"""Length of the excitation run (s)."""
FIT_HOLD_S = (0.5, 8.0)
"""Each random step of delta_a is held a uniform time in this range (s)."""
STEP_CHECK_S = 40.0
"""Length of the delta_a = 1 step on which :func:`step_error_deg_s` compares with the 6DOF (s)."""
DELTA_A_INPUT = 1
"""Column of delta_a in the 9-state B."""


@dataclass(frozen=True)
class FittedHeadingModel:
    """``x' = a x + b delta_a`` in :data:`MODEL_STATES` (rad, rad/s; delta_a in [-1, 1], right positive)."""

    a: np.ndarray
    b: np.ndarray
    rho_kgpm3: float


def fit_heading_model(model: SixDofModel, rho_kgpm3: float = SEA_LEVEL_RHO_KGPM3) -> FittedHeadingModel:
    """The (phi, psi, p, r) model fitted to the 9-state lateral response about the straight glide
    at ``delta_s = 0`` (the terminal phase's cruise, GncConfig.delta_s_cruise) and ``rho_kgpm3``."""
    nine = numerical_9state(model, glide_start_state(model, rho_kgpm3), (0.0, 0.0), rho_kgpm3)
    ad9, bd9 = zoh(nine.a, nine.b[:, DELTA_A_INPUT:DELTA_A_INPUT + 1], FRAME_PERIOD_S)
    rng = np.random.default_rng(FIT_SEED)
    n = frames_in(FIT_DURATION_S)
    u = np.empty(n)
    k = 0
    while k < n:
        hold = max(1, int(round(rng.uniform(*FIT_HOLD_S) / FRAME_PERIOD_S)))
        u[k:k + hold] = rng.uniform(-1.0, 1.0)
        k += hold
    z = np.zeros((n + 1, ad9.shape[0]))
    for i in range(n):
        z[i + 1] = ad9 @ z[i] + bd9[:, 0] * u[i]
    idx = [NINE_STATE_NAMES.index(s) for s in FIT_STATES]
    regressors = np.hstack([z[:-1, idx], u[:, None]])
    coef, *_ = np.linalg.lstsq(regressors, z[1:, idx], rcond=None)
    m = len(idx)
    augmented = np.eye(m + 1)
    augmented[:m, :m] = coef[:m].T
    augmented[:m, m] = coef[m]
    log = logm(augmented) / FRAME_PERIOD_S
    if np.max(np.abs(np.imag(log))) > 1e-9:
        raise RuntimeError("the fitted discrete model has no real continuous-time logarithm")
    log = np.real(log)
    a = np.zeros((4, 4))
    b = np.zeros(4)
    to_model = [MODEL_STATES.index(s) for s in FIT_STATES]
    a[np.ix_(to_model, to_model)] = log[:m, :m]
    b[to_model] = log[:m, m]
    psi9 = NINE_STATE_NAMES.index("psi")
    a[MODEL_STATES.index("psi"), to_model] = nine.a[psi9, idx]
    if np.any(np.linalg.eigvals(log[:m, :m]).real >= 0.0):
        raise RuntimeError("the fitted lateral model is not stable")
    return FittedHeadingModel(a, b, rho_kgpm3)


def heading_rate_step(fitted: FittedHeadingModel, delta_a: float, duration_s: float) -> np.ndarray:
    """Heading rate (rad/s) of the fitted model after a ``delta_a`` step, one sample per frame."""
    rows = (MODEL_STATES.index("psi"),)
    return step_response.linear_step_rates(fitted.a, fitted.b[:, None], delta_a, frames_in(duration_s), rows)[:, 0]


def step_error_deg_s(model: SixDofModel, fitted: FittedHeadingModel, delta_a: float = 1.0,
                     duration_s: float = STEP_CHECK_S) -> float:
    """Largest |heading-rate difference| (deg/s) between the 6DOF and the fitted model over a
    ``delta_a`` step from the straight glide at the fit's density (simulator/step_response.py)."""
    six_deg_s = step_response.heading_rate_step(model, delta_a, duration_s, fitted.rho_kgpm3).hdr_6dof_deg_s
    return float(np.max(np.abs(six_deg_s - np.degrees(heading_rate_step(fitted, delta_a, duration_s)))))


def module_text(vehicle: str, fitted: FittedHeadingModel) -> str:
    """The source of ``flightsw/control/heading_model_data.py`` for this model (exact float reprs)."""
    a_rows = "".join(f"    ({', '.join(repr(float(v)) for v in row)}),\n" for row in fitted.a)
    b_row = ", ".join(repr(float(v)) for v in fitted.b)
    return (
        f'"""The trackers\' heading model of the {vehicle} vehicle (generated).\n\n'
        f"Written by ``parafoil-sim tracker-model --vehicle {vehicle} --write-module FILE`` (simulator/tracker_model.py):\n"
        f"a (phi, psi, p, r) model fitted to the 9-state linearisation about the straight glide at\n"
        f"delta_s = 0, rho = {fitted.rho_kgpm3!r} kg/m^3; do not edit, regenerate\n"
        f"(tests/simulator/test_tracker_model.py compares it with the vehicle file). Continuous time,\n"
        f"x' = A x + B delta_a; angles rad, rates rad/s, delta_a in [-1, 1] (positive turns right).\n"
        f'"""\n\n'
        f"VEHICLE = {vehicle!r}\n"
        f"RHO_KGPM3 = {fitted.rho_kgpm3!r}\n"
        f"STATE_NAMES = {MODEL_STATES!r}\n"
        f"A = (\n{a_rows})\n"
        f"B = ({b_row})\n"
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="parafoil-sim tracker-model",
        description="The trackers' (phi, psi, p, r) heading model of a vehicle, fitted to its 9-state "
                    "linearisation, printed with its step error against the 6DOF and written as the "
                    "flight software's data module.")
    parser.add_argument("--vehicle", required=True, help="vehicle name (simulator/vehicles/<name>.toml) or a .toml path")
    parser.add_argument("--rho", type=float, default=SEA_LEVEL_RHO_KGPM3, help="air density, kg/m^3 (default ISA sea level)")
    parser.add_argument("--write-module", type=Path, default=None, metavar="FILE",
                        help="write the model as the flight software's data module (flightsw/control/heading_model_data.py)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``parafoil-sim tracker-model``; returns the process exit code."""
    args = build_parser().parse_args(argv)

    def compute(model: SixDofModel) -> tuple[FittedHeadingModel, float]:
        fitted = fit_heading_model(model, args.rho)
        return fitted, step_error_deg_s(model, fitted)

    outcome = run_on_vehicle("parafoil-sim tracker-model", args.vehicle, args.rho, compute)
    if isinstance(outcome, int):
        return outcome
    params, (fitted, error) = outcome
    np.set_printoptions(precision=5, suppress=True)
    print(f"{params.name}: trackers' heading model, states {MODEL_STATES}, delta_s 0, rho {args.rho:g} kg/m^3")
    print(f"A (1/s):\n{fitted.a}\nB (per unit delta_a):\n{fitted.b}")
    poles = np.linalg.eigvals(fitted.a)
    print("poles (1/s): " + ", ".join(f"{p.real:.3f}{p.imag:+.3f}j" for p in poles))
    print(f"heading-rate step (delta_a 1, {STEP_CHECK_S:g} s): largest difference from the 6DOF {error:.3f} deg/s")
    if args.write_module is not None:
        args.write_module.write_text(module_text(params.name, fitted))
        print(f"wrote {args.write_module}")
    return 0
