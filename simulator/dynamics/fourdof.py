"""4DOF parafoil model: translational dynamics in the symmetry plane plus roll and yaw (thesis 3.5.2).

State ``x`` (8 floats)::

    [north_m, east_m, down_m,   CoM position, NED, origin at the landing point
     phi_rad, psi_rad,          roll and yaw (theta ~ 0, eq. 54)
     psidot_rad_s,              yaw rate
     u_mps, w_mps]              air velocity in BF along x and z (v ~ 0, eq. 52)

Equations:

- ``u' = (sin(a) L - cos(a) D)/m - sin(phi) psi' w`` and
  ``w' = -(cos(a) L + sin(a) D)/m + cos(phi) g + sin(phi) psi' u`` (eq. 59, rows 1 and 3),
  ``a = atan2(w, u)``;
- lift and drag independent of alpha (eqs. 60-61): ``D = q S (C_D0 + C_Dds delta_s)``,
  ``L = q S (C_L0 + C_Lds delta_s)``;
- yaw rate and roll as first-order lags (eqs. 62-63):
  ``T_psi psi'' + psi' = K_psi delta_a`` and ``T_phi phi' + phi = K_phi delta_a``;
- position: ``[x, y, z]' = R_bn^T [u, 0, w] + W`` with theta = 0 (eq. 41), the air velocity
  carried by a uniform wind ``W`` (NED) as eq. (42) generalises it.

The mass ``m`` is the solid mass (no apparent or enclosed mass, as the thesis' 4DOF).
RK4 with ``SUBSTEP_HZ`` substeps per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from links.deflection import SymAsym
from simulator.dynamics._jit import njit
from simulator.dynamics.integrate import rk4_stepper, substeps_for, wrap_pi
from simulator.dynamics.protocol import GRAVITY_MPS2, StartState, VehicleTruth
from simulator.vehicles.params import VehicleParams

SUBSTEP_HZ = 100.0
"""RK4 rate inside each step (Hz), the issue's floor."""
STATE_SIZE = 8
AIRSPEED_MIN_MPS = 0.1
"""Floor on the airspeed in the kinematic divisions."""


@dataclass(frozen=True, slots=True)
class FourDofParams:
    """Parameters of eqs. (59)-(63), SI units."""

    mass_kg: float
    area_m2: float
    cd_0: float
    cd_ds: float
    clift_0: float
    clift_ds: float
    k_psi_rad_s: float
    t_psi_s: float
    k_phi_rad: float
    t_phi_s: float

    def __post_init__(self) -> None:
        for name in ("mass_kg", "area_m2", "cd_0", "clift_0", "t_psi_s", "t_phi_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"4DOF parameter {name} must be positive, got {value!r}")

    @classmethod
    def from_vehicle(cls, v: VehicleParams) -> "FourDofParams":
        """Lift and drag of eqs. (60)-(61) frozen at the 6DOF trim angle of attack ``-Cm0/Cma``."""
        alpha = v.alpha_trim_rad
        return cls(
            mass_kg=v.mass_kg, area_m2=v.area_m2,
            cd_0=v.cd_0 + v.cd_alpha2 * alpha**2, cd_ds=v.cd_ds,
            clift_0=v.clift_0 + v.clift_alpha * alpha, clift_ds=v.clift_ds,
            k_psi_rad_s=v.k_psi_rad_s, t_psi_s=v.t_psi_s, k_phi_rad=v.k_phi_rad, t_phi_s=v.t_phi_s,
        )

    def as_array(self) -> np.ndarray:
        return np.array([self.mass_kg, self.area_m2, self.cd_0, self.cd_ds, self.clift_0, self.clift_ds,
                         self.k_psi_rad_s, self.t_psi_s, self.k_phi_rad, self.t_phi_s])


@njit
def _rhs4(x, ds, da, wind, rho, k, dx):
    """dx/dt of the 4DOF model into ``dx`` (layout of ``FourDofParams.as_array``)."""
    phi = x[3]
    psi = x[4]
    psidot = x[5]
    u = x[6]
    w = x[7]
    sf = math.sin(phi)
    cf = math.cos(phi)
    sp = math.sin(psi)
    cp = math.cos(psi)
    vair = max(math.sqrt(u * u + w * w), AIRSPEED_MIN_MPS)
    alpha = math.atan2(w, u)
    qs = 0.5 * rho * vair * vair * k[1]
    drag = qs * (k[2] + k[3] * ds)
    lift = qs * (k[4] + k[5] * ds)
    sa = math.sin(alpha)
    ca = math.cos(alpha)
    mass = k[0]
    # eq. (41) with theta = 0, v = 0: R_bn^T [u, 0, w]
    dx[0] = cp * u + sp * sf * w + wind[0]
    dx[1] = sp * u - cp * sf * w + wind[1]
    dx[2] = cf * w + wind[2]
    dx[3] = (k[8] * da - phi) / k[9]
    dx[4] = psidot
    dx[5] = (k[6] * da - psidot) / k[7]
    dx[6] = (sa * lift - ca * drag) / mass - sf * psidot * w
    dx[7] = -(ca * lift + sa * drag) / mass + cf * GRAVITY_MPS2 + sf * psidot * u


@njit
def _rhs4_step(x, args, dx):
    """:func:`_rhs4` in the integrator's form; ``args = (ds, da, wind, rho, k)``."""
    ds, da, wind, rho, k = args
    _rhs4(x, ds, da, wind, rho, k, dx)


_rk4 = rk4_stepper(_rhs4_step)


@njit
def _integrate4(x0, dt_s, substeps, ds, da, wind, rho, k):
    """One step of the 4DOF model (RK4, command, wind and density held), yaw wrapped."""
    x = _rk4(x0, dt_s, substeps, (ds, da, wind, rho, k))
    if abs(x[4]) > math.pi:
        x[4] = wrap_pi(x[4])
    return x


class FourDofModel:
    """The 4DOF model behind the VehicleModel protocol."""

    name = "4dof"

    def __init__(self, params: FourDofParams) -> None:
        self.params = params
        self._k = params.as_array()

    def glide(self, delta_s: float, rho_kgpm3: float) -> tuple[float, float]:
        """Straight-glide air velocity ``(u, w)`` in BF: ``tan(alpha) = D/L``, ``|V|`` from the weight."""
        p = self.params
        c_l = p.clift_0 + p.clift_ds * delta_s
        c_d = p.cd_0 + p.cd_ds * delta_s
        airspeed = math.sqrt(2.0 * p.mass_kg * GRAVITY_MPS2 / (rho_kgpm3 * p.area_m2 * math.hypot(c_l, c_d)))
        alpha = math.atan2(c_d, c_l)
        return airspeed * math.cos(alpha), airspeed * math.sin(alpha)

    def derivative(self, x: np.ndarray, command: SymAsym, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> np.ndarray:
        dx = np.empty(STATE_SIZE)
        _rhs4(np.asarray(x, float), float(command.delta_s), float(command.delta_a),
              np.asarray(wind_ned_mps, float), float(rho_kgpm3), self._k, dx)
        return dx

    def initial_state(self, start: StartState, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> np.ndarray:
        u, w = self.glide(start.delta_s, rho_kgpm3)
        n, e, d = start.pos_ned_m
        return np.array([n, e, d, 0.0, start.heading_rad, 0.0, u, w])

    def step(self, x: np.ndarray, dt_s: float, command: SymAsym, wind_ned_mps: np.ndarray,
             rho_kgpm3: float) -> np.ndarray:
        return _integrate4(np.asarray(x, float), float(dt_s), substeps_for(dt_s, SUBSTEP_HZ),
                           float(command.delta_s), float(command.delta_a), np.asarray(wind_ned_mps, float),
                           float(rho_kgpm3), self._k)

    def truth(self, x: np.ndarray, command: SymAsym, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> VehicleTruth:
        x = np.asarray(x, float)
        dx = self.derivative(x, command, wind_ned_mps, rho_kgpm3)
        phi, psi, psidot, u, w = x[3], x[4], x[5], x[6], x[7]
        sf, cf = math.sin(phi), math.cos(phi)
        # body rates with theta = 0 (eq. 55): p = phi', q = psi' sin(phi), r = psi' cos(phi)
        omega = np.array([dx[3], psidot * sf, psidot * cf])
        p, q, r = omega
        accel = np.array([dx[6] + q * w, r * u - p * w, dx[7] - q * u])
        gravity_body = GRAVITY_MPS2 * np.array([0.0, sf, cf])
        return VehicleTruth(
            pos_ned_m=x[0:3].copy(),
            v_ned_mps=dx[0:3].copy(),
            euler_rad=np.array([phi, 0.0, psi]),
            omega_body_rad_s=omega,
            specific_force_body_mps2=accel - gravity_body,
            airspeed_mps=float(math.hypot(u, w)),
        )
