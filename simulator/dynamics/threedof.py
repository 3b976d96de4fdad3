"""3DOF kinematic parafoil model with first-order yaw-rate dynamics (thesis eqs. 47-50).

State ``x = [north_m, east_m, down_m, psi_rad, psidot_rad_s]`` (NED, origin at the landing
point). The horizontal airspeed ``V_ha0`` and sink ``V_va0`` are constant (eqs. 45-46),
sideslip is neglected so the air heading equals the yaw (eq. 44). Yaw rate follows
``T_psi psi'' + psi' = K_psi delta_a`` (eq. 48; the state matrix entry is ``-1/T_psi``, see
ERRATA for eq. 49) and turning adds sink ``K_psidot |psi'|`` (eq. 50, with the magnitude: a
turn either way costs height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from links.deflection import SymAsym
from simulator.dynamics._jit import njit
from simulator.dynamics.integrate import rk4_stepper, substeps_for, wrap_pi
from simulator.dynamics.protocol import GRAVITY_MPS2, StartState, VehicleTruth

SUBSTEP_HZ = 100.0
"""Integration rate inside each step (Hz); the issue asks for at least 100 Hz."""


@dataclass(frozen=True, slots=True)
class ThreeDofParams:
    """Parameters of eqs. (47)-(50); defaults describe a Space-Rider-class canopy in trim.

    Sources: ../shared/REFERENCES.md (V about 15-17 m/s, sink about 4-5 m/s, maximum turn
    rate 5-10 deg/s at full asymmetric deflection). ``t_psi_s`` and ``k_psidot`` are
    engineering choices for a large canopy (slow yaw response, a few m/s more sink in a
    hard turn), not identified from flight data.
    """

    v_ha0_mps: float = 16.0
    """Horizontal airspeed in trim (m/s)."""
    v_va0_mps: float = 4.5
    """Vertical airspeed (sink, positive down) in trim (m/s)."""
    k_psi_rad_s: float = math.radians(8.0)
    """Steady yaw rate per unit asymmetric deflection (rad/s at delta_a = 1)."""
    t_psi_s: float = 2.0
    """Yaw-rate time constant (s)."""
    k_psidot_m: float = 8.0
    """Extra sink per yaw rate (m/s per rad/s)."""

    def __post_init__(self) -> None:
        for name in ("v_ha0_mps", "v_va0_mps", "k_psi_rad_s", "t_psi_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"3DOF parameter {name} must be a positive number, got {value!r}")
        if not (math.isfinite(self.k_psidot_m) and self.k_psidot_m >= 0.0):
            raise ValueError(f"3DOF parameter k_psidot_m must be >= 0, got {self.k_psidot_m!r}")


@njit
def _rhs3(x, args, dx):
    """dx/dt of eqs. (47)-(50) into ``dx``; ``args = (delta_a, wind NED m/s, k)`` with
    ``k = [V_ha0, V_va0, K_psidot, K_psi, T_psi]``."""
    delta_a, wind, k = args
    psi = x[3]
    psidot = x[4]
    dx[0] = k[0] * math.cos(psi) + wind[0]
    dx[1] = k[0] * math.sin(psi) + wind[1]
    dx[2] = k[1] + k[2] * abs(psidot) + wind[2]
    dx[3] = psidot
    dx[4] = (k[3] * delta_a - psidot) / k[4]


_rk4 = rk4_stepper(_rhs3)


@njit
def _integrate3(x0, dt_s, substeps, args):
    """One step of the 3DOF model (RK4, command and wind held), heading wrapped."""
    x = _rk4(x0, dt_s, substeps, args)
    if abs(x[3]) > math.pi:
        x[3] = wrap_pi(x[3])
    return x


class ThreeDofModel:
    """The 3DOF model of thesis section 3.5.1 behind the VehicleModel protocol."""

    name = "3dof"

    def __init__(self, params: ThreeDofParams | None = None) -> None:
        self.params = params if params is not None else ThreeDofParams()

    def initial_state(self, start: StartState, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> np.ndarray:
        n, e, d = start.pos_ned_m
        return np.array([n, e, d, start.heading_rad, 0.0])

    def _args(self, delta_a: float, wind_ned_mps: np.ndarray) -> tuple:
        p = self.params
        k = np.array([p.v_ha0_mps, p.v_va0_mps, p.k_psidot_m, p.k_psi_rad_s, p.t_psi_s])
        return float(delta_a), np.asarray(wind_ned_mps, dtype=float), k

    def _derivative(self, x: np.ndarray, delta_a: float, wind_ned_mps: np.ndarray) -> np.ndarray:
        dx = np.empty(5)
        _rhs3(np.asarray(x, dtype=float), self._args(delta_a, wind_ned_mps), dx)
        return dx

    def step(self, x: np.ndarray, dt_s: float, command: SymAsym, wind_ned_mps: np.ndarray,
             rho_kgpm3: float) -> np.ndarray:
        return _integrate3(np.asarray(x, float), float(dt_s), substeps_for(dt_s, SUBSTEP_HZ),
                           self._args(command.delta_a, wind_ned_mps))

    def truth(self, x: np.ndarray, command: SymAsym, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> VehicleTruth:
        p = self.params
        wind = np.asarray(wind_ned_mps, dtype=float)
        dx = self._derivative(x, command.delta_a, wind)
        psi, psidot = float(x[3]), float(x[4])
        # coordinated-turn bank: the lift tilts to supply the centripetal acceleration V * psidot
        roll = math.atan2(p.v_ha0_mps * psidot, GRAVITY_MPS2)
        pitch = 0.0
        omega_body = np.array([0.0, psidot * math.sin(roll), psidot * math.cos(roll)])
        # specific force in the body frame of a coordinated turn: lift only, -g / cos(roll) along z
        specific_force = np.array([0.0, 0.0, -GRAVITY_MPS2 / math.cos(roll)])
        airspeed = math.hypot(p.v_ha0_mps, p.v_va0_mps + p.k_psidot_m * abs(psidot))
        return VehicleTruth(
            pos_ned_m=np.array(x[0:3], dtype=float),
            v_ned_mps=dx[0:3].copy(),
            euler_rad=np.array([roll, pitch, psi]),
            omega_body_rad_s=omega_body,
            specific_force_body_mps2=specific_force,
            airspeed_mps=airspeed,
        )
