"""Linearisation of the 6DOF model about trim (thesis section 3.6), and zero-order-hold discretisation.

- :func:`numerical_9state`: central-difference Jacobians (like MATLAB ``linmod``) of the 6DOF
  model about a trim, on the 9-state model of section 3.6.2:
  ``x = [phi, theta, psi, p, q, r, u_a, v_a, w_a]`` (Euler rad, body rates rad/s, air velocity
  in BF m/s), ``u = [delta_s, delta_a]``. Position does not enter the dynamics; the air
  velocity is the state so that the wind drops out (still air at the trim).
- :func:`numerical_reduced`: the ``(phi, psi, p, r)`` rows and columns of that model, the
  numerical side of the thesis' Table 5 (eq. 120).
- :func:`analytical_reduced`: the reduced 4-state model of eqs. (117)/(119):
  ``A = [[0, 0, 1, tan th0], [0, 0, 0, 1/cos th0], [a31, 0, J11i K Clp, J13i K Cnr],
  [a41, 0, J31i K Clp, J33i K Cnr]]``, ``B = Q S b [0, 0, J11i Clda + J13i Cnda,
  J31i Clda + J33i Cnda]``, ``K = rho S b^2 V / 4`` (eq. 118), ``J`` of eq. (104) (ERRATA:
  row 2 is ``[0, 0, 0, 1/cos th0]``). ``full_rate_terms=True`` keeps the cross terms eq. (116)
  drops (``J11i K Clr + J13i K Cnr`` etc.). The roll-stiffness column (eq. 119's ``C_lphi``
  terms, which our moment model does not have as a coefficient) is the gravity term through
  the apparent-mass coupling of eq. (80): ``[a31, a41] = [M^-1]_{(p, r), v} m g cos th0``.
  Three forms (``ANALYTICAL_FORMS``): the printed approximation, all rate derivatives, and the
  complete first-order expansion. Only the complete one matches the numerical model of a small
  canopy: eq. (109) drops the apparent-mass velocity terms ``S(omega) I_AM v``, first order in
  ``omega``, which are large when the canopy's apparent mass is a sizeable part of the mass.
- :func:`zoh`: exact zero-order-hold discretisation ``(Ad, Bd)`` (matrix exponential).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from links.deflection import SymAsym
from simulator.dynamics.apparent_mass import skew
from simulator.dynamics.protocol import GRAVITY_MPS2, StartState
from simulator.dynamics.sixdof import IDX_EULER, IDX_RATES, IDX_VEL, STATE_SIZE, GlideTrim, SixDofModel

NINE_STATE_NAMES = ("phi", "theta", "psi", "p", "q", "r", "u_a", "v_a", "w_a")
INPUT_NAMES = ("delta_s", "delta_a")
REDUCED_STATE_NAMES = ("phi", "psi", "p", "r")
REDUCED_INDEX = (0, 2, 3, 5)
"""Positions of (phi, psi, p, r) in the 9-state vector."""
RELATIVE_STEP = 1e-6
"""Central-difference step, relative to the size of the state (absolute floor ``ABSOLUTE_STEP``)."""
ABSOLUTE_STEP = 1e-6


@dataclass(frozen=True, slots=True)
class LinearModel:
    """``x' = A x + B u`` about the operating point ``x0, u0`` (names in ``state_names``)."""

    a: np.ndarray
    b: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]


def _nine_to_twelve(z: np.ndarray) -> np.ndarray:
    x = np.zeros(STATE_SIZE)
    x[IDX_EULER] = z[0:3]
    x[IDX_RATES] = z[3:6]
    x[IDX_VEL] = z[6:9]
    return x


def _nine_state_rhs(model: SixDofModel, z: np.ndarray, u: np.ndarray, rho: float) -> np.ndarray:
    dx = model.derivative(_nine_to_twelve(z), SymAsym(float(u[0]), float(u[1])), np.zeros(3), rho)
    return np.concatenate([dx[IDX_EULER], dx[IDX_RATES], dx[IDX_VEL]])


def numerical_9state(model: SixDofModel, x12_trim: np.ndarray, u_trim: tuple[float, float],
                     rho_kgpm3: float) -> LinearModel:
    """Central-difference Jacobians of the 6DOF model at a trim (still air, so ``v = v_a``)."""
    z0 = np.concatenate([x12_trim[IDX_EULER], x12_trim[IDX_RATES], x12_trim[IDX_VEL]])
    u0 = np.asarray(u_trim, dtype=float)
    a = np.zeros((9, 9))
    b = np.zeros((9, 2))
    for j in range(9):
        h = max(ABSOLUTE_STEP, RELATIVE_STEP * abs(z0[j]))
        dz = np.zeros(9)
        dz[j] = h
        a[:, j] = (_nine_state_rhs(model, z0 + dz, u0, rho_kgpm3) - _nine_state_rhs(model, z0 - dz, u0, rho_kgpm3)) / (2 * h)
    for j in range(2):
        h = ABSOLUTE_STEP
        du = np.zeros(2)
        du[j] = h
        b[:, j] = (_nine_state_rhs(model, z0, u0 + du, rho_kgpm3) - _nine_state_rhs(model, z0, u0 - du, rho_kgpm3)) / (2 * h)
    return LinearModel(a, b, z0, u0, NINE_STATE_NAMES, INPUT_NAMES)


def numerical_reduced(nine: LinearModel) -> LinearModel:
    """The ``(phi, psi, p, r)`` block of the 9-state model and its ``delta_a`` column (eq. 120)."""
    idx = np.array(REDUCED_INDEX)
    return LinearModel(nine.a[np.ix_(idx, idx)], nine.b[idx, 1:2], nine.x0[idx], nine.u0[1:2],
                       REDUCED_STATE_NAMES, ("delta_a",))


ANALYTICAL_FORMS = ("eq117", "eq116", "complete")
"""``eq117``: the printed approximation (Clp in the p column, Cnr in the r column only);
``eq116``: all rate derivatives (Clp, Clr, Cnp, Cnr) through ``J^-1``;
``complete``: the closed-form first-order expansion of eq. (80) in (p, r) with the
translational velocity held at trim, keeping the apparent-mass velocity terms
``S(omega) I_AM v`` and ``m S(omega) v`` and the full mass-matrix coupling that eq. (109) drops."""


def analytical_reduced(model: SixDofModel, trim: GlideTrim, rho_kgpm3: float, form: str = "eq117") -> LinearModel:
    """Reduced (phi, psi, p, r) model of eqs. (117)/(119) at a straight-glide trim, in one of ``ANALYTICAL_FORMS``."""
    if form not in ANALYTICAL_FORMS:
        raise ValueError(f"form must be one of {ANALYTICAL_FORMS}, got {form!r}")
    p = model.params
    theta0 = trim.theta_rad
    airspeed = trim.airspeed_mps
    m_full = model.mass_matrix(rho_kgpm3)
    m_inv = np.linalg.inv(m_full)
    q_bar = 0.5 * rho_kgpm3 * airspeed**2
    k_bar = rho_kgpm3 * p.area_m2 * p.span_m**2 * airspeed / 4.0  # eq. (118)
    rows = [3, 5]
    if form == "complete":
        v_body = airspeed * np.array([math.cos(trim.alpha_rad), 0.0, math.sin(trim.alpha_rad)])
        i_am = m_full[0:3, 0:3] - (p.mass_kg + rho_kgpm3 * p.enclosed_air_volume_m3) * np.eye(3)
        m_t = p.mass_kg + rho_kgpm3 * p.enclosed_air_volume_m3
        h0 = i_am @ v_body
        d_rate = np.zeros((3, 3))  # d M_A / d omega, eq. (30)
        d_rate[0, 0], d_rate[0, 2] = k_bar * p.croll_p, k_bar * p.croll_r
        d_rate[1, 1] = 0.25 * rho_kgpm3 * p.area_m2 * p.chord_m**2 * airspeed * p.cm_q
        d_rate[2, 0], d_rate[2, 2] = k_bar * p.cn_p, k_bar * p.cn_r
        d_p1 = m_t * skew(v_body) + skew(h0)
        d_p2 = d_rate + skew(p.r_bm_m) @ skew(h0)
        d_acc = m_inv @ np.vstack([d_p1, d_p2])
        rate_block = d_acc[np.ix_(rows, [0, 2])]
        d_control = np.zeros(6)
        d_control[3] = q_bar * p.area_m2 * p.span_m * p.croll_da
        d_control[5] = q_bar * p.area_m2 * p.span_m * p.cn_da
        b_pr = (m_inv @ d_control)[rows]
    else:
        ji = np.linalg.inv(m_full[3:6, 3:6])  # eq. (104): I_t + I_AI - S(r) I_AM S(r)
        roll = np.array([p.croll_p, p.croll_r])
        yaw = np.array([p.cn_p, p.cn_r])
        if form == "eq117":  # keep Clp in the p column, Cnr in the r column
            roll = np.array([p.croll_p, 0.0])
            yaw = np.array([0.0, p.cn_r])
        rows_pr = np.array([[ji[0, 0], ji[0, 2]], [ji[2, 0], ji[2, 2]]])
        rate_block = k_bar * rows_pr @ np.vstack([roll, yaw])
        b_pr = q_bar * p.area_m2 * p.span_m * rows_pr @ np.array([p.croll_da, p.cn_da])
    gravity_roll = m_inv[rows, 1] * p.mass_kg * GRAVITY_MPS2 * math.cos(theta0)
    a = np.zeros((4, 4))
    a[0, 2] = 1.0
    a[0, 3] = math.tan(theta0)
    a[1, 3] = 1.0 / math.cos(theta0)
    a[2, 0], a[3, 0] = gravity_roll
    a[2:4, 2:4] = rate_block
    b = np.zeros((4, 1))
    b[2:4, 0] = b_pr
    return LinearModel(a, b, np.zeros(4), np.zeros(1), REDUCED_STATE_NAMES, ("delta_a",))


def relative_error_percent(reference: np.ndarray, other: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    """Element-wise ``|other - reference| / |reference|`` in %, 0 where both are ~0 (Table 5 layout)."""
    diff = np.abs(other - reference)
    scale = np.abs(reference)
    out = np.where(scale > floor, 100.0 * diff / np.maximum(scale, floor), np.where(diff > floor, np.inf, 0.0))
    return out


def zoh(a: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation: ``expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]``."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    phi = expm(block * dt_s)
    return phi[:n, :n], phi[:n, n:]


def table5_comparison(vehicle: str = "snowflake", delta_s: float = 0.0, rho_kgpm3: float = 1.225,
                      form: str = "complete") -> dict[str, np.ndarray]:
    """Analytical vs numerical reduced A (and B) at the straight-glide trim, like thesis Table 5."""
    from simulator.dynamics import make_model

    model = make_model(vehicle)
    trim = model.glide_trim(delta_s, rho_kgpm3)
    x = model.initial_state(StartState((0.0, 0.0, 0.0), 0.0, delta_s), np.zeros(3), rho_kgpm3)
    nine = numerical_9state(model, x, (delta_s, 0.0), rho_kgpm3)
    num = numerical_reduced(nine)
    ana = analytical_reduced(model, trim, rho_kgpm3, form)
    return {
        "a_analytical": ana.a, "a_numerical": num.a, "a_error_percent": relative_error_percent(num.a, ana.a),
        "b_analytical": ana.b, "b_numerical": num.b, "b_error_percent": relative_error_percent(num.b, ana.b),
        "a9": nine.a, "b9": nine.b,
    }


def main(argv: list[str] | None = None) -> int:
    """``parafoil-sim linearize``: print the Table-5 style comparison for a vehicle."""
    import argparse

    from simulator.vehicles.loader import VehicleFileError

    parser = argparse.ArgumentParser(prog="parafoil-sim linearize",
                                     description="Linearise the 6DOF model about straight-glide trim and compare the "
                                                 "analytical reduced (phi, psi, p, r) model with central differences "
                                                 "(thesis section 3.6, Table 5).")
    parser.add_argument("--vehicle", default="snowflake", help="vehicle name or .toml path (default %(default)s)")
    parser.add_argument("--form", choices=ANALYTICAL_FORMS, default="eq117",
                        help="analytical form: eq117 as printed, eq116 with all rate derivatives, or the complete "
                             "first-order form (default %(default)s)")
    parser.add_argument("--delta-s", type=float, default=0.0, help="symmetric deflection of the trim, [0, 1]")
    parser.add_argument("--rho", type=float, default=1.225, help="air density, kg/m^3 (default %(default)s)")
    args = parser.parse_args(argv)
    try:
        result = table5_comparison(args.vehicle, args.delta_s, args.rho, args.form)
    except (VehicleFileError, ValueError) as exc:
        print(f"parafoil-sim linearize: {exc}", file=sys.stderr)
        return 2
    np.set_printoptions(precision=6, suppress=True, linewidth=120)
    print(f"{args.vehicle}, delta_s {args.delta_s}, rho {args.rho} kg/m^3; states (phi, psi, p, r), inputs delta_a")
    for name in ("a_analytical", "a_numerical", "a_error_percent", "b_analytical", "b_numerical", "b_error_percent"):
        print(f"{name} ({args.form if 'analytical' in name else 'central differences' if 'numerical' in name else '%'}):")
        print(result[name])
    print("9-state A (phi, theta, psi, p, q, r, u, v, w):")
    print(result["a9"])
    return 0
