"""Typed output of the terminal guidance generator: the plan.

A :class:`Plan` holds the path sampled at the control rate (25 Hz by default) in the wind-fixed
frame (``north_wf_m``, ``east_wf_m``, what is flown in air coordinates) and in the ground frame
(``north_m``, ``east_m``, NED with origin at the landing point), the air heading sequence
(HDG, rad from north) and air heading-rate sequence (HDR, rad/s, positive right) for the tracker,
the class, the parameters of the chosen member, the solve time and flags.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

#: Plan status values (section 4.4 classes, plus the Point-to-Target backup of 6.1.2).
STATUSES = ("optimal", "suboptimal", "unacceptable", "backup")


@dataclass(frozen=True, eq=False)
class Plan:
    """Result of :func:`flightsw.guidance.solver.solve`.

    Arrays share the time base ``t_s`` (s from the start of the plan, step 1/control_rate_hz,
    the last sample at ``path_time_s``). ``hdr_rad_s[k]`` is the finite-difference rate (189) over
    ``[t_s[k], t_s[k+1]]`` (the last value repeated). ``method`` is ``"spo"``, ``"tpo"``,
    ``"dubins"`` (the curvature-bounded fallback beyond the thesis) or ``"point_to_target"``.
    ``params`` holds the chosen member's parameters (``tau_f_s``, ``psidot_f_deg_s`` for the
    family; ``radius_m``, ``word`` for the fallback).
    """

    status: str
    method: str
    maneuver_time_s: float
    path_time_s: float
    time_ratio: float
    max_hdr_deg_s: float
    t_s: np.ndarray
    north_wf_m: np.ndarray
    east_wf_m: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    hdg_rad: np.ndarray
    hdr_rad_s: np.ndarray
    drift_ne_m: tuple[float, float]
    params: dict[str, Any]
    cost: float
    solve_ms: float
    fallback_used: bool = False
    mode: str = "auto"
    flags: dict[str, Any] = field(default_factory=dict)
    node_t_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    node_north_wf_m: np.ndarray = field(default_factory=lambda: np.empty(0))
    node_east_wf_m: np.ndarray = field(default_factory=lambda: np.empty(0))
    node_hdg_rad: np.ndarray = field(default_factory=lambda: np.empty(0))
    node_hdr_rad_s: np.ndarray = field(default_factory=lambda: np.empty(0))

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown plan status {self.status!r}")
        for name in ("t_s", "north_wf_m", "east_wf_m", "north_m", "east_m", "hdg_rad", "hdr_rad_s",
                     "node_t_s", "node_north_wf_m", "node_east_wf_m", "node_hdg_rad", "node_hdr_rad_s"):
            arr = np.asarray(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @cached_property
    def airspeed_mps(self) -> float:
        """The plan's mean horizontal airspeed (m/s): its air path (the wind-fixed samples' length)
        over its time; 0 for a plan of no length."""
        if self.path_time_s <= 0.0 or self.t_s.size < 2:
            return 0.0
        return float(np.hypot(np.diff(self.north_wf_m), np.diff(self.east_wf_m)).sum()) / self.path_time_s

    def position_wf_at(self, t_s) -> np.ndarray:
        """Wind-fixed position (north_m, east_m) at plan times ``t_s`` (clipped to the plan)."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.path_time_s)
        return np.stack([np.interp(t, self.t_s, self.north_wf_m), np.interp(t, self.t_s, self.east_wf_m)], -1)

    def path_samples(self, step_s: float = 1.0, frame: str = "wf") -> np.ndarray:
        """Rows ``[t_s, north_m, east_m]`` every ``step_s`` (or finer), from start to end inclusive."""
        if step_s <= 0.0:
            raise ValueError("step_s must be positive")
        count = max(int(np.ceil(self.path_time_s / step_s - 1e-9)), 1)
        t = np.linspace(0.0, self.path_time_s, count + 1)
        if frame == "wf":
            n, e = self.north_wf_m, self.east_wf_m
        elif frame == "ground":
            n, e = self.north_m, self.east_m
        else:
            raise ValueError("frame must be 'wf' or 'ground'")
        return np.stack([t, np.interp(t, self.t_s, n), np.interp(t, self.t_s, e)], -1)


def time_base(duration_s: float, rate_hz: float, max_samples: int = 100_000) -> np.ndarray:
    """Sample times of a plan (s): 0, 1/rate, ..., ``duration_s`` (the last step shorter); the
    step grows beyond 1/rate only when more than ``max_samples`` samples would be needed
    (absurdly long backup lines)."""
    step = max(1.0 / rate_hz, duration_s / max_samples)
    count = max(int(np.ceil(duration_s / step - 1e-9)), 1)
    t = np.arange(count + 1, dtype=float) * step
    t[-1] = duration_s
    return t
