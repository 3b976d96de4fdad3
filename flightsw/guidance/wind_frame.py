"""Wind-fixed frame (thesis section 4.4.2, eqs. 199-201) and the wind drift of the descent.

The wind drift over the remaining descent is

    dX_W = int_{t_i}^{t_f} W(t) dt = int_0^{h_0} W(h) dh / V_va          (200)

with the wind table ``W(h)`` (NED, m/s, velocity of the air over the ground; linear between rows,
constant outside; ``links.wind_table.WindTable``, the uplinked type itself) plus, onboard, the
knowledge error ``b`` (the estimated minus the tabled wind at the vehicle, height ``h_b``),
either held down to the ground (the thesis) or, with a correlation length ``L``
(``GncConfig.wind_bias_correlation_m``), fading below the vehicle as ``b exp(-(h_b - h) / L)``:
the expected error at ``h`` of a table whose error is a Gauss-Markov process in height, given
its value at ``h_b``; and the mean sink rate ``V_va = h_0 / T`` (m/s) over the fall time
``T``. :func:`drift_ne_m` is the one drift function: TERGUID's solver calls it with the sink of
its maneuver time, the simple approach and the Point-to-Target backup through
:func:`descent_drift_ne_m` with the time to the ground through the ISA atmosphere
(:func:`fall_time_s`: airspeed and sink scale with 1/sqrt(sigma), so the sea-level sink would
overestimate the time, and the drift, by 4.4 % from 1500 m above a landing point at 150 m,
where the sink is 8 % faster than at sea level).

The air (wind-fixed) position is ``X_a = X + dX_W`` (201): a wind blowing along the vehicle's
track moves the air start point downwind. The landing point is fixed in both frames at
touchdown, so the plan is made from ``X_a`` to the landing point in air coordinates, and the
ground track is recovered as

    X(t) = X_a(t) - dX_W + D(t),   D(t) = int_{h(t)}^{h_0} W(h) dh / V_va,   h(t) = h_0 - V_va t.

Pure functions; heights in m above the landing point.
"""

from __future__ import annotations

import math

import numpy as np

from links.atmosphere import density_ratio
from links.wind_table import WindTable

DESCENT_STEPS = 16
"""Layers of the time-to-ground integration over the remaining height (-)."""
NO_BIAS = (0.0, 0.0)


def fall_time_s(height_m: float, sink_mps: float, landing_alt_m: float = 0.0) -> float:
    """Time (s) to sink ``height_m`` down to a landing point ``landing_alt_m`` above mean sea
    level at the sea-level sink ``sink_mps``: ``int_0^h sqrt(sigma(h_LP + h')) dh' / sink``
    (the sink in still air scales with 1/sqrt(sigma), ISA), midpoint rule in DESCENT_STEPS layers."""
    if height_m <= 0.0:
        return 0.0
    dh = height_m / DESCENT_STEPS
    return sum(dh * math.sqrt(density_ratio(landing_alt_m + (i + 0.5) * dh)) / sink_mps
               for i in range(DESCENT_STEPS))


def descent_time_and_airspeed(height_m: float, airspeed_mps: float, sink_mps: float,
                              landing_alt_m: float = 0.0) -> tuple[float, float]:
    """Time to the ground (s) and mean true horizontal airspeed (m/s) over the descent from
    ``height_m`` (at least 1 m) at the sea-level ``airspeed_mps`` and ``sink_mps``: the air path
    ``h V / sink`` does not depend on density, the time (:func:`fall_time_s`) does."""
    h = max(height_m, 1.0)
    t_s = fall_time_s(h, sink_mps, landing_alt_m)
    path_m = h * airspeed_mps / sink_mps
    return t_s, path_m / t_s


def _integral(table: WindTable, heights_m, bias_ne_mps: tuple[float, float], bias_height_m: float = 0.0,
              bias_correlation_m: float = math.inf) -> np.ndarray:
    """``int_0^h (W + b rho) dh'`` (m^2/s), shape ``heights.shape + (2,)``, with
    ``rho(h') = exp(-(h_b - h') / L)`` the correlation of the knowledge error measured at
    ``bias_height_m`` (``h_b``) with the error at ``h'`` below it (``L = bias_correlation_m``;
    infinite: ``rho = 1``, the bias holds to the ground)."""
    out = table.integral_ne_m2_s_at(heights_m)
    if bias_ne_mps != NO_BIAS:
        h = np.maximum(np.asarray(heights_m, dtype=float), 0.0)
        if not math.isinf(bias_correlation_m):
            lc, hb = float(bias_correlation_m), float(bias_height_m)
            h = lc * (np.exp(-(hb - np.minimum(h, hb)) / lc) - math.exp(-hb / lc))
        out = out + h[..., None] * np.asarray(bias_ne_mps, dtype=float)
    return out


def drift_ne_m(table: WindTable, altitude_m: float, sink_rate_mps: float,
               bias_ne_mps: tuple[float, float] = NO_BIAS, bias_correlation_m: float = math.inf) -> np.ndarray:
    """Wind drift ``dX_W`` (north_m, east_m) over the whole remaining descent, eq. (200), at the
    mean sink ``sink_rate_mps`` with the knowledge error ``bias_ne_mps`` (m/s), measured at the
    vehicle, added: constant, or fading below the vehicle with ``bias_correlation_m`` (m)."""
    if sink_rate_mps <= 0.0:
        raise ValueError("sink_rate_mps must be positive")
    return _integral(table, np.array(float(altitude_m)), bias_ne_mps, altitude_m, bias_correlation_m) / sink_rate_mps


def descent_drift_ne_m(table: WindTable, height_m: float, sink_mps: float, landing_alt_m: float = 0.0,
                       bias_ne_mps: tuple[float, float] = NO_BIAS,
                       bias_correlation_m: float = math.inf) -> tuple[float, float]:
    """Drift (north_m, east_m) over the descent from ``height_m`` to the ground in straight flight:
    :func:`drift_ne_m` at the mean sink of :func:`fall_time_s` (sea-level sink ``sink_mps``, the
    landing point ``landing_alt_m`` above mean sea level); zero at or below the ground."""
    if height_m <= 0.0:
        return (0.0, 0.0)
    drift = drift_ne_m(table, height_m, height_m / fall_time_s(height_m, sink_mps, landing_alt_m), bias_ne_mps,
                       bias_correlation_m)
    return (float(drift[0]), float(drift[1]))


def air_position_ne_m(ground_ne_m, table: WindTable, altitude_m: float, sink_rate_mps: float,
                      bias_ne_mps: tuple[float, float] = NO_BIAS, bias_correlation_m: float = math.inf) -> np.ndarray:
    """Air (wind-fixed) position ``X_a = X + dX_W``, eq. (201)."""
    return np.asarray(ground_ne_m, dtype=float) + drift_ne_m(table, altitude_m, sink_rate_mps, bias_ne_mps,
                                                             bias_correlation_m)


def ground_track_ne_m(t_s, air_ne_m, table: WindTable, altitude_m: float, sink_rate_mps: float,
                      bias_ne_mps: tuple[float, float] = NO_BIAS, bias_correlation_m: float = math.inf) -> np.ndarray:
    """Ground positions (..., 2) of air positions ``air_ne_m`` (..., 2) flown at times ``t_s`` (...).

    ``X(t) = X_a(t) - dX_W + D(t)`` with ``D(t)`` the drift accumulated since the start, which
    simplifies to ``X(t) = X_a(t) - F(h(t)) / V_va`` with ``F(h) = int_0^h (W + b)`` (the drift
    still to come)."""
    t = np.asarray(t_s, dtype=float)
    h = np.maximum(float(altitude_m) - sink_rate_mps * t, 0.0)
    return np.asarray(air_ne_m, dtype=float) - _integral(table, h, bias_ne_mps, altitude_m, bias_correlation_m) / sink_rate_mps
