"""PNAV, pass-through version: GPS position/velocity, IMU attitude, radar height.

Position comes from the last GPS fix (5 Hz), converted to the landing-point NED frame and
propagated with the GPS velocity to the frame time; attitude and rates from the IMU;
height above ground from the radar altimeter when it is valid (0-1500 m), otherwise from
GPS altitude above the landing point. There is no air-data sensor: the air velocity is
the ground velocity minus the uplinked wind table at the current height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from links.geodesy import geodetic_to_ned
from links.messages import INVALID, GpsSample, ImuSample, LandingPoint, NavState, RadaltSample
from links.wind_table import WindTable


@dataclass(frozen=True, slots=True)
class NavInput:
    t_s: float
    gps: GpsSample | None
    imu: ImuSample | None
    radalt: RadaltSample | None
    landing_point: LandingPoint | None
    wind_table: WindTable


def quat_to_euler(q_wxyz: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """Body-to-NED quaternion (w, x, y, z) to roll, pitch, yaw (rad), 3-2-1 sequence."""
    w, x, y, z = q_wxyz
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


class PassThroughNav:
    """Stateless apart from nothing: the newest samples arrive in the input each frame."""

    def update(self, inp: NavInput) -> NavState:
        if inp.gps is None or inp.gps.fix_type < 3 or inp.imu is None or inp.landing_point is None:
            return INVALID
        lp = inp.landing_point
        n, e, d = geodetic_to_ned(inp.gps.lat_deg, inp.gps.lon_deg, inp.gps.alt_m, lp.lat_deg, lp.lon_deg, lp.alt_m)
        age_s = max(0.0, inp.t_s - inp.gps.t_s)
        vn, ve, vd = inp.gps.v_ned_mps
        pos = (n + vn * age_s, e + ve * age_s, d + vd * age_s)
        if inp.radalt is not None and inp.radalt.valid:
            height, source = inp.radalt.height_agl_m, "radalt"
        else:
            height, source = -pos[2], "gps"
        euler = quat_to_euler(inp.imu.quat_wxyz)
        wind = inp.wind_table.wind_ne_mps(height)
        v_air_n, v_air_e = vn - wind[0], ve - wind[1]
        air_heading = math.atan2(v_air_e, v_air_n) if math.hypot(v_air_n, v_air_e) > 1.0 else euler[2]
        return NavState(inp.t_s, True, pos, (vn, ve, vd), euler, inp.imu.omega_body_rad_s, height, source,
                        wind, air_heading)
