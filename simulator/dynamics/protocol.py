"""The vehicle-model plug-in protocol: every dynamics model (3DOF, 4DOF, 6DOF) implements it.

Frames: positions and velocities in the local NED frame with origin at the landing point
(metres, m/s); body rates in the body frame (rad/s); Euler angles roll, pitch, yaw (rad,
3-2-1 sequence). Wind and air density are held constant over one ``step`` call (one
25 Hz lockstep frame); models integrate internally with fixed substeps.

A contract test (tests/test_vehicle_contract.py) runs every registered model through the
same checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from links.deflection import SymAsym

GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True, slots=True)
class StartState:
    """Where a flight starts: position (NED, m, origin at the landing point) and air heading."""

    pos_ned_m: tuple[float, float, float]
    heading_rad: float
    delta_s: float = 0.0
    """Symmetric deflection the vehicle is trimmed for at the start, in [0, 1]."""


@dataclass(frozen=True, slots=True)
class VehicleTruth:
    """The true kinematic state a model exposes to sensors, touchdown logic and telemetry."""

    pos_ned_m: np.ndarray
    v_ned_mps: np.ndarray
    """Ground velocity, NED, m/s."""
    euler_rad: np.ndarray
    """Roll, pitch, yaw (rad)."""
    omega_body_rad_s: np.ndarray
    """Body angular rate p, q, r (rad/s)."""
    specific_force_body_mps2: np.ndarray
    """What an accelerometer at the centre of mass reads (body frame, m/s^2); 1 g up is (0, 0, -g)."""
    airspeed_mps: float


@runtime_checkable
class VehicleModel(Protocol):
    """A parafoil-payload dynamics model the simulator can fly."""

    name: str

    def initial_state(self, start: StartState, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> np.ndarray:
        """State vector at the start, trimmed for ``start.delta_s`` and straight flight."""
        ...

    def step(self, x: np.ndarray, dt_s: float, command: SymAsym, wind_ned_mps: np.ndarray,
             rho_kgpm3: float) -> np.ndarray:
        """Advance the state by ``dt_s`` seconds with the deflection held (new array)."""
        ...

    def truth(self, x: np.ndarray, command: SymAsym, wind_ned_mps: np.ndarray, rho_kgpm3: float) -> VehicleTruth:
        """The kinematic truth of state ``x``."""
        ...

