"""Trim of the 6DOF model: steady glide (symmetric deflection) and steady turn (asymmetric).

- Steady glide: closed form, :meth:`simulator.dynamics.sixdof.SixDofModel.glide_trim`.
- Steady turn: constant heading rate ``psi'`` with constant body velocity and rates. Unknowns
  ``(phi, theta, u, v, w, psi')`` with ``[p, q, r] = psi' [-sin(theta), sin(phi) cos(theta),
  cos(phi) cos(theta)]`` (eq. 5 with ``phi' = theta' = 0``); equations: the six accelerations
  of eq. (80) vanish. Solved in still air (the turn is air-relative) with a Newton solver
  (scipy ``fsolve``) started from a short simulation of the model, so the solver never needs a
  hand-made guess.

All angles rad, speeds m/s, rates rad/s; the heading rate is in NED, positive turning right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from links.deflection import SymAsym
from links.timebase import FRAME_PERIOD_S, frames_in
from simulator.dynamics.protocol import StartState
from simulator.dynamics.sixdof import IDX_EULER, IDX_RATES, IDX_VEL, STATE_SIZE, SixDofModel

SEA_LEVEL_RHO_KGPM3 = 1.225
"""ISA sea-level density, the default of the trim tables (kg/m^3)."""
SETTLE_TIME_S = 90.0
"""Simulated time that brings the model near its steady turn before the Newton polish (s)."""
RESIDUAL_TOL = 1e-6
"""Largest acceptable acceleration residual of a trim (m/s^2 and rad/s^2)."""
SETTLE_ALTITUDE_M = 10000.0
"""Start height of the settling run (m): high enough never to matter; density is held fixed."""


@dataclass(frozen=True, slots=True)
class TurnTrim:
    """A steady turn (or glide, ``delta_a = 0``) of the 6DOF model in still air."""

    delta_s: float
    delta_a: float
    phi_rad: float
    theta_rad: float
    alpha_rad: float
    beta_rad: float
    airspeed_mps: float
    heading_rate_rad_s: float
    flight_path_angle_rad: float
    """Air-relative, negative descending."""
    state: np.ndarray
    """The trimmed 12-state vector (position zero, heading zero)."""

    @property
    def sink_mps(self) -> float:
        return -self.airspeed_mps * math.sin(self.flight_path_angle_rad)

    @property
    def horizontal_airspeed_mps(self) -> float:
        return self.airspeed_mps * math.cos(self.flight_path_angle_rad)

    @property
    def glide_ratio(self) -> float:
        return self.horizontal_airspeed_mps / self.sink_mps


def _state_from_unknowns(z: np.ndarray) -> np.ndarray:
    phi, theta, u, v, w, psidot = z
    x = np.zeros(STATE_SIZE)
    x[IDX_EULER] = (phi, theta, 0.0)
    x[IDX_VEL] = (u, v, w)
    x[IDX_RATES] = psidot * np.array([-math.sin(theta), math.sin(phi) * math.cos(theta),
                                      math.cos(phi) * math.cos(theta)])
    return x


def turn_trim(model: SixDofModel, delta_s: float, delta_a: float,
              rho_kgpm3: float = SEA_LEVEL_RHO_KGPM3) -> TurnTrim:
    """Steady turn at ``(delta_s, delta_a)``; raises ``RuntimeError`` if no steady turn is found."""
    command = SymAsym(delta_s, delta_a)
    still = np.zeros(3)
    x = model.initial_state(StartState((0.0, 0.0, -SETTLE_ALTITUDE_M), 0.0, delta_s), still, rho_kgpm3)
    for _ in range(frames_in(SETTLE_TIME_S)):
        x = model.step(x, FRAME_PERIOD_S, command, still, rho_kgpm3)
    p, q, r = x[IDX_RATES]
    phi, theta = x[3], x[4]
    psidot_guess = (math.sin(phi) * q + math.cos(phi) * r) / math.cos(theta)
    z0 = np.array([phi, theta, *x[IDX_VEL], psidot_guess])

    def residual(z: np.ndarray) -> np.ndarray:
        return model.derivative(_state_from_unknowns(z), command, still, rho_kgpm3)[6:12]

    z, _info, ier, msg = fsolve(residual, z0, full_output=True, xtol=1e-12)
    res = np.max(np.abs(residual(z)))
    if ier != 1 and res > RESIDUAL_TOL:
        raise RuntimeError(f"{model.params.name}: no steady turn at delta_s={delta_s}, delta_a={delta_a}: {msg}")
    xs = _state_from_unknowns(z)
    u, v, w = xs[IDX_VEL]
    airspeed = math.sqrt(u * u + v * v + w * w)
    velocity_ned = model.derivative(xs, command, still, rho_kgpm3)[0:3]
    return TurnTrim(
        delta_s=delta_s, delta_a=delta_a, phi_rad=float(z[0]), theta_rad=float(z[1]),
        alpha_rad=math.atan2(w, u), beta_rad=math.asin(v / airspeed), airspeed_mps=airspeed,
        heading_rate_rad_s=float(z[5]), flight_path_angle_rad=-math.asin(velocity_ned[2] / airspeed), state=xs,
    )


@dataclass(frozen=True, slots=True)
class TrimRow:
    """One row of the trim table: glide at ``delta_s`` and the turn at the largest ``delta_a``."""

    delta_s: float
    airspeed_mps: float
    sink_mps: float
    glide_ratio: float
    max_delta_a: float
    """Largest asymmetric deflection the lines allow at this delta_s: ``1 - delta_s`` (links.deflection)."""
    max_turn_rate_rad_s: float


def trim_table(model: SixDofModel, delta_s_values: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75),
               rho_kgpm3: float = SEA_LEVEL_RHO_KGPM3) -> list[TrimRow]:
    """The README trim table: glide and maximum turn rate for each symmetric deflection."""
    rows = []
    for delta_s in delta_s_values:
        glide = model.glide_trim(delta_s, rho_kgpm3)
        max_da = 1.0 - delta_s
        turn = turn_trim(model, delta_s, max_da, rho_kgpm3)
        rows.append(TrimRow(delta_s=delta_s, airspeed_mps=glide.airspeed_mps, sink_mps=glide.sink_mps,
                            glide_ratio=glide.glide_ratio, max_delta_a=max_da,
                            max_turn_rate_rad_s=turn.heading_rate_rad_s))
    return rows


def format_trim_table(rows: list[TrimRow]) -> str:
    """Markdown table of :func:`trim_table` rows (degrees per second for the turn rate)."""
    lines = ["| delta_s | V (m/s) | sink (m/s) | glide ratio | max delta_a | max turn rate (deg/s) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        lines.append(f"| {row.delta_s:.2f} | {row.airspeed_mps:.2f} | {row.sink_mps:.2f} | {row.glide_ratio:.2f} "
                     f"| {row.max_delta_a:.2f} | {math.degrees(row.max_turn_rate_rad_s):.2f} |")
    return "\n".join(lines)


@dataclass(frozen=True, slots=True)
class ReducedFit:
    """The ``[reduced]`` parameters of a vehicle file, fitted to its 6DOF model (delta_s = 0, sea level)."""

    k_psi_rad_s: float
    """Steady heading rate at delta_a = 1 (eq. 48 gain)."""
    t_psi_s: float
    """Time to 63.2 % of that heading rate after a delta_a step 0 -> 1 (eq. 48 time constant)."""
    k_phi_rad: float
    """Steady roll at delta_a = 1 (eq. 63 gain)."""
    t_phi_s: float
    """Time to 63.2 % of that roll after the step (eq. 63 time constant)."""
    k_psidot_m: float
    """(sink in the full turn - sink in the glide) / heading rate (eq. 50)."""


FIRST_ORDER_RISE = 1.0 - math.exp(-1.0)
"""Fraction of the final value a first-order lag reaches after one time constant."""
STEP_RESPONSE_S = 60.0
"""Length of the simulated step response used for the time constants (s)."""


def glide_start_state(model: SixDofModel, rho_kgpm3: float = SEA_LEVEL_RHO_KGPM3) -> np.ndarray:
    """The 6DOF state of the straight glide in still air at ``SETTLE_ALTITUDE_M``, heading north:
    where the step responses and the linearisations start."""
    return model.initial_state(StartState((0.0, 0.0, -SETTLE_ALTITUDE_M), 0.0, 0.0), np.zeros(3), rho_kgpm3)


def fit_reduced_models(model: SixDofModel, rho_kgpm3: float = SEA_LEVEL_RHO_KGPM3) -> ReducedFit:
    """Fit eqs. (48), (50), (63) to the 6DOF model: gains from trims, time constants from a step."""
    glide = model.glide_trim(0.0, rho_kgpm3)
    turn = turn_trim(model, 0.0, 1.0, rho_kgpm3)
    still = np.zeros(3)
    x = glide_start_state(model, rho_kgpm3)
    command = SymAsym(0.0, 1.0)
    t_psi = t_phi = math.nan
    n_frames = frames_in(STEP_RESPONSE_S)
    for i in range(1, n_frames + 1):
        x = model.step(x, FRAME_PERIOD_S, command, still, rho_kgpm3)
        phi, theta = x[3], x[4]
        q, r = x[10], x[11]
        psidot = (math.sin(phi) * q + math.cos(phi) * r) / math.cos(theta)
        if math.isnan(t_psi) and psidot >= FIRST_ORDER_RISE * turn.heading_rate_rad_s:
            t_psi = i * FRAME_PERIOD_S
        if math.isnan(t_phi) and phi >= FIRST_ORDER_RISE * turn.phi_rad:
            t_phi = i * FRAME_PERIOD_S
    return ReducedFit(
        k_psi_rad_s=turn.heading_rate_rad_s, t_psi_s=t_psi, k_phi_rad=turn.phi_rad, t_phi_s=t_phi,
        k_psidot_m=(turn.sink_mps - glide.sink_mps) / turn.heading_rate_rad_s,
    )
