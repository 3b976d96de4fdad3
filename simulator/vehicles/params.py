"""Vehicle parameters in SI units, as read from one ``simulator/vehicles/<name>.toml`` file.

No file access here (see :mod:`simulator.vehicles.loader`). Frames: body frame BF (x nose,
y right, z down, origin at the system centre of mass). Aerodynamic coefficients follow the
thesis eqs. (29)-(30): non-dimensional, angle derivatives per radian, rate derivatives per
non-dimensional rate (``p b / 2V``, ``q c / 2V``, ``r b / 2V``), control derivatives per unit
non-dimensional deflection (eq. 32).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """Everything a 6DOF / 4DOF / 3DOF model of one parafoil-payload vehicle needs (SI units)."""

    name: str
    description: str
    # --- mass (section [mass]) ---
    mass_kg: float
    """Payload + canopy + lines, without the enclosed air (eq. 27)."""
    enclosed_air_volume_m3: float
    """Air volume trapped in the inflated canopy; its mass ``rho * volume`` joins the inertial mass (eq. 33)."""
    ixx_kgm2: float
    iyy_kgm2: float
    izz_kgm2: float
    ixz_kgm2: float
    """Product of inertia as it appears in the tensor of eq. (17) (``I_t[0, 2]``), kg m^2."""
    apparent_mass_centre_x_m: float
    """``r_bm`` x: system CoM to apparent-mass centre, body x (m), eq. (65)."""
    apparent_mass_centre_z_m: float
    """``r_bm`` z: system CoM to apparent-mass centre, body z (m, negative = above the CoM)."""
    # --- geometry (section [geometry]) ---
    area_m2: float
    span_m: float
    chord_m: float
    thickness_m: float
    arc_height_m: float
    rigging_angle_rad: float
    """``mu``: canopy frame pitched relative to the body frame (eq. 66); negative = nose down."""
    # --- aerodynamics (section [aerodynamics]) ---
    cd_0: float
    cd_alpha2: float
    cd_ds: float
    cy_beta: float
    clift_0: float
    clift_alpha: float
    clift_ds: float
    cm_0: float
    cm_alpha: float
    cm_q: float
    croll_beta: float
    croll_p: float
    croll_r: float
    croll_da: float
    cn_beta: float
    cn_p: float
    cn_r: float
    cn_da: float
    # --- reduced models (section [reduced]), fitted to this vehicle's 6DOF model ---
    k_psi_rad_s: float
    """Steady yaw rate at full asymmetric deflection, delta_s = 0 (eqs. 48, 62), rad/s."""
    k_phi_rad: float
    """Steady roll angle at full asymmetric deflection, delta_s = 0 (eq. 63), rad."""
    t_psi_s: float
    """Yaw-rate time constant of the 3DOF/4DOF models (eqs. 48, 62), s."""
    t_phi_s: float
    """Roll time constant of the 4DOF model (eq. 63), s."""
    k_psidot_m: float
    """Extra sink per yaw rate in the 3DOF model (eq. 50), m/s per rad/s."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"vehicle {self.name}: {f.name} is not finite ({value!r})")

    @property
    def inertia_kgm2(self) -> np.ndarray:
        """Inertia tensor ``I_t`` of eq. (17), body frame, kg m^2."""
        return np.array([
            [self.ixx_kgm2, 0.0, self.ixz_kgm2],
            [0.0, self.iyy_kgm2, 0.0],
            [self.ixz_kgm2, 0.0, self.izz_kgm2],
        ])

    @property
    def r_bm_m(self) -> np.ndarray:
        """Vector from the system CoM to the apparent-mass centre, body frame (m)."""
        return np.array([self.apparent_mass_centre_x_m, 0.0, self.apparent_mass_centre_z_m])

    @property
    def alpha_trim_rad(self) -> float:
        """Angle of attack where the pitch moment of eq. (30) vanishes at q = 0: ``-Cm0 / Cma``."""
        return -self.cm_0 / self.cm_alpha
