"""Position and velocity: a strapdown Kalman filter on the IMU, corrected by GPS, baro and radar (PNAV).

States (landing-point NED frame, SI units), 14 of them:

    x = [p_ned (3), v_ned (3), b_accel_body (3), b_gps_ned (3), b_baro (1), b_radar (1)]

Propagation (every frame, with the IMU's specific force ``f`` and attitude ``R``, body to NED):
``a = R (f - b_accel) + g``, ``p += v dt + a dt^2 / 2``, ``v += a dt``; biases constant, the
barometric one a slow random walk. Measurements:

- GPS position ``p + b_gps`` and velocity ``v`` (5 Hz), fused at the fix's own time: the filter
  keeps the last ``NavParams.gps_max_delay_s`` of frames (inputs, measurements, states) and,
  when a fix arrives late, re-runs the frames since its time (the fix measured the past; the
  frames after it are re-propagated exactly, as they were first run);
- barometric height above the landing point ``-p_d + b_baro`` (ISA pressure altitude minus the
  landing point's altitude), every ``NavParams.height_divider``-th frame;
- radar height ``-p_d + b_radar`` when the radar altimeter is valid (flat ground at the landing
  point's altitude, the simulator's world; the bias stands for the sensor's and the terrain's
  offset), at the same rate.

The GPS bias is observable only in height (through the radar), so the horizontal position
covariance never drops below the GPS bias' prior: the covariance stays honest about what a
single GPS cannot know. Every update is gated (``NavParams.gate_sigma``); refusals are counted.
Linear in every state but the attitude, which comes from the IMU's own solution: a Kalman filter
with the IMU's rotation as a known input (a loosely coupled strapdown filter).

Pure: no clock, no I/O; numpy only (14 states: no filter library needed, the equations are a page).
The state is propagated every frame, the covariance every ``NavParams.cov_period_s`` (and before
each update) over the time since, with one reused transition matrix and cached process noise:
the filter runs 25 times a second in every campaign shot.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flightsw.nav.params import NavParams
from links.atmosphere import GRAVITY_MPS2

N_STATES = 14
P, V, BA, BG, BB, BR = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), 12, 13
_GRAVITY_NED = np.array([0.0, 0.0, GRAVITY_MPS2])
_H_GPS = np.zeros((6, N_STATES))
_H_GPS[0:3, P] = np.eye(3)
_H_GPS[0:3, BG] = np.eye(3)
_H_GPS[3:6, V] = np.eye(3)


@dataclass(slots=True)
class _Cov:
    """A covariance and the propagation it still owes: ``pending_s`` of flight at the attitude
    ``r_body_to_ned`` (the covariance is brought up to date every ``NavParams.cov_period_s`` and
    before every update, not every frame: the state is propagated every frame)."""

    p: np.ndarray
    pending_s: float = 0.0
    r_body_to_ned: np.ndarray | None = None


@dataclass(slots=True)
class _Frame:
    """One propagated frame in the history: its input, its scalar measurements, the state after them."""

    t_s: float
    f_body_mps2: np.ndarray
    r_body_to_ned: np.ndarray
    x: np.ndarray
    cov: _Cov
    scalars: list[tuple[int, float, float, float]] = field(default_factory=list)
    """(kind, z, variance, gate) of the frame's baro and radar updates: kind BB baro, BR radar
    (the index of the measurement's bias state)."""


class TranslationFilter:
    def __init__(self, params: NavParams) -> None:
        self.params = params
        self.x = np.zeros(N_STATES)
        self.cov = _Cov(np.zeros((N_STATES, N_STATES)))
        self.t_s: float | None = None
        self._history: list[_Frame] = []
        self.refused = {"gps": 0, "baro": 0, "radalt": 0, "gps_late": 0}
        """Updates refused by the innovation gate, and fixes older than the history."""
        self._f = np.eye(N_STATES)
        """The transition matrix, reused: only its attitude blocks change from step to step."""
        self._q: dict[float, np.ndarray] = {}
        """Process noise per covariance step (s)."""
        self._r_gps = np.diag([params.gps_pos_sigma_m**2] * 2 + [params.gps_alt_sigma_m**2]
                              + [params.gps_vel_sigma_mps**2] * 3)
        """Noise of a GPS fix (position, velocity): the same for every fix."""

    @property
    def started(self) -> bool:
        return self.t_s is not None

    @property
    def p(self) -> np.ndarray:
        """The covariance now (brought up to date)."""
        self.cov = self._flush(self.cov)
        return self.cov.p

    def start(self, t_s: float, pos_ned_m, v_ned_mps, baro_height_m: float) -> None:
        """Initialise at the first fix (position, velocity) and the barometric height above the
        landing point (its bias is then the difference to the GPS height)."""
        prm = self.params
        self.x = np.zeros(N_STATES)
        self.x[P] = pos_ned_m
        self.x[V] = v_ned_mps
        self.x[BB] = baro_height_m + float(pos_ned_m[2])
        var = ([prm.pos_init_sigma_m**2] * 3 + [prm.vel_init_sigma_mps**2] * 3 + [prm.accel_bias_sigma_mps2**2] * 3
               + [s**2 for s in prm.gps_bias_sigma_ned_m] + [prm.baro_bias_sigma_m**2, prm.radalt_bias_sigma_m**2])
        p = np.diag(var)
        # the position starts at the fix: its error and the GPS bias are one error, not two
        for i in range(3):
            p[i, 9 + i] = p[9 + i, i] = -0.9 * min(var[i], var[9 + i])
        self.cov = _Cov(p)
        self.t_s = t_s
        self._history = [_Frame(t_s, np.array([0.0, 0.0, -GRAVITY_MPS2]), np.eye(3), self.x, self.cov)]

    # -- propagation
    def _process_noise(self, dt: float) -> np.ndarray:
        key = round(dt, 6)
        q = self._q.get(key)
        if q is None:
            prm = self.params
            q = np.zeros((N_STATES, N_STATES))
            qa = prm.accel_noise_mps2**2
            idx = np.arange(3)
            q[idx, idx] = qa * dt**3 / 3.0
            q[idx, idx + 3] = q[idx + 3, idx] = qa * dt**2 / 2.0
            q[idx + 3, idx + 3] = qa * dt
            q[idx + 6, idx + 6] = prm.accel_bias_walk_mps2_s**2 * dt
            q[BB, BB] = prm.baro_bias_walk_m_s**2 * dt
            if len(self._q) > 16:  # irregular periods (a real-time run): keep the cache small
                self._q.clear()
            self._q[key] = q
        return q

    def _flush(self, cov: _Cov) -> _Cov:
        """``cov`` with its owed propagation done: ``F P F^T + Q`` over ``pending_s``."""
        dt = cov.pending_s
        if dt <= 0.0:
            return cov
        f, r_bn = self._f, cov.r_body_to_ned
        f[0, 3] = f[1, 4] = f[2, 5] = dt
        f[V, BA] = -r_bn * dt
        f[P, BA] = -0.5 * r_bn * dt * dt
        return _Cov(f @ cov.p @ f.T + self._process_noise(dt))

    def _propagate(self, x: np.ndarray, cov: _Cov, dt: float, f_body: np.ndarray,
                   r_bn: np.ndarray) -> tuple[np.ndarray, _Cov]:
        a = r_bn @ (f_body - x[BA]) + _GRAVITY_NED
        x = x.copy()
        x[P] += x[V] * dt + 0.5 * a * dt * dt
        x[V] += a * dt
        cov = _Cov(cov.p, cov.pending_s + dt, r_bn)
        if cov.pending_s >= self.params.cov_period_s - 1e-9:
            cov = self._flush(cov)
        return x, cov

    def predict(self, t_s: float, f_body_mps2, r_body_to_ned: np.ndarray) -> None:
        """Propagate to ``t_s`` with this frame's specific force (body, m/s^2) and attitude, and
        open the frame's history entry (its baro and radar updates follow)."""
        dt = max(0.0, t_s - self.t_s)
        f = np.asarray(f_body_mps2, dtype=float)
        self.x, self.cov = self._propagate(self.x, self.cov, dt, f, r_body_to_ned)
        self.t_s = t_s
        self._history.append(_Frame(t_s, f, r_body_to_ned, self.x, self.cov))
        horizon = self.params.gps_max_delay_s + 0.1
        while len(self._history) > 2 and self._history[1].t_s < t_s - horizon:
            self._history.pop(0)

    # -- updates
    def _scalar(self, x: np.ndarray, cov: _Cov, kind: int, z: float, var: float,
                gate: float) -> tuple[np.ndarray, _Cov, bool]:
        """Update with the height ``z = -p_d + b`` (m), ``b`` the bias state ``kind`` (BB or BR)."""
        cov = self._flush(cov)
        p = cov.p
        ph = p[:, kind] - p[:, 2]
        s = ph[kind] - ph[2] + var
        y = z - (x[kind] - x[2])
        if y * y > gate * gate * s:
            return x, cov, False
        k = ph / s
        return x + k * y, _Cov(p - np.outer(k, ph)), True

    def fuse_height(self, kind: int, z_m: float, var_m2: float) -> bool:
        """Baro (kind BB, height above the landing point from the pressure altitude) or radar
        (kind BR) height (m) at the current frame; False if the gate refused it."""
        gate = self.params.gate_sigma
        self.x, self.cov, ok = self._scalar(self.x, self.cov, kind, z_m, var_m2, gate)
        frame = self._history[-1]
        frame.x, frame.cov = self.x, self.cov
        if ok:
            frame.scalars.append((kind, z_m, var_m2, gate))
        else:
            self.refused["baro" if kind == BB else "radalt"] += 1
        return ok

    def _gps_update(self, x, cov: _Cov, pos, vel, t_shift_s: float) -> tuple[np.ndarray, _Cov, bool]:
        prm = self.params
        cov = self._flush(cov)
        p = cov.p
        z = np.concatenate([np.asarray(pos, float) - np.asarray(vel, float) * t_shift_s, vel])
        r = self._r_gps
        y = z - _H_GPS @ x
        s = _H_GPS @ p @ _H_GPS.T + r
        s_inv = np.linalg.inv(s)
        if float(y @ s_inv @ y) > prm.gate_sigma**2 * 6:
            return x, cov, False
        k = p @ _H_GPS.T @ s_inv
        i_kh = np.eye(N_STATES) - k @ _H_GPS
        p = i_kh @ p @ i_kh.T + k @ r @ k.T
        return x + k @ y, _Cov(0.5 * (p + p.T)), True

    def fuse_gps(self, t_meas_s: float, pos_ned_m, v_ned_mps) -> bool:
        """A GPS fix measured at ``t_meas_s`` (at or before the current frame): fused at the frame
        of its time, and the frames since re-run. False if too old or refused by the gate."""
        hist = self._history
        j = len(hist) - 1
        while j > 0 and hist[j].t_s > t_meas_s + 1e-6:
            j -= 1
        if hist[j].t_s > t_meas_s + 1e-6 or t_meas_s < self.t_s - self.params.gps_max_delay_s - 1e-6:
            self.refused["gps_late"] += 1
            return False
        frame = hist[j]
        x, cov, ok = self._gps_update(frame.x, frame.cov, pos_ned_m, v_ned_mps, t_meas_s - frame.t_s)
        if not ok:
            self.refused["gps"] += 1
            return False
        frame.x, frame.cov = x, cov
        for before, after in zip(hist[j:], hist[j + 1:]):
            x, cov = self._propagate(before.x, before.cov, after.t_s - before.t_s, after.f_body_mps2,
                                     after.r_body_to_ned)
            for kind, z, var, gate in after.scalars:
                x, cov, _ = self._scalar(x, cov, kind, z, var, gate)
            after.x, after.cov = x, cov
        self.x, self.cov = x, cov
        return True

    # -- outputs
    def position_ned_m(self, t_s: float) -> np.ndarray:
        """Position extrapolated to ``t_s`` with the estimated velocity (m)."""
        return self.x[P] + self.x[V] * (t_s - self.t_s)

    def sigmas(self) -> tuple[np.ndarray, np.ndarray]:
        """1-sigma of the position and velocity, NED (m, m/s), of the last covariance step (at
        most ``NavParams.cov_period_s`` old)."""
        d = np.sqrt(np.maximum(np.diag(self.cov.p), 0.0))
        return d[P], d[V]
