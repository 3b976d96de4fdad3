"""6DOF rigid parafoil-payload model with apparent mass (thesis section 3.5.3, eqs. 79-82).

State ``x`` (12 floats)::

    [north_m, east_m, down_m,            position of the system CoM, NED, origin at the landing point
     phi_rad, theta_rad, psi_rad,        Euler 3-2-1 roll, pitch, yaw of BF w.r.t. NED
     u_mps, v_mps, w_mps,                ground velocity of the CoM in BF (eq. 41: V = R_bn^T v)
     p_rad_s, q_rad_s, r_rad_s]          body rates of BF w.r.t. NED, in BF

Equations implemented (per derivative evaluation):

- translational kinematics, eq. (41): ``[x, y, z]' = R_bn^T [u, v, w]`` with ``R_bn`` of eq. (4);
- rotational kinematics, eq. (6), with the singularity guard ``|cos theta| >= COS_THETA_MIN``
  (a parafoil never pitches near +-90 deg; the guard only keeps a diverging run finite);
- gravity, eq. (28), with the *solid* mass: the enclosed air's weight is carried by its own
  buoyancy, so eq. (33)'s enclosed mass adds inertia but no weight;
- aerodynamic force and moment about the CoM, eqs. (29)-(30), sideslip included, evaluated
  with the air velocity at the CoM ``v_a = v - R_bn W`` (ERRATA for eq. 69: the NED wind is
  rotated into BF with ``R_bn``). Side force convention: ``F_air = qS [-C_D, C_Y, -C_L]`` in
  the air-path frame AF, then rotated to BF with ``R_ab^T`` (``R_ab`` = BF -> AF, 3-2 sequence
  alpha, beta, section 3.3.2); ``C_Ybeta < 0`` opposes sideslip;
- apparent mass force and apparent inertia moment of Lissaman & Brown in CF rotated to BF
  (eqs. 35-40, 64-77, with eq. 78's Munk term neglected as the thesis does), acting at the
  apparent-mass centre ``r_bm`` (the thesis' CoAM = ParCoM assumption);
- the Newton-Euler system eq. (80) with right-hand sides eqs. (81)-(82), mass matrix
  inverted once per ``step`` (it depends on the air density only).

One correction to eqs. (70)/(81): the apparent mass reacts to the acceleration of the canopy
*relative to the air*. With the ground velocity as state and a wind ``W`` steady in NED, the
body-frame derivative of the canopy air velocity is ``v' + omega x R_bn W + omega' x r_bm``;
the thesis drops ``omega x R_bn W``. It vanishes in straight flight (trim is unchanged) and
keeps the model Galilean-invariant in turns with wind. Included here.

Integration: classical RK4 with ``SUBSTEP_HZ`` substeps (>= 100 Hz) inside each ``step``;
wind and density held over the call (protocol). The kernels are pure scalar code compiled by
numba when available (see :mod:`simulator.dynamics._jit`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from links.deflection import SymAsym
from simulator.dynamics._jit import njit
from simulator.dynamics.apparent_mass import (
    apparent_matrices_body,
    generalized_mass_matrix,
    lissaman_brown_volumes,
)
from simulator.dynamics.integrate import rk4_stepper, substeps_for, wrap_pi
from simulator.dynamics.protocol import GRAVITY_MPS2, StartState, VehicleTruth
from simulator.vehicles.params import VehicleParams

SUBSTEP_HZ = 200.0
"""RK4 rate inside each step (Hz). 200 Hz: 8 substeps per 25 Hz frame, > the 100 Hz floor and
well inside the stability limit of the fastest (roll-damping) mode of the small vehicle."""
COS_THETA_MIN = 1e-3
"""Euler singularity guard: ``cos(theta)`` is kept at least this far from zero (eq. 6)."""
AIRSPEED_MIN_MPS = 0.1
"""Floor on the airspeed that divides the rate derivatives (eq. 30) and the sideslip (eq. 14)."""
STATE_SIZE = 12
IDX_POS = slice(0, 3)
IDX_EULER = slice(3, 6)
IDX_VEL = slice(6, 9)
IDX_RATES = slice(9, 12)

# layout of the constant vector handed to the kernel (per vehicle, density independent)
K_MASS, K_VENC, K_AREA, K_SPAN, K_CHORD = 0, 1, 2, 3, 4
K_CD0, K_CDA2, K_CDDS, K_CYB, K_CL0, K_CLA, K_CLDS = 5, 6, 7, 8, 9, 10, 11
K_CM0, K_CMA, K_CMQ = 12, 13, 14
K_CLB, K_CLP, K_CLR, K_CLDA = 15, 16, 17, 18
K_CNB, K_CNP, K_CNR, K_CNDA = 19, 20, 21, 22
K_RBM = 23          # 3 entries: r_bm x, y, z (m)
K_IT = 26           # 9 entries: I_t row-major (kg m^2)
K_IAM = 35          # 9 entries: I_AM_bar per unit density (m^3), row-major
K_IAI = 44          # 9 entries: I_AI_bar per unit density (m^5), row-major
K_SIZE = 53


@njit
def _rhs(x, ds, da, wind, rho, k, minv, dx):
    """Write dx/dt of the 12-state model into ``dx``; returns the body acceleration ``v' + w x v``.

    ``wind`` NED (m/s), ``rho`` (kg/m^3), ``k`` the constant vector (layout ``K_*``),
    ``minv`` the inverse of the eq. (80) mass matrix at this density.
    """
    phi = x[3]
    th = x[4]
    psi = x[5]
    u = x[6]
    v = x[7]
    w = x[8]
    p = x[9]
    q = x[10]
    r = x[11]
    sf = math.sin(phi)
    cf = math.cos(phi)
    st = math.sin(th)
    ct = math.cos(th)
    sp = math.sin(psi)
    cp = math.cos(psi)
    # R_bn, NED -> BF (eq. 4)
    r00 = ct * cp
    r01 = ct * sp
    r02 = -st
    r10 = sf * st * cp - cf * sp
    r11 = sf * st * sp + cf * cp
    r12 = sf * ct
    r20 = cf * st * cp + sf * sp
    r21 = cf * st * sp - sf * cp
    r22 = cf * ct
    # translational kinematics, eq. (41)
    dx[0] = r00 * u + r10 * v + r20 * w
    dx[1] = r01 * u + r11 * v + r21 * w
    dx[2] = r02 * u + r12 * v + r22 * w
    # rotational kinematics, eq. (6), guarded
    ctg = ct
    if abs(ctg) < COS_THETA_MIN:
        ctg = math.copysign(COS_THETA_MIN, ct)
    qr = sf * q + cf * r
    dx[3] = p + qr * st / ctg
    dx[4] = cf * q - sf * r
    dx[5] = qr / ctg
    # wind in BF (ERRATA eq. 69) and air velocity at the CoM
    wbx = r00 * wind[0] + r01 * wind[1] + r02 * wind[2]
    wby = r10 * wind[0] + r11 * wind[1] + r12 * wind[2]
    wbz = r20 * wind[0] + r21 * wind[1] + r22 * wind[2]
    ua = u - wbx
    va = v - wby
    wa = w - wbz
    vair = math.sqrt(ua * ua + va * va + wa * wa)
    vs = max(vair, AIRSPEED_MIN_MPS)
    alpha = math.atan2(wa, ua)
    sb_arg = min(1.0, max(-1.0, va / vs))
    beta = math.asin(sb_arg)
    qs = 0.5 * rho * vair * vair * k[K_AREA]
    span = k[K_SPAN]
    chord = k[K_CHORD]
    # aerodynamic force, eq. (29): AF components then R_ab^T
    c_d = k[K_CD0] + k[K_CDA2] * alpha * alpha + k[K_CDDS] * ds
    c_y = k[K_CYB] * beta
    c_l = k[K_CL0] + k[K_CLA] * alpha + k[K_CLDS] * ds
    fax = -c_d * qs
    fay = c_y * qs
    faz = -c_l * qs
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    cb = math.cos(beta)
    sb = math.sin(beta)
    fx = ca * cb * fax - ca * sb * fay - sa * faz
    fy = sb * fax + cb * fay
    fz = sa * cb * fax - sa * sb * fay + ca * faz
    # aerodynamic moment about the CoM, eq. (30)
    hb = span / (2.0 * vs)
    hc = chord / (2.0 * vs)
    mx = qs * span * (k[K_CLB] * beta + hb * (k[K_CLP] * p + k[K_CLR] * r) + k[K_CLDA] * da)
    my = qs * chord * (k[K_CM0] + k[K_CMA] * alpha + hc * k[K_CMQ] * q)
    mz = qs * span * (k[K_CNB] * beta + hb * (k[K_CNP] * p + k[K_CNR] * r) + k[K_CNDA] * da)
    # gravity, eq. (28), solid mass only
    mg = k[K_MASS] * GRAVITY_MPS2
    fx += -st * mg
    fy += ct * sf * mg
    fz += ct * cf * mg
    # apparent mass: canopy air velocity v_ac = v_a + omega x r_bm (eq. 69)
    rx = k[K_RBM]
    ry = k[K_RBM + 1]
    rz = k[K_RBM + 2]
    vacx = ua + q * rz - r * ry
    vacy = va + r * rx - p * rz
    vacz = wa + p * ry - q * rx
    i0 = K_IAM
    hx = rho * (k[i0] * vacx + k[i0 + 1] * vacy + k[i0 + 2] * vacz)
    hy = rho * (k[i0 + 3] * vacx + k[i0 + 4] * vacy + k[i0 + 5] * vacz)
    hz = rho * (k[i0 + 6] * vacx + k[i0 + 7] * vacy + k[i0 + 8] * vacz)
    # omega x (I_AM v_ac) + I_AM (omega x W_b)  (the second term: see module docstring)
    owx = q * wbz - r * wby
    owy = r * wbx - p * wbz
    owz = p * wby - q * wbx
    tx = q * hz - r * hy + rho * (k[i0] * owx + k[i0 + 1] * owy + k[i0 + 2] * owz)
    ty = r * hx - p * hz + rho * (k[i0 + 3] * owx + k[i0 + 4] * owy + k[i0 + 5] * owz)
    tz = p * hy - q * hx + rho * (k[i0 + 6] * owx + k[i0 + 7] * owy + k[i0 + 8] * owz)
    m_t = k[K_MASS] + rho * k[K_VENC]
    # P1, eq. (81)
    p1x = fx - m_t * (q * w - r * v) - tx
    p1y = fy - m_t * (r * u - p * w) - ty
    p1z = fz - m_t * (p * v - q * u) - tz
    # (I_t + I_AI) omega
    j0 = K_IT
    a0 = K_IAI
    jx = (k[j0] + rho * k[a0]) * p + (k[j0 + 1] + rho * k[a0 + 1]) * q + (k[j0 + 2] + rho * k[a0 + 2]) * r
    jy = (k[j0 + 3] + rho * k[a0 + 3]) * p + (k[j0 + 4] + rho * k[a0 + 4]) * q + (k[j0 + 5] + rho * k[a0 + 5]) * r
    jz = (k[j0 + 6] + rho * k[a0 + 6]) * p + (k[j0 + 7] + rho * k[a0 + 7]) * q + (k[j0 + 8] + rho * k[a0 + 8]) * r
    # P2, eq. (82): M_A - omega x (I_t + I_AI) omega - r_bm x (the apparent-mass velocity terms)
    p2x = mx - (q * jz - r * jy) - (ry * tz - rz * ty)
    p2y = my - (r * jx - p * jz) - (rz * tx - rx * tz)
    p2z = mz - (p * jy - q * jx) - (rx * ty - ry * tx)
    for i in range(6):
        dx[6 + i] = (minv[i, 0] * p1x + minv[i, 1] * p1y + minv[i, 2] * p1z
                     + minv[i, 3] * p2x + minv[i, 4] * p2y + minv[i, 5] * p2z)
    return m_t


@njit
def _mass_inverse(m0, m1, rho):
    """Inverse of the 6x6 mass matrix ``m0 + rho m1`` at density ``rho`` (kg/m^3), eq. (82)."""
    return np.linalg.inv(m0 + rho * m1)


@njit
def _rhs_step(x, args, dx):
    """:func:`_rhs` in the integrator's form; ``args = (ds, da, wind, rho, k, minv)``."""
    ds, da, wind, rho, k, minv = args
    _rhs(x, ds, da, wind, rho, k, minv, dx)


_rk4 = rk4_stepper(_rhs_step)


@njit
def _integrate(x0, dt_s, substeps, ds, da, wind, rho, k, m0, m1):
    """One step of the 6DOF model (RK4, command, wind and density held), yaw wrapped."""
    x = _rk4(x0, dt_s, substeps, (ds, da, wind, rho, k, _mass_inverse(m0, m1, rho)))
    if abs(x[5]) > math.pi:
        x[5] = wrap_pi(x[5])
    return x


@njit
def _truth_kernel(x, ds, da, wind, rho, k, m0, m1, out):
    """What sensors see of state ``x``: ``out[0:3]`` the ground velocity (NED), ``out[3:6]`` the
    specific force at the centre of mass (body), ``out[6]`` the airspeed (one compiled call per frame)."""
    minv = _mass_inverse(m0, m1, rho)
    dx = np.empty(x.shape[0])
    _rhs(x, ds, da, wind, rho, k, minv, dx)
    phi, theta, psi = x[3], x[4], x[5]
    u, v, w = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    out[0], out[1], out[2] = dx[0], dx[1], dx[2]
    out[3] = dx[6] + q * w - r * v + GRAVITY_MPS2 * st
    out[4] = dx[7] + r * u - p * w - GRAVITY_MPS2 * ct * sf
    out[5] = dx[8] + p * v - q * u - GRAVITY_MPS2 * ct * cf
    # air velocity in body axes: v_body - R_bn wind (eq. 4 rows)
    ua = u - (ct * cp * wind[0] + ct * sp * wind[1] - st * wind[2])
    va = v - ((sf * st * cp - cf * sp) * wind[0] + (sf * st * sp + cf * cp) * wind[1] + sf * ct * wind[2])
    wa = w - ((cf * st * cp + sf * sp) * wind[0] + (cf * st * sp - sf * cp) * wind[1] + cf * ct * wind[2])
    out[6] = math.sqrt(ua * ua + va * va + wa * wa)


def euler_to_rbn(phi: float, theta: float, psi: float) -> np.ndarray:
    """``R_bn`` (NED -> BF) of eq. (4) for Euler 3-2-1 angles (rad)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    return np.array([
        [ct * cp, ct * sp, -st],
        [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
        [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
    ])


@dataclass(frozen=True, slots=True)
class GlideTrim:
    """Straight steady glide of the 6DOF model at one symmetric deflection, no wind (air frame)."""

    delta_s: float
    alpha_rad: float
    theta_rad: float
    airspeed_mps: float
    flight_path_angle_rad: float
    """Air-relative flight-path angle, negative descending (eq. 13: gamma_a = -asin(V_za / V_a))."""

    @property
    def horizontal_airspeed_mps(self) -> float:
        return self.airspeed_mps * math.cos(self.flight_path_angle_rad)

    @property
    def sink_mps(self) -> float:
        """Vertical airspeed, positive down (m/s)."""
        return -self.airspeed_mps * math.sin(self.flight_path_angle_rad)

    @property
    def glide_ratio(self) -> float:
        return self.horizontal_airspeed_mps / self.sink_mps


class SixDofModel:
    """The 6DOF model behind the VehicleModel protocol; built from one vehicle file's parameters."""

    name = "6dof"

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.volumes = lissaman_brown_volumes(params.span_m, params.chord_m, params.thickness_m,
                                              params.arc_height_m)
        i_am_unit, i_ai_unit = apparent_matrices_body(self.volumes, params.rigging_angle_rad, 1.0)
        r_bm = params.r_bm_m
        zero = np.zeros((3, 3))
        self._m0 = generalized_mass_matrix(params.mass_kg, params.inertia_kgm2, zero, zero, r_bm)
        self._m1 = generalized_mass_matrix(params.enclosed_air_volume_m3, zero, i_am_unit, i_ai_unit, r_bm)
        k = np.zeros(K_SIZE)
        k[K_MASS] = params.mass_kg
        k[K_VENC] = params.enclosed_air_volume_m3
        k[K_AREA] = params.area_m2
        k[K_SPAN] = params.span_m
        k[K_CHORD] = params.chord_m
        for index, value in (
            (K_CD0, params.cd_0), (K_CDA2, params.cd_alpha2), (K_CDDS, params.cd_ds), (K_CYB, params.cy_beta),
            (K_CL0, params.clift_0), (K_CLA, params.clift_alpha), (K_CLDS, params.clift_ds),
            (K_CM0, params.cm_0), (K_CMA, params.cm_alpha), (K_CMQ, params.cm_q),
            (K_CLB, params.croll_beta), (K_CLP, params.croll_p), (K_CLR, params.croll_r), (K_CLDA, params.croll_da),
            (K_CNB, params.cn_beta), (K_CNP, params.cn_p), (K_CNR, params.cn_r), (K_CNDA, params.cn_da),
        ):
            k[index] = value
        k[K_RBM:K_RBM + 3] = r_bm
        k[K_IT:K_IT + 9] = params.inertia_kgm2.ravel()
        k[K_IAM:K_IAM + 9] = i_am_unit.ravel()
        k[K_IAI:K_IAI + 9] = i_ai_unit.ravel()
        self._k = k

    # --- physics helpers -------------------------------------------------------------------
    def mass_matrix(self, rho_kgpm3: float) -> np.ndarray:
        """The 6x6 mass matrix of eq. (80) at air density ``rho_kgpm3``."""
        return self._m0 + rho_kgpm3 * self._m1

    def derivative(self, x: np.ndarray, command: SymAsym, wind_ned_mps: np.ndarray,
                   rho_kgpm3: float) -> np.ndarray:
        """dx/dt of the 12-state model (the right-hand side that ``step`` integrates)."""
        dx = np.empty(STATE_SIZE)
        minv = np.linalg.inv(self.mass_matrix(rho_kgpm3))
        _rhs(np.asarray(x, dtype=float), float(command.delta_s), float(command.delta_a),
             np.asarray(wind_ned_mps, dtype=float), float(rho_kgpm3), self._k, minv, dx)
        return dx

    def glide_trim(self, delta_s: float, rho_kgpm3: float) -> GlideTrim:
        """Closed-form straight glide: ``Cm = 0`` fixes alpha, force balance fixes V and gamma.

        With ``omega = 0`` and ``beta = 0`` the right-hand sides (81)-(82) reduce to
        ``F_A + F_G`` and ``M_A``, so the trim is exact: ``alpha = -Cm0/Cma``,
        ``tan(-gamma) = C_D/C_L``, ``V = sqrt(2 m g / (rho S sqrt(C_L^2 + C_D^2)))``,
        ``theta = alpha + gamma``. Independent of the wind (air-relative).
        """
        p = self.params
        alpha = p.alpha_trim_rad
        c_l = p.clift_0 + p.clift_alpha * alpha + p.clift_ds * delta_s
        c_d = p.cd_0 + p.cd_alpha2 * alpha**2 + p.cd_ds * delta_s
        if c_l <= 0.0 or c_d <= 0.0:
            raise ValueError(f"{p.name}: no glide trim at delta_s={delta_s} (C_L={c_l:.3f}, C_D={c_d:.3f})")
        gamma = -math.atan2(c_d, c_l)
        airspeed = math.sqrt(2.0 * p.mass_kg * GRAVITY_MPS2 / (rho_kgpm3 * p.area_m2 * math.hypot(c_l, c_d)))
        return GlideTrim(delta_s=delta_s, alpha_rad=alpha, theta_rad=alpha + gamma, airspeed_mps=airspeed,
                         flight_path_angle_rad=gamma)

    # --- VehicleModel protocol --------------------------------------------------------------
    def initial_state(self, start: StartState, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> np.ndarray:
        """Trimmed straight glide at ``start.delta_s``, air heading ``start.heading_rad``, in the wind."""
        trim = self.glide_trim(start.delta_s, rho_kgpm3)
        x = np.zeros(STATE_SIZE)
        x[IDX_POS] = start.pos_ned_m
        x[IDX_EULER] = (0.0, trim.theta_rad, start.heading_rad)
        v_air_body = trim.airspeed_mps * np.array([math.cos(trim.alpha_rad), 0.0, math.sin(trim.alpha_rad)])
        r_bn = euler_to_rbn(0.0, trim.theta_rad, start.heading_rad)
        x[IDX_VEL] = v_air_body + r_bn @ np.asarray(wind_ned_mps, dtype=float)
        return x

    def step(self, x: np.ndarray, dt_s: float, command: SymAsym, wind_ned_mps: np.ndarray,
             rho_kgpm3: float) -> np.ndarray:
        return _integrate(np.asarray(x, dtype=float), float(dt_s), substeps_for(dt_s, SUBSTEP_HZ),
                          float(command.delta_s), float(command.delta_a), np.asarray(wind_ned_mps, dtype=float),
                          float(rho_kgpm3), self._k, self._m0, self._m1)

    def truth(self, x: np.ndarray, command: SymAsym, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> VehicleTruth:
        x = np.asarray(x, dtype=float)
        out = np.empty(7)
        _truth_kernel(x, float(command.delta_s), float(command.delta_a), np.asarray(wind_ned_mps, dtype=float),
                      float(rho_kgpm3), self._k, self._m0, self._m1, out)
        return VehicleTruth(  # views of ``out`` are the truth's own (a new array per call)
            pos_ned_m=x[IDX_POS].copy(),
            v_ned_mps=out[0:3],
            euler_rad=x[IDX_EULER].copy(),
            omega_body_rad_s=x[IDX_RATES].copy(),
            specific_force_body_mps2=out[3:6],
            airspeed_mps=float(out[6]),
        )
