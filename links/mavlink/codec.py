"""MAVLink encoding of the sensor samples (simulator -> flight software), both directions.

HIL_SENSOR carries the IMU and barometer (SI units as the MAVLink spec says: m/s^2, rad/s,
hPa), ATTITUDE_QUATERNION the IMU's attitude solution, HIL_GPS the GNSS fix (degE7, mm,
cm/s), PARAFOIL_RADALT the radar altimeter. ``time_usec`` is the sample time.
"""

from __future__ import annotations

import math

from links.messages import GpsSample, ImuSample, RadaltSample

HIL_SENSOR_UPDATED = 0b1_1111_1111_1111  # accel, gyro, mag, abs/diff pressure, alt, temperature


def _us(t_s: float) -> int:
    return int(round(t_s * 1e6))


def send_gps(mav, s: GpsSample) -> None:
    vn, ve, vd = s.v_ned_mps
    cog_cdeg = int(round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100)) % 36000
    mav.hil_gps_send(_us(s.t_s), s.fix_type, int(round(s.lat_deg * 1e7)), int(round(s.lon_deg * 1e7)),
                     int(round(s.alt_m * 1000)), 150, 250, int(round(math.hypot(vn, ve) * 100)),
                     int(round(vn * 100)), int(round(ve * 100)), int(round(vd * 100)), cog_cdeg, 12)


def decode_gps(msg) -> GpsSample:
    return GpsSample(t_s=msg.time_usec * 1e-6, lat_deg=msg.lat * 1e-7, lon_deg=msg.lon * 1e-7,
                     alt_m=msg.alt * 1e-3, v_ned_mps=(msg.vn * 0.01, msg.ve * 0.01, msg.vd * 0.01),
                     fix_type=msg.fix_type)


def send_imu(mav, s: ImuSample, time_boot_ms: int) -> None:
    """ATTITUDE_QUATERNION first, then HIL_SENSOR: HIL_SENSOR closes a frame's sensor batch."""
    w, x, y, z = s.quat_wxyz
    p, q, r = s.omega_body_rad_s
    mav.attitude_quaternion_send(time_boot_ms, w, x, y, z, p, q, r)
    ax, ay, az = s.specific_force_body_mps2
    mav.hil_sensor_send(_us(s.t_s), ax, ay, az, p, q, r, 0.0, 0.0, 0.0, s.pressure_hpa, 0.0, 0.0, 15.0,
                        HIL_SENSOR_UPDATED)


def decode_imu(sensor_msg, attitude_msg) -> ImuSample:
    a = attitude_msg
    return ImuSample(t_s=sensor_msg.time_usec * 1e-6,
                     specific_force_body_mps2=(sensor_msg.xacc, sensor_msg.yacc, sensor_msg.zacc),
                     omega_body_rad_s=(sensor_msg.xgyro, sensor_msg.ygyro, sensor_msg.zgyro),
                     quat_wxyz=(a.q1, a.q2, a.q3, a.q4), pressure_hpa=sensor_msg.abs_pressure)


def send_radalt(mav, s: RadaltSample, max_range_m: float) -> None:
    mav.parafoil_radalt_send(_us(s.t_s), s.height_agl_m if s.valid else float("nan"), max_range_m, int(s.valid))


def decode_radalt(msg) -> RadaltSample:
    valid = bool(msg.valid) and math.isfinite(msg.height_agl_m)
    return RadaltSample(t_s=msg.time_usec * 1e-6, height_agl_m=msg.height_agl_m if valid else float("nan"),
                        valid=valid)
