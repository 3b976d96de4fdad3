"""Wind truth: what the air really does in the simulated world (not what the ground uploads).

Frames: NED, m/s, the velocity of the air mass over the ground (a wind "from the north"
blowing south is ``north_mps < 0``). Altitude is metres above the landing point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WindProfile:
    """Piecewise-linear mean wind against altitude, held constant outside the table.

    ``altitude_m`` strictly increasing; ``north_mps``/``east_mps`` the horizontal wind at
    each altitude (NED, m/s). No vertical wind.
    """

    altitude_m: np.ndarray
    north_mps: np.ndarray
    east_mps: np.ndarray

    def __post_init__(self) -> None:
        alt = np.asarray(self.altitude_m, dtype=float)
        if alt.ndim != 1 or alt.size == 0:
            raise ValueError("wind profile needs at least one altitude")
        if np.any(np.diff(alt) <= 0.0):
            raise ValueError("wind profile altitudes must be strictly increasing")
        for name in ("altitude_m", "north_mps", "east_mps"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != alt.shape or not np.all(np.isfinite(arr)):
                raise ValueError(f"wind profile {name} must be finite and as long as altitude_m")
            object.__setattr__(self, name, arr)

    @classmethod
    def calm(cls) -> "WindProfile":
        return cls(np.array([0.0]), np.array([0.0]), np.array([0.0]))

    def wind_ned_mps(self, t_s: float, pos_ned_m: np.ndarray) -> np.ndarray:
        """Wind at a position (altitude = -down) and time; the profile is steady in time."""
        alt = -float(pos_ned_m[2])
        return np.array([
            np.interp(alt, self.altitude_m, self.north_mps),
            np.interp(alt, self.altitude_m, self.east_mps),
            0.0,
        ])
