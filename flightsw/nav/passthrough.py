"""PNAV, pass-through version: GPS position/velocity, IMU attitude, radar height.

Position comes from the last GPS fix (5 Hz), converted to the landing-point NED frame and
propagated with the GPS velocity to the frame time; attitude and rates from the IMU;
height above ground from the radar altimeter when it is valid (0-1500 m), otherwise from
GPS altitude above the landing point. There is no air-data sensor: the air velocity comes
from the IMU yaw and the trim airspeed at the local density, and the wind estimate is the
GPS ground velocity minus it, low-pass filtered, starting at the uplinked table's wind
(:class:`PassThroughNav`). The still-air sink is estimated from the GPS vertical velocity by the
navigation filter's own vertical air-data filter (flightsw/nav/air_data.py ``SinkFilter``): the
dispersed canopies sink 4.0 to 5.6 m/s against the configured 4.37, and the time to the ground
every TERGUID plan is built on is the height over the sink.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsw.config import GncConfig
from flightsw.nav.air_data import SinkFilter
from flightsw.nav.params import NavParams
from links.atmosphere import density_ratio
from links.geodesy import geodetic_to_ned
from links.messages import INVALID, GpsSample, ImuSample, LandingPoint, NavState, RadaltSample
from links.wind_table import WindTable


WIND_TIME_CONSTANT_S = 20.0
"""Low-pass time constant of the wind estimate (s)."""
WIND_MAX_RATE_DEG_S = 3.0
"""The wind estimate is held while the yaw rate exceeds this (deg/s)."""


@dataclass(slots=True)  # a per-frame input record: not frozen (a frozen one costs ~6x to build, 25 times a second)
class NavInput:
    t_s: float
    gps: GpsSample | None
    imu: ImuSample | None
    radalt: RadaltSample | None
    landing_point: LandingPoint | None
    wind_table: WindTable
    delta_s: float = 0.0
    """The symmetric deflection commanded on the frame before (fraction of stroke)."""


def quat_to_euler(q_wxyz: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """Body-to-NED quaternion (w, x, y, z) to roll, pitch, yaw (rad), 3-2-1 sequence."""
    w, x, y, z = q_wxyz
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


class PassThroughNav:
    """Pass-through navigation with a wind estimator (the one state it keeps).

    There is no air-data sensor, so the air velocity is estimated from the IMU yaw (no
    sideslip, eq. 44) and the trim airspeed scaled to the local density (ISA): V = V0 / sqrt(sigma).
    The wind estimate is the GPS ground velocity minus that air velocity, low-pass filtered
    with ``WIND_TIME_CONSTANT_S`` and frozen in turns faster than ``WIND_MAX_RATE_DEG_S``
    (the sideslip of a turn would bias it). It starts at the uplinked table's wind.

    The sea-level still-air sink is the :class:`SinkFilter` on each new GPS fix's vertical
    velocity, at the frame's yaw rate, from the configured ``sink_mps`` as prior; held below
    ``NavParams.air_data_min_height_m`` (the flare's brakes). The airspeed is not estimated
    (``airspeed_sl_mps`` NaN): on a straight leg it cannot be told from the wind.
    """

    def __init__(self, config: GncConfig, params: NavParams | None = None) -> None:
        self.config = config
        self.params = params if params is not None else NavParams()
        self._wind: tuple[float, float] | None = None
        self._t_s: float | None = None
        self._fix: tuple[GpsSample, LandingPoint, tuple[float, float, float]] | None = None
        """The last fix converted to NED (a fix comes at 5 Hz, frames at 25 Hz)."""
        self._sink = SinkFilter(self.params, config.sink_mps, config.sink_per_hdr_m)
        self._sink_t_s: float | None = None
        """Time of the last fix the sink filter took (s); None: not started."""

    def _fix_ned_m(self, gps: GpsSample, lp: LandingPoint) -> tuple[float, float, float]:
        if self._fix is None or self._fix[0] is not gps or self._fix[1] is not lp:
            self._fix = (gps, lp, geodetic_to_ned(gps.lat_deg, gps.lon_deg, gps.alt_m, lp.lat_deg, lp.lon_deg,
                                                  lp.alt_m))
        return self._fix[2]

    def reset(self) -> None:
        """Forget the wind and sink estimates (after a fault): they restart from the uplinked
        table and the configured sink."""
        self._wind, self._t_s, self._fix = None, None, None
        self._sink_t_s = None

    def update(self, inp: NavInput) -> NavState:
        if inp.gps is None or inp.gps.fix_type < 3 or inp.imu is None or inp.landing_point is None:
            return INVALID
        lp = inp.landing_point
        n, e, d = self._fix_ned_m(inp.gps, lp)
        age_s = max(0.0, inp.t_s - inp.gps.t_s)
        vn, ve, vd = inp.gps.v_ned_mps
        pos = (n + vn * age_s, e + ve * age_s, d + vd * age_s)
        if inp.radalt is not None and inp.radalt.valid:
            height, source = inp.radalt.height_agl_m, "radalt"
        else:
            height, source = -pos[2], "gps"
        euler = quat_to_euler(inp.imu.quat_wxyz)
        table_wind = inp.wind_table.wind_ne_mps(height)
        yaw_rate = inp.imu.omega_body_rad_s[2]
        wind = self._estimate_wind(inp.t_s, (vn, ve), euler[2], yaw_rate, lp.alt_m + height, table_wind, inp.delta_s)
        sink = self._estimate_sink(inp.gps, yaw_rate, height, lp.alt_m)
        return NavState(inp.t_s, True, pos, (vn, ve, vd), euler, inp.imu.omega_body_rad_s, height, source,
                        wind, euler[2], table_wind, sink_sl_mps=sink, sink_rough_mps=self._sink.rough_mps)

    def _estimate_sink(self, gps: GpsSample, yaw_rate_rad_s: float, height_m: float, landing_alt_m: float) -> float:
        """The sea-level still-air sink after this frame (m/s): a new fix's vertical velocity
        fused above ``air_data_min_height_m``, the walk since the last one; held below it."""
        f = self._sink
        if self._sink_t_s is None:
            f.start()
            self._sink_t_s, new_fix = gps.t_s, True
        else:
            new_fix = gps.t_s > self._sink_t_s
        if new_fix and height_m >= self.params.air_data_min_height_m:
            f.predict(gps.t_s - self._sink_t_s)
            self._sink_t_s = gps.t_s
            f.update(gps.v_ned_mps[2], yaw_rate_rad_s, math.sqrt(density_ratio(landing_alt_m + height_m)))
        return f.sink_sl_mps

    def _airspeed_sl_mps(self, delta_s: float) -> float:
        """The sea-level airspeed the wind estimate takes (m/s): ``airspeed_mps``, less the brakes'
        share with ``nav_brake_airspeed`` (GncConfig)."""
        c = self.config
        if not c.nav_brake_airspeed:
            return c.airspeed_mps
        return c.braked_airspeed_mps(c.airspeed_mps, min(max(delta_s, 0.0), c.fc_delta_s_max))

    def _estimate_wind(self, t_s: float, v_ne_mps, yaw_rad: float, yaw_rate_rad_s: float, alt_amsl_m: float,
                       table_wind: tuple[float, float], delta_s: float) -> tuple[float, float]:
        if self._wind is None or not all(map(math.isfinite, self._wind)):
            self._wind, self._t_s = table_wind, t_s
            return self._wind
        dt_s = max(0.0, t_s - self._t_s)
        self._t_s = t_s
        if abs(yaw_rate_rad_s) > math.radians(WIND_MAX_RATE_DEG_S):
            return self._wind
        airspeed = self._airspeed_sl_mps(delta_s) / math.sqrt(density_ratio(alt_amsl_m))
        raw = (v_ne_mps[0] - airspeed * math.cos(yaw_rad), v_ne_mps[1] - airspeed * math.sin(yaw_rad))
        if not (math.isfinite(raw[0]) and math.isfinite(raw[1]) and math.isfinite(dt_s)):
            return self._wind  # the filter never takes a NaN in
        gain = min(1.0, dt_s / WIND_TIME_CONSTANT_S)
        self._wind = (self._wind[0] + gain * (raw[0] - self._wind[0]), self._wind[1] + gain * (raw[1] - self._wind[1]))
        return self._wind
