"""Component mass model: system CoM, inertia tensor and apparent-mass centre of a parafoil-payload.

Used to derive the ``[mass]`` section of ``space_rider_class.toml`` (its own numbers are
proprietary, ERRATA.md); a test recomputes them and checks the file. Pure functions.

Components, body frame (x forward, z down), heights measured upward from the payload centre:

- payload: a uniform solid box ``length x width x height`` (x, y, z) centred at the origin;
- canopy: a thin flat plate ``span x chord`` at height ``rigging_length`` (its own inertia
  ``m b^2/12`` in roll, ``m c^2/12`` in pitch, their sum in yaw); the arc is neglected here;
- suspension lines and risers: a uniform rod from the payload centre to the canopy.

- enclosed air (issue 10, item 10): the air held in the inflated cells, ``rho * volume``, a
  thin slab ``span x chord`` at the canopy centre that turns with the canopy. Its inertia about
  the system CoM (own plate inertia plus the parallel-axis term in roll and pitch) joins
  ``I_t``; its mass does not join ``mass`` and it does not move the CoM (it has no weight in
  air; the 6DOF adds ``rho * volume`` to the translational mass at the CoM, eq. 33). Evaluated at
  ``ENCLOSED_AIR_RHO_KGPM3`` (sea level): the file's inertia is a constant, so it overstates the
  air's share by up to 15 % above 1500 m (rho 1.06) and 40 % at 5 km. The translational
  coupling of that offset mass (``m S(r)`` terms, like the apparent mass's) is not modelled; it
  would lower its roll and pitch share by about ``m_air / (m + m_air)`` (10 %).

The apparent-mass centre is placed at the canopy centre (the thesis' CoAM = ParCoM assumption,
section 3.5.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BOX_INERTIA_DIVISOR = 12.0
"""Uniform box / rod / plate: ``I = m (a^2 + b^2) / 12`` about its centre."""
ROD_CENTRE_FRACTION = 0.5
"""A uniform rod's centre of mass is at half its length."""
ENCLOSED_AIR_RHO_KGPM3 = 1.225
"""Air density at which the enclosed air's inertia is evaluated (ISA sea level, kg/m^3)."""


@dataclass(frozen=True, slots=True)
class ComponentMassModel:
    payload_mass_kg: float
    payload_length_m: float
    payload_width_m: float
    payload_height_m: float
    canopy_mass_kg: float
    lines_mass_kg: float
    span_m: float
    chord_m: float
    rigging_length_m: float
    """Height of the canopy centre above the payload centre (m)."""
    enclosed_air_volume_m3: float = 0.0
    """Air volume held in the inflated canopy (m^3); its inertia joins ``I_t`` (module docstring)."""


@dataclass(frozen=True, slots=True)
class MassProperties:
    mass_kg: float
    inertia_kgm2: np.ndarray
    """About the system CoM, body frame (eq. 17)."""
    com_height_m: float
    """System CoM above the payload centre (m)."""
    r_bm_m: np.ndarray
    """System CoM to the apparent-mass (canopy) centre, body frame (m); z negative = above."""


def mass_properties(model: ComponentMassModel) -> MassProperties:
    """CoM, inertia about the CoM (parallel-axis theorem) and ``r_bm`` of the component model."""
    m_p, m_c, m_l = model.payload_mass_kg, model.canopy_mass_kg, model.lines_mass_kg
    h_c = model.rigging_length_m
    h_l = ROD_CENTRE_FRACTION * h_c
    mass = m_p + m_c + m_l
    com_h = (m_c * h_c + m_l * h_l) / mass
    ln, wd, ht = model.payload_length_m, model.payload_width_m, model.payload_height_m
    payload_own = m_p / BOX_INERTIA_DIVISOR * np.array([wd**2 + ht**2, ln**2 + ht**2, ln**2 + wd**2])
    canopy_own = m_c / BOX_INERTIA_DIVISOR * np.array([model.span_m**2, model.chord_m**2,
                                                       model.span_m**2 + model.chord_m**2])
    lines_own = m_l / BOX_INERTIA_DIVISOR * np.array([h_c**2, h_c**2, 0.0])
    # parallel axis: all components sit on the body z axis, offsets only in height
    offsets = ((m_p, -com_h), (m_c, h_c - com_h), (m_l, h_l - com_h))
    transfer = sum(m * dz**2 for m, dz in offsets)
    m_air = ENCLOSED_AIR_RHO_KGPM3 * model.enclosed_air_volume_m3
    air = m_air / BOX_INERTIA_DIVISOR * np.array([model.span_m**2, model.chord_m**2,
                                                   model.span_m**2 + model.chord_m**2])
    air_transfer = m_air * (h_c - com_h) ** 2
    diag = (payload_own + canopy_own + lines_own + np.array([transfer, transfer, 0.0])
            + air + np.array([air_transfer, air_transfer, 0.0]))
    return MassProperties(
        mass_kg=mass,
        inertia_kgm2=np.diag(diag),
        com_height_m=com_h,
        r_bm_m=np.array([0.0, 0.0, -(h_c - com_h)]),
    )


SPACE_RIDER_CLASS = ComponentMassModel(
    payload_mass_kg=2930.0,
    payload_length_m=4.6,
    payload_width_m=2.6,
    payload_height_m=1.6,
    canopy_mass_kg=50.0,
    lines_mass_kg=20.0,
    span_m=27.0,
    chord_m=10.0,
    rigging_length_m=19.0,
    enclosed_air_volume_m3=275.4,
)
"""The documented mass model behind ``space_rider_class.toml`` (see the file for sources)."""
