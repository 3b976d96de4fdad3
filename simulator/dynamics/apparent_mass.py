"""Apparent mass and apparent inertia of a ram-air canopy (Lissaman & Brown; thesis eqs. 35-40, 64-77).

Lissaman & Brown (AIAA 93-1236) give the apparent-mass volumes and apparent-inertia
volume-moments of an arched, cambered canopy from its geometry; each is multiplied by the
air density. The results are diagonal in the canopy frame CF (eqs. 39-40). The canopy frame
is the body frame BF rotated about y by the rigging angle ``mu`` (eq. 66); the matrices seen
from BF are ``I_bar = R_cb^T I R_cb`` (eqs. 76-77).

Symbols (REFERENCES.md): ``a* = arc/b``, ``t* = t/c``, ``AR = b/c``.

- ``A  = 0.666 (1 + 8/3 a*^2) t^2 b``
- ``B  = 0.267 (t^2 + 2 a^2 (1 - t*^2)) c``
- ``C  = 0.785 sqrt(1 + 2 a*^2 (1 - t*^2)) AR/(1 + AR) b c^2``
- ``IA = 0.055 AR/(1 + AR) b^3 c^2``
- ``IB = 0.0308 AR/(1 + AR) [1 + (pi/6)(1 + AR) AR a*^2 t*^2] b c^4``
- ``IC = 0.0555 (1 + 8 a*^2) t^2 b^3``

Pure functions, SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Lissaman & Brown empirical factors (AIAA 93-1236, as quoted in shared/REFERENCES.md)
LB_A_FACTOR = 0.666
LB_A_ARC_FACTOR = 8.0 / 3.0
LB_B_FACTOR = 0.267
LB_C_FACTOR = 0.785
LB_IA_FACTOR = 0.055
LB_IB_FACTOR = 0.0308
LB_IB_ARC_FACTOR = math.pi / 6.0
LB_IC_FACTOR = 0.0555
LB_IC_ARC_FACTOR = 8.0


@dataclass(frozen=True, slots=True)
class ApparentMassVolumes:
    """Lissaman-Brown volumes (m^3) and volume-moments (m^5); multiply by rho (kg/m^3) for kg, kg m^2."""

    a_m3: float
    b_m3: float
    c_m3: float
    ia_m5: float
    ib_m5: float
    ic_m5: float


def lissaman_brown_volumes(span_m: float, chord_m: float, thickness_m: float,
                           arc_height_m: float) -> ApparentMassVolumes:
    """Apparent-mass volumes of an arched canopy (canopy frame, diagonal), Lissaman & Brown."""
    b, c, t, a = span_m, chord_m, thickness_m, arc_height_m
    a_star = a / b
    t_star = t / c
    aspect = b / c
    ar_factor = aspect / (1.0 + aspect)
    return ApparentMassVolumes(
        a_m3=LB_A_FACTOR * (1.0 + LB_A_ARC_FACTOR * a_star**2) * t**2 * b,
        b_m3=LB_B_FACTOR * (t**2 + 2.0 * a**2 * (1.0 - t_star**2)) * c,
        c_m3=LB_C_FACTOR * math.sqrt(1.0 + 2.0 * a_star**2 * (1.0 - t_star**2)) * ar_factor * b * c**2,
        ia_m5=LB_IA_FACTOR * ar_factor * b**3 * c**2,
        ib_m5=LB_IB_FACTOR * ar_factor * (1.0 + LB_IB_ARC_FACTOR * (1.0 + aspect) * aspect * a_star**2 * t_star**2)
        * b * c**4,
        ic_m5=LB_IC_FACTOR * (1.0 + LB_IC_ARC_FACTOR * a_star**2) * t**2 * b**3,
    )


def canopy_rotation(rigging_rad: float) -> np.ndarray:
    """``R_cb``: body frame BF to canopy frame CF, a rotation about y by the rigging angle (eq. 66)."""
    cm, sm = math.cos(rigging_rad), math.sin(rigging_rad)
    return np.array([[cm, 0.0, -sm], [0.0, 1.0, 0.0], [sm, 0.0, cm]])


def apparent_matrices_body(volumes: ApparentMassVolumes, rigging_rad: float,
                           rho_kgpm3: float) -> tuple[np.ndarray, np.ndarray]:
    """``(I_AM_bar, I_AI_bar)`` in the body frame (kg, kg m^2): eqs. (39)-(40) rotated by eqs. (76)-(77)."""
    r_cb = canopy_rotation(rigging_rad)
    i_am = rho_kgpm3 * np.diag([volumes.a_m3, volumes.b_m3, volumes.c_m3])
    i_ai = rho_kgpm3 * np.diag([volumes.ia_m5, volumes.ib_m5, volumes.ic_m5])
    return r_cb.T @ i_am @ r_cb, r_cb.T @ i_ai @ r_cb


def skew(v: np.ndarray) -> np.ndarray:
    """``S(v)`` with ``S(v) x = v x x`` (eq. 22)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def generalized_mass_matrix(mass_inertial_kg: float, inertia_kgm2: np.ndarray, i_am_bar: np.ndarray,
                            i_ai_bar: np.ndarray, r_bm_m: np.ndarray) -> np.ndarray:
    """The 6x6 matrix on the left of eq. (80), multiplying ``[u', v', w', p', q', r']``.

    ``[[m I + I_AM, -I_AM S(r_bm)], [S(r_bm) I_AM, I_t + I_AI - S(r_bm) I_AM S(r_bm)]]``
    with ``r_bm`` the vector from the system centre of mass to the apparent-mass centre (BF, m).
    """
    s_r = skew(np.asarray(r_bm_m, dtype=float))
    top = np.hstack([mass_inertial_kg * np.eye(3) + i_am_bar, -i_am_bar @ s_r])
    bottom = np.hstack([s_r @ i_am_bar, inertia_kgm2 + i_ai_bar - s_r @ i_am_bar @ s_r])
    return np.vstack([top, bottom])
