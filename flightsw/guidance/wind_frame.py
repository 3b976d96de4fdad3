"""Wind-fixed frame (thesis section 4.4.2, eqs. 199-201).

The wind drift over the remaining descent is

    dX_W = int_{t_i}^{t_f} W(t) dt = int_0^{h_0} W(h) dh / V_va          (200)

with the wind table ``W(h)`` (NED, m/s, velocity of the air over the ground; linear between rows,
constant outside) and a constant sink rate ``V_va`` (m/s). The air (wind-fixed) position is
``X_a = X + dX_W`` (201): a wind blowing along the vehicle's track moves the air start point
downwind. The landing point is fixed in both frames at touchdown, so the plan is made from
``X_a`` to the landing point in air coordinates, and the ground track is recovered as

    X(t) = X_a(t) - dX_W + D(t),   D(t) = int_{h(t)}^{h_0} W(h) dh / V_va,   h(t) = h_0 - V_va t.

Pure functions; heights in m above the landing point.
"""

from __future__ import annotations

import numpy as np

from .problem import WindTable


def _cumulative_integral(table: WindTable, heights_m: np.ndarray) -> np.ndarray:
    """``F(h) = int_0^h W(h') dh'`` (m^2/s) for each height, both components, shape (..., 2).

    Exact for the piecewise-linear table (trapezoid rule over the table's breakpoints)."""
    h = np.asarray(heights_m, dtype=float)
    alt = table.altitude_m
    top = float(max(np.max(h, initial=0.0), alt[-1], 0.0))
    if top == 0.0:
        return np.zeros(h.shape + (2,))
    # breakpoints 0, the table's altitudes inside (0, top), top: already sorted and distinct
    knots = np.concatenate([[0.0], alt[(alt > 0.0) & (alt < top)], [top]])
    wn = np.interp(knots, alt, table.north_mps)
    we = np.interp(knots, alt, table.east_mps)
    dk = np.diff(knots)
    cum_n = np.concatenate([[0.0], np.cumsum(0.5 * (wn[1:] + wn[:-1]) * dk)])
    cum_e = np.concatenate([[0.0], np.cumsum(0.5 * (we[1:] + we[:-1]) * dk)])
    # inside a knot interval the wind is linear, so the integral is quadratic: integrate exactly
    hc = np.minimum(np.maximum(h, 0.0), top)
    k = np.minimum(np.searchsorted(knots, hc, side="right") - 1, len(knots) - 2)
    dh = hc - knots[k]
    out = np.empty(h.shape + (2,))
    out[..., 0] = cum_n[k] + 0.5 * (wn[k] + np.interp(hc, alt, table.north_mps)) * dh
    out[..., 1] = cum_e[k] + 0.5 * (we[k] + np.interp(hc, alt, table.east_mps)) * dh
    return out


def drift_ne_m(table: WindTable, altitude_m: float, sink_rate_mps: float) -> np.ndarray:
    """Wind drift ``dX_W`` (north_m, east_m) over the whole remaining descent, eq. (200)."""
    if sink_rate_mps <= 0.0:
        raise ValueError("sink_rate_mps must be positive")
    return _cumulative_integral(table, np.array(float(altitude_m))) / sink_rate_mps


def air_position_ne_m(ground_ne_m, table: WindTable, altitude_m: float, sink_rate_mps: float) -> np.ndarray:
    """Air (wind-fixed) position ``X_a = X + dX_W``, eq. (201)."""
    return np.asarray(ground_ne_m, dtype=float) + drift_ne_m(table, altitude_m, sink_rate_mps)


def ground_track_ne_m(t_s, air_ne_m, table: WindTable, altitude_m: float, sink_rate_mps: float) -> np.ndarray:
    """Ground positions (..., 2) of air positions ``air_ne_m`` (..., 2) flown at times ``t_s`` (...).

    ``X(t) = X_a(t) - dX_W + D(t)`` with ``D(t)`` the drift accumulated since the start, which
    simplifies to ``X(t) = X_a(t) - F(h(t)) / V_va`` with ``F(h) = int_0^h W`` (the drift still
    to come)."""
    t = np.asarray(t_s, dtype=float)
    h = np.maximum(float(altitude_m) - sink_rate_mps * t, 0.0)
    return np.asarray(air_ne_m, dtype=float) - _cumulative_integral(table, h) / sink_rate_mps
