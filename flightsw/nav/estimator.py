"""PNAV: the navigation filter (``GncConfig.nav_filter = 1``), from sensor samples to NavState.

Two filters, each in its own module:

- :class:`flightsw.nav.translation.TranslationFilter`: position, velocity and the sensor biases
  from the IMU's specific force and attitude, corrected by GPS (at the fix's own time: late fixes
  re-run the frames since), the barometer and, when valid (0-1500 m), the radar altimeter;
- :class:`flightsw.nav.air_data.AirDataFilter`: the wind at the vehicle, the sea-level airspeed
  and sink, from each GPS velocity and the heading and yaw rate of its time.

Attitude and rates are the IMU's own solution, passed through (the IMU of the simulator is an
AHRS: attitude, rates, specific force). The state is valid from the first 3D fix with an IMU
sample and a landing point on, and stays valid through GPS dropouts: the filter then coasts on
the IMU, and its covariance says how far the position may have drifted. A new landing point
(a new frame origin) restarts both filters.
"""

from __future__ import annotations

import math

import numpy as np

from flightsw.config import GncConfig
from flightsw.nav.air_data import AirDataFilter
from flightsw.nav.params import NavParams
from flightsw.nav.passthrough import NavInput, quat_to_euler
from flightsw.nav.translation import BB, BR, V, TranslationFilter
from links.atmosphere import density_ratio, pressure_altitude_m
from links.geodesy import geodetic_to_ned
from links.messages import INVALID, LandingPoint, NavState

RATE_HISTORY = 32
"""IMU (time, yaw, yaw rate) entries kept to give a late GPS velocity the heading of its time (frames)."""
RADALT_RECENT_S = 1.0
"""``height_source`` is 'radalt' while a radar height was fused within this time (s), else 'gps'."""


def _baro_height_m(imu, lp: LandingPoint) -> float:
    """Barometric height above the landing point (m): the ISA pressure altitude minus its altitude."""
    return pressure_altitude_m(imu.pressure_hpa * 100.0) - lp.alt_m


def quat_to_dcm(q_wxyz: tuple[float, float, float, float]) -> np.ndarray:
    """Body-to-NED rotation matrix of a (w, x, y, z) quaternion."""
    w, x, y, z = q_wxyz
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class FilterNav:
    """The navigation filter behind the PNAV interface (``update(NavInput) -> NavState``)."""

    def __init__(self, config: GncConfig, params: NavParams | None = None) -> None:
        self.config = config
        self.params = params if params is not None else NavParams()
        self.reset()

    def reset(self) -> None:
        """Forget everything (after a fault, or a new landing point): the next fix restarts."""
        c = self.config
        self.translation = TranslationFilter(self.params)
        self.air = AirDataFilter(self.params, c.airspeed_mps, c.sink_mps, c.sink_per_hdr_m)
        self._lp: LandingPoint | None = None
        self._gps_t_s = -math.inf
        self._imu_t_s = -math.inf
        self._radalt_t_s = -math.inf
        self._imu: tuple[np.ndarray, np.ndarray] | None = None
        self._rates: list[tuple[float, float, float]] = []
        self._radalt_seen_t_s = -math.inf
        self._frames = 0

    def _attitude_at(self, t_s: float) -> tuple[float, float]:
        """(yaw, body yaw rate) of the IMU sample nearest ``t_s``."""
        best = min(self._rates, key=lambda e: abs(e[0] - t_s))
        return best[1], best[2]

    def update(self, inp: NavInput) -> NavState:
        lp, imu, gps = inp.landing_point, inp.imu, inp.gps
        if lp is not self._lp and lp != self._lp:  # a new landing point, not the same one again
            self.reset()
            self._lp = lp
        tf, air, prm = self.translation, self.air, self.params
        if not tf.started:
            if gps is None or gps.fix_type < 3 or imu is None or lp is None:
                return INVALID
            pos = geodetic_to_ned(gps.lat_deg, gps.lon_deg, gps.alt_m, lp.lat_deg, lp.lon_deg, lp.alt_m)
            tf.start(gps.t_s, pos, gps.v_ned_mps, _baro_height_m(imu, lp))
            air.start(gps.t_s, inp.wind_table.wind_ne_mps(-pos[2]))
        if imu is None:  # started with an IMU, so only a dropout: coast on the last one
            f, r_bn = self._imu
        elif imu.t_s > self._imu_t_s:
            f, r_bn = np.asarray(imu.specific_force_body_mps2, float), quat_to_dcm(imu.quat_wxyz)
            self._imu, self._imu_t_s = (f, r_bn), imu.t_s
        else:
            f, r_bn = self._imu
        euler = quat_to_euler(imu.quat_wxyz) if imu is not None else (0.0, 0.0, 0.0)
        yaw_rate = imu.omega_body_rad_s[2] if imu is not None else 0.0
        t_s = max(inp.t_s, tf.t_s)
        tf.predict(t_s, f, r_bn)
        self._rates.append((t_s, euler[2], yaw_rate))
        del self._rates[:-RATE_HISTORY]
        self._frames += 1
        if self._frames % prm.height_divider == 0:
            if imu is not None and imu.t_s == self._imu_t_s:
                tf.fuse_height(BB, _baro_height_m(imu, lp), prm.baro_sigma_m**2)
            radalt = inp.radalt
            if radalt is not None and radalt.valid and radalt.t_s > self._radalt_t_s:
                self._radalt_t_s = radalt.t_s
                sigma = prm.radalt_sigma_m + prm.radalt_sigma_fraction * radalt.height_agl_m
                if tf.fuse_height(BR, radalt.height_agl_m, sigma * sigma):
                    self._radalt_seen_t_s = t_s
        height = -float(tf.x[2])
        sqrt_sigma = math.sqrt(density_ratio(lp.alt_m + height))
        table_wind = inp.wind_table.wind_ne_mps(height)
        air.predict(t_s, hold_air_data=height < prm.air_data_min_height_m)
        if gps is not None and gps.fix_type >= 3 and gps.t_s > self._gps_t_s:
            self._gps_t_s = gps.t_s
            pos = geodetic_to_ned(gps.lat_deg, gps.lon_deg, gps.alt_m, lp.lat_deg, lp.lon_deg, lp.alt_m)
            tf.fuse_gps(gps.t_s, pos, gps.v_ned_mps)
            if height >= prm.air_data_min_height_m:
                yaw, rate = self._attitude_at(gps.t_s)
                air.update_ground_velocity(gps.v_ned_mps[:2], yaw, rate, sqrt_sigma)
                air.update_sink(gps.v_ned_mps[2], rate, sqrt_sigma)
        est = air.estimate()
        pos = tf.position_ned_m(inp.t_s).tolist()
        pos_sigma, vel_sigma = tf.sigmas()
        source = "radalt" if t_s - self._radalt_seen_t_s <= RADALT_RECENT_S else "gps"
        return NavState(inp.t_s, True, tuple(pos), tuple(tf.x[V].tolist()), euler,
                        imu.omega_body_rad_s if imu is not None else (0.0, 0.0, 0.0), -pos[2], source,
                        est.wind_ne_mps, euler[2] + air.air_heading_offset_rad(yaw_rate), table_wind,
                        tuple(pos_sigma.tolist()), tuple(vel_sigma.tolist()), est.wind_sigma_ne_mps,
                        est.airspeed_sl_mps, est.sink_sl_mps)
