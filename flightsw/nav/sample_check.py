"""Input checks at the link boundary: every sensor sample is checked before a core sees it.

Pure (no I/O, no clock): the onboard process hands each decoded sample and the time of the
last frame to :class:`SampleCheck`; a refused sample never reaches PNAV, and the refusal is
counted by reason (:data:`links.messages.REFUSAL_REASONS`, reported in PARAFOIL_INTEGRITY).

Checks (each threshold a GncConfig parameter):
- every field finite; physical ranges (speed, altitude, accelerations, rates, pressure,
  radar range); a unit quaternion;
- sample times increase per sensor and are not ahead of the last frame time by more than
  ``sample_lead_max_s``: a sample from the future is refused, never adopted as the new time;
- a GPS fix is consistent with the last accepted one and the time between them;
- a radar height agrees with the GPS height above the landing point (so one wild radar
  sample cannot fake the ground; the submode manager also confirms every transition).

A sample stamped exactly like the last accepted one of its sensor is a re-send (lockstep):
:attr:`Verdict.REPEAT`, neither used nor refused.
"""

from __future__ import annotations

import math
from collections import Counter
from enum import Enum

from flightsw.config import GncConfig
from links.geodesy import geodetic_to_ned
from links.messages import GpsSample, ImuSample, LandingPoint, RadaltSample


class Verdict(Enum):
    ACCEPT = "accept"
    REPEAT = "repeat"
    REFUSE = "refuse"


def _finite(*values: float) -> bool:
    return all(map(math.isfinite, values))


class SampleCheck:
    """Per-sensor time order and the last accepted GPS fix, plus refusal counters."""

    def __init__(self, config: GncConfig) -> None:
        self.config = config
        self.refused: Counter[str] = Counter()
        self.last_refusal = ""
        self._last_t: dict[str, float] = {}
        self._gps: GpsSample | None = None
        self._gps_jumps = 0
        self._jump_candidate: GpsSample | None = None

    # ------------------------------------------------------------------ common

    def _refuse(self, sensor: str, reason: str) -> Verdict:
        self.refused[reason] += 1
        self.last_refusal = f"{sensor}: {reason}"
        return Verdict.REFUSE

    def _time(self, sensor: str, t_s: float, frame_t_s: float | None) -> str | None:
        """None if ``t_s`` is in order, else the refusal reason ('repeat' for a re-send)."""
        if not math.isfinite(t_s):
            return "non_finite"
        last = self._last_t.get(sensor)
        if last is not None and t_s == last:
            return "repeat"
        if last is not None and t_s < last:
            return "time_order"
        if frame_t_s is not None and t_s > frame_t_s + self.config.sample_lead_max_s:
            return "time_future"
        return None

    def _verdict(self, sensor: str, t_s: float, reason: str | None) -> Verdict:
        if reason == "repeat":
            return Verdict.REPEAT
        if reason is not None:
            return self._refuse(sensor, reason)
        self._last_t[sensor] = t_s
        return Verdict.ACCEPT

    # ------------------------------------------------------------------ sensors

    def _attitude_reason(self, quat_wxyz, omega_body_rad_s) -> str | None:
        if not _finite(*quat_wxyz, *omega_body_rad_s):
            return "non_finite"
        if max(abs(w) for w in omega_body_rad_s) > self.config.gyro_max_rad_s:
            return "out_of_range"
        if abs(math.sqrt(sum(q * q for q in quat_wxyz)) - 1.0) > self.config.quat_norm_tolerance:
            return "bad_quaternion"
        return None

    def attitude(self, quat_wxyz: tuple[float, ...], omega_body_rad_s: tuple[float, ...]) -> Verdict:
        """ATTITUDE_QUATERNION on arrival (it carries no sample time; HIL_SENSOR closes the batch):
        finite, rates in range, a unit quaternion. A refused one never replaces the last good one."""
        reason = self._attitude_reason(quat_wxyz, omega_body_rad_s)
        return self._refuse("attitude", reason) if reason is not None else Verdict.ACCEPT

    def imu(self, s: ImuSample, frame_t_s: float | None) -> Verdict:
        """HIL_SENSOR with its attitude: in time, finite, in range, unit quaternion."""
        c = self.config
        reason = self._time("imu", s.t_s, frame_t_s)
        if reason is None:
            if not _finite(*s.specific_force_body_mps2, s.pressure_hpa):
                reason = "non_finite"
            elif (math.hypot(*s.specific_force_body_mps2) > c.accel_max_mps2
                  or not 0.0 < s.pressure_hpa <= c.pressure_range_hpa):
                reason = "out_of_range"
            else:
                reason = self._attitude_reason(s.quat_wxyz, s.omega_body_rad_s)
        return self._verdict("imu", s.t_s, reason)

    def gps(self, s: GpsSample, frame_t_s: float | None) -> Verdict:
        """HIL_GPS: finite, in range, consistent with the last accepted fix and the time since."""
        c = self.config
        reason = self._time("gps", s.t_s, frame_t_s)
        if reason is None:
            if not _finite(s.lat_deg, s.lon_deg, s.alt_m, *s.v_ned_mps):
                reason = "non_finite"
            elif (not (-90.0 <= s.lat_deg <= 90.0 and -180.0 <= s.lon_deg <= 180.0)
                  or abs(s.alt_m) > c.altitude_range_m or math.hypot(*s.v_ned_mps) > c.gps_speed_max_mps):
                reason = "out_of_range"
            elif s.fix_type >= 3 and not self._consistent(s):
                reason = "gps_jump"
        verdict = self._verdict("gps", s.t_s, reason)
        if verdict is Verdict.ACCEPT and s.fix_type >= 3:
            self._gps, self._gps_jumps, self._jump_candidate = s, 0, None
        return verdict

    def _consistent(self, s: GpsSample) -> bool:
        """Within reach of the last good fix; after ``gps_jump_reanchor`` jumps in a row, two
        fixes consistent with each other re-anchor the check (the last good one was wrong)."""
        if self._gps is None or self._reachable(self._gps, s):
            return True
        self._gps_jumps += 1
        candidate, self._jump_candidate = self._jump_candidate, s
        return (self._gps_jumps > self.config.gps_jump_reanchor and candidate is not None
                and self._reachable(candidate, s))

    def _reachable(self, a: GpsSample, b: GpsSample) -> bool:
        """``b`` within reach of ``a``: no farther from where ``a``'s velocity carries it in the
        time between them than the tolerance plus ``gps_velocity_change_max_mps`` times that
        time (the velocity cannot change by more than that: a turn, a gust)."""
        c = self.config
        n, e, d = geodetic_to_ned(b.lat_deg, b.lon_deg, b.alt_m, a.lat_deg, a.lon_deg, a.alt_m)
        dt_s = b.t_s - a.t_s
        n, e, d = n - a.v_ned_mps[0] * dt_s, e - a.v_ned_mps[1] * dt_s, d - a.v_ned_mps[2] * dt_s
        return math.sqrt(n * n + e * e + d * d) <= c.gps_velocity_change_max_mps * abs(dt_s) + c.gps_jump_tolerance_m

    def radalt(self, s: RadaltSample, frame_t_s: float | None, landing_point: LandingPoint | None) -> Verdict:
        """PARAFOIL_RADALT: in time; a valid height finite, in range and near the GPS height."""
        c = self.config
        reason = self._time("radalt", s.t_s, frame_t_s)
        if reason is None and s.valid:
            if not _finite(s.height_agl_m):
                reason = "non_finite"
            elif not 0.0 <= s.height_agl_m <= c.radalt_range_max_m:
                reason = "out_of_range"
            elif landing_point is not None and self._gps is not None:
                g = self._gps
                gps_height_m = g.alt_m - landing_point.alt_m - g.v_ned_mps[2] * (s.t_s - g.t_s)
                tolerance_m = c.radalt_gps_tolerance_m + c.radalt_gps_tolerance_fraction * max(gps_height_m, 0.0)
                if abs(s.height_agl_m - gps_height_m) > tolerance_m:
                    reason = "radalt_inconsistent"
        return self._verdict("radalt", s.t_s, reason)
