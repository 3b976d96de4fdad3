"""Wind and air data without an air-data sensor: two small linear Kalman filters (PNAV).

The vehicle has no pitot and no vane. What it measures is its ground velocity (GPS) and its
heading and yaw rate (IMU). The ground velocity is the wind plus the air velocity; the air
velocity, seen in the heading frame, is almost constant in straight flight and leans with the
sideslip in a turn. In sea-level-equivalent terms (true air velocity times ``sqrt(sigma)``, ISA
density ratio, so that one number holds from 1500 m to the ground):

    v_ne = w_ne + R(psi) [a_x, a_y + c r] / sqrt(sigma)                         (horizontal)
    v_d sqrt(sigma) = s_0 + k |r|                                               (vertical)

with ``w_ne`` the wind at the vehicle, ``a_x`` and ``a_y`` the forward and lateral air velocity
in straight flight, ``c`` the lateral air velocity per yaw rate (the sideslip of a turn, about
1.5 deg per deg/s on the Space-Rider-class canopy), ``s_0`` the still-air sink and ``k`` the
extra sink per yaw rate (thesis eq. 50's K_psidot). Both models are linear in their states once
the heading ``psi`` and the rate ``r`` are read from the IMU, so the filters are linear: the
horizontal one has the states ``[w_n, w_e, a_x, a_y, c]``, the vertical one ``[s_0, k]``.
Wind and airspeed separate as the heading changes (one straight leg cannot tell a headwind
from a slow canopy; a turn can), which every TERGUID plan's turns provide.

Between fixes the wind is a random walk about its last estimate. It does not follow the
uplinked table's shape as the vehicle descends: on the tuning shots (windy, seed 1, shots 0-5,
flown and captured offline) following the shape raised the mean error against the 20 s mean
truth wind from 0.9 to 1.3 m/s, since the table's shape is as wrong as its level (the
campaigns' knowledge error decorrelates over 500 m). Guidance applies the table's shape below
the vehicle and the estimate's level: the wind at height ``h`` is
``W_table(h) + (w_est - W_table(h_vehicle))`` (flightsw/guidance/interface.py,
``wind_bias_ne_mps``). The prior is the table's wind at the first fix, with
``NavParams.table_wind_sigma_mps``: the estimate starts as the table and moves as far from it
as the measurements say.

The GPS velocity noise of the model (``NavParams.air_velocity_noise_mps``, 2.5 m/s at 5 Hz) is
far above the receiver's 0.05 m/s: gusts are correlated over tens of seconds, and a filter that
took each fix as independent would split one gust into a spurious wind and airspeed error on a
straight leg whose heading wanders by a few degrees (seen on those shots: the airspeed drifted
4 m/s low in 90 s of moderate turbulence). With it the final airspeed is within 0.5 m/s on
the six shots (true 15.1 to 17.9 m/s).

Pure: numbers in, numbers out; the caller (flightsw/nav/estimator.py) supplies the density
ratio and the heights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsw.nav.params import NavParams


@dataclass(frozen=True, slots=True)
class AirData:
    """The air-data estimate at one instant (sea level: sea-level-equivalent, ``sqrt(sigma)`` times the true value)."""

    wind_ne_mps: tuple[float, float]
    """Horizontal wind at the vehicle, towards north/east (m/s)."""
    wind_sigma_ne_mps: tuple[float, float]
    """1-sigma of ``wind_ne_mps`` (m/s)."""
    airspeed_sl_mps: float
    """Sea-level horizontal airspeed in straight flight, ``hypot(a_x, a_y)`` (m/s)."""
    airspeed_sigma_mps: float
    sink_sl_mps: float
    """Sea-level still-air sink in straight flight, ``s_0`` (m/s, positive down)."""
    sink_sigma_mps: float
    turn_sink_m: float
    """Extra sea-level sink per yaw rate, ``k`` (m/s per rad/s)."""
    air_heading_offset_rad: float
    """Air heading minus yaw in straight flight: ``atan2(a_y, a_x)`` (rad)."""


def _joseph(x: np.ndarray, p: np.ndarray, h: np.ndarray, r: np.ndarray, z: np.ndarray,
            gate_sigma: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """Kalman update of ``(x, p)`` with ``z = H x + v``, ``v ~ N(0, R)`` (Joseph form, symmetric);
    the update is refused (False) when the innovation's normalised square exceeds the gate."""
    y = z - h @ x
    ph_t = p @ h.T
    s = h @ ph_t + r
    if len(y) == 1:
        s_inv = np.array([[1.0 / s[0, 0]]])
    else:  # 2 x 2, in closed form
        det = s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
        s_inv = np.array([[s[1, 1], -s[0, 1]], [-s[1, 0], s[0, 0]]]) / det
    if float(y @ s_inv @ y) > gate_sigma**2 * len(y):
        return x, p, False
    k = ph_t @ s_inv
    i_kh = np.eye(len(x)) - k @ h
    p = i_kh @ p @ i_kh.T + k @ r @ k.T
    return x + k @ y, 0.5 * (p + p.T), True


class SinkFilter:
    """The vertical air-data filter ``[s_0, k]``: ``v_d sqrt(sigma) = s_0 + k |r|`` (module
    docstring), the still-air sea-level sink ``s_0`` (m/s, positive down) and the extra sink per
    yaw rate ``k`` (m/s per rad/s, thesis eq. 50's K_psidot). Shared by the navigation filter
    (inside :class:`AirDataFilter`) and the pass-through navigation, which has no other
    air-data state. ``sink_sl_mps`` and ``turn_sink_m`` are the priors."""

    def __init__(self, params: NavParams, sink_sl_mps: float, turn_sink_m: float) -> None:
        self.params = params
        self._prior = (sink_sl_mps, turn_sink_m)
        self.x = np.zeros(2)
        self.p = np.zeros((2, 2))
        self._rough_m2_s2 = params.sink_rough_prior_mps**2

    def start(self) -> None:
        """Back to the priors."""
        prm, (s0, k0) = self.params, self._prior
        self.x = np.array([s0, k0])
        self.p = np.diag([prm.sink_sigma_mps**2, prm.turn_sink_sigma_m**2])
        self._rough_m2_s2 = prm.sink_rough_prior_mps**2

    def predict(self, dt_s: float) -> None:
        """The sink walks for ``dt_s`` seconds (``NavParams.sink_walk_mps_s``)."""
        self.p[0, 0] += self.params.sink_walk_mps_s**2 * dt_s

    def update(self, v_down_mps: float, yaw_rate_rad_s: float, sqrt_sigma: float) -> bool:
        """Fuse one GPS vertical ground velocity (m/s, positive down; still air assumed
        vertically) at the body yaw rate ``yaw_rate_rad_s`` and the density ratio's root
        ``sqrt_sigma``; False if the gate refused it or a value is not finite."""
        if not (math.isfinite(v_down_mps) and math.isfinite(yaw_rate_rad_s) and math.isfinite(sqrt_sigma)):
            return False
        h = np.array([[1.0, abs(yaw_rate_rad_s)]])
        residual = v_down_mps * sqrt_sigma - float(h[0] @ self.x)
        self._rough_m2_s2 += self.params.sink_rough_weight * (residual * residual - self._rough_m2_s2)
        self.x, self.p, ok = _joseph(self.x, self.p, h, np.array([[self.params.sink_noise_mps**2]]),
                                     np.array([v_down_mps * sqrt_sigma]), self.params.gate_sigma)
        return ok

    @property
    def sink_sl_mps(self) -> float:
        """Sea-level still-air sink in straight flight, ``s_0`` (m/s, positive down)."""
        return float(self.x[0])

    @property
    def rough_mps(self) -> float:
        """RMS of the vertical velocity's residual about the model over the last fixes (m/s,
        ``NavParams.sink_rough_weight``): vertical gusts, and the receiver's noise."""
        return math.sqrt(self._rough_m2_s2)


class AirDataFilter:
    """Horizontal ``[w_n, w_e, a_x, a_y, c]`` and vertical ``[s_0, k]`` linear Kalman filters.

    ``airspeed_sl_mps``, ``sink_sl_mps`` and ``turn_sink_m`` are the priors (GncConfig's
    planning airspeed, sink and ``sink_per_hdr_m``)."""

    def __init__(self, params: NavParams, airspeed_sl_mps: float, sink_sl_mps: float, turn_sink_m: float) -> None:
        self.params = params
        self._airspeed_prior_sl_mps = airspeed_sl_mps
        self.x_h = np.zeros(5)
        self.p_h = np.zeros((5, 5))
        self.sink = SinkFilter(params, sink_sl_mps, turn_sink_m)
        self._t_s: float | None = None
        self.refused = 0
        """Velocity updates refused by the gate (a fix far from the model)."""
        self._estimate: AirData | None = None

    @property
    def started(self) -> bool:
        return self._t_s is not None

    def start(self, t_s: float, table_wind_ne_mps: tuple[float, float]) -> None:
        """Initialise at the table's wind and the prior air data (the first fix)."""
        prm, v0 = self.params, self._airspeed_prior_sl_mps
        self.x_h = np.array([table_wind_ne_mps[0], table_wind_ne_mps[1], v0, 0.0, prm.sideslip_per_rate_mps])
        self.p_h = np.diag([prm.table_wind_sigma_mps**2] * 2 + [prm.air_velocity_sigma_mps**2] * 2
                           + [prm.sideslip_per_rate_sigma_mps**2])
        self.sink.start()
        self._t_s, self._estimate = t_s, None

    def predict(self, t_s: float, hold_air_data: bool = False) -> None:
        """Advance to ``t_s``: the wind and, slower, the air data walk (the air data held if
        ``hold_air_data``: the flare's brakes are not the glide's air data)."""
        prm = self.params
        dt = max(0.0, t_s - self._t_s)
        self._t_s = t_s
        q_w = prm.wind_walk_mps_s**2 * dt
        self.p_h[0, 0] += q_w
        self.p_h[1, 1] += q_w
        if not hold_air_data:
            q_a = prm.air_velocity_walk_mps_s**2 * dt
            self.p_h[2, 2] += q_a
            self.p_h[3, 3] += q_a
            self.sink.predict(dt)

    def update_ground_velocity(self, v_ne_mps: tuple[float, float], yaw_rad: float, yaw_rate_rad_s: float,
                               sqrt_sigma: float) -> bool:
        """Fuse one GPS horizontal ground velocity (m/s) with the heading and yaw rate of its time
        and the density ratio's root at the vehicle; False if the gate refused it."""
        prm = self.params
        c, s = math.cos(yaw_rad) / sqrt_sigma, math.sin(yaw_rad) / sqrt_sigma
        r = yaw_rate_rad_s
        h = np.array([[1.0, 0.0, c, -s, -s * r],
                      [0.0, 1.0, s, c, c * r]])
        noise = prm.air_velocity_noise_mps**2 + (prm.air_velocity_noise_per_rate * r) ** 2
        self.x_h, self.p_h, ok = _joseph(self.x_h, self.p_h, h, np.eye(2) * noise, np.asarray(v_ne_mps, float),
                                         prm.gate_sigma)
        self.refused += not ok
        self._estimate = None
        return ok

    def update_sink(self, v_down_mps: float, yaw_rate_rad_s: float, sqrt_sigma: float) -> bool:
        """Fuse one GPS vertical ground velocity (m/s, positive down; still air assumed vertically)."""
        ok = self.sink.update(v_down_mps, yaw_rate_rad_s, sqrt_sigma)
        self._estimate = None
        return ok

    def estimate(self) -> AirData:
        """The estimate after the last update (the wind's sigma grows by the walk until the next
        fix, 0.2 s later; not worth a square root per frame). Its ``air_heading_offset_rad`` is
        that of straight flight; :meth:`air_heading_offset_rad` gives it in a turn."""
        if self._estimate is None:
            x, p = self.x_h, self.p_h
            a_x, a_y = float(x[2]), float(x[3])
            v = math.hypot(a_x, a_y)
            # 1-sigma of hypot(a_x, a_y) by its gradient
            g = np.array([a_x, a_y]) / v if v > 0.0 else np.array([1.0, 0.0])
            v_sigma = math.sqrt(max(float(g @ p[2:4, 2:4] @ g), 0.0))
            self._estimate = AirData((float(x[0]), float(x[1])), (math.sqrt(p[0, 0]), math.sqrt(p[1, 1])), v, v_sigma,
                                     self.sink.sink_sl_mps, math.sqrt(self.sink.p[0, 0]), float(self.sink.x[1]),
                                     math.atan2(a_y, a_x))
        return self._estimate

    def air_heading_offset_rad(self, yaw_rate_rad_s: float) -> float:
        """Air heading minus yaw at the body yaw rate ``yaw_rate_rad_s``: ``atan2(a_y + c r, a_x)`` (rad)."""
        x = self.x_h
        return math.atan2(x[3] + x[4] * yaw_rate_rad_s, x[2])
