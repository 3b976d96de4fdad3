"""Backup Point-to-Target and the feasibility pre-check (thesis section 6.1.2, eqs. 225-227).

In the wind-fixed frame (positions m, airspeed m/s):

* ``T_vertical = d_vertical / V_va`` is the remaining descent time, i.e. the maneuver time T_m;
* ``T_horizontal = d_horizontal / V_ha`` is the time to fly straight to the landing point.

A physical solution needs ``T_vertical >= T_horizontal`` (227), necessary but not sufficient;
the guidance plans only when ``T_vertical >= T_horizontal + margin``. Otherwise the backup is a
straight line from the current air position to the landing point (Point to Target), ignoring
the current and the final heading.
"""

from __future__ import annotations

import numpy as np

from .plan import time_base


def precheck(start_ne_m, target_ne_m, airspeed_mps: float, maneuver_time_s: float,
             margin_s: float, tr_max: float = 0.0) -> tuple[bool, float, float]:
    """Feasibility pre-check (227) with margin. Returns ``(ok, T_vertical_s, T_horizontal_s)``.

    ``ok`` is ``T_vertical >= (1 - tr_max) T_horizontal + margin_s``: a plan whose time is within
    the TR tolerance of T_m (eq. 192) is acceptable, so a straight-in approach of exactly
    ``V T_m`` passes; a positive ``margin_s`` asks for spare time before planning."""
    d = float(np.hypot(*(np.asarray(target_ne_m, float) - np.asarray(start_ne_m, float))))
    t_horizontal = d / float(airspeed_mps)
    t_vertical = float(maneuver_time_s)
    return t_vertical >= (1.0 - tr_max) * t_horizontal + margin_s, t_vertical, t_horizontal


def point_to_target(start_ne_m, target_ne_m, heading_i_rad: float, airspeed_mps: float, rate_hz: float,
                    max_samples: int = 100_000):
    """Straight path from the start to the target at the airspeed, sampled at ``rate_hz`` (more
    coarsely only if that would take more than ``max_samples`` samples).

    Returns ``(t_s, north_m, east_m, heading_rad, path_time_s)``; the heading is the bearing to
    the target (the current heading if the start is on the target).
    """
    p0 = np.asarray(start_ne_m, dtype=float)
    pf = np.asarray(target_ne_m, dtype=float)
    d = float(np.hypot(*(pf - p0)))
    bearing = float(np.arctan2(pf[1] - p0[1], pf[0] - p0[0])) if d > 0.0 else float(heading_i_rad)
    path_time = d / float(airspeed_mps)
    t = time_base(path_time, rate_hz, max_samples)
    frac = t / path_time if path_time > 0.0 else np.zeros_like(t)
    north = p0[0] + frac * (pf[0] - p0[0])
    east = p0[1] + frac * (pf[1] - p0[1])
    return t, north, east, np.full_like(t, bearing), path_time
