"""Typed samples and states shared by the processes, with unit and frame per field.

The simulator produces the sensor samples, the MAVLink codec (links/mavlink/codec.py)
carries them, and the flight software's navigation consumes them and produces the
navigation state (sent to the ground as GLOBAL_POSITION_INT and ATTITUDE). The line command
is links.can.codec.LineCommandFrame; the flight-software status is the dialect's
PARAFOIL_STATUS (links/mavlink/parafoil.xml, units per field). Sample times are
seconds of simulation time in lockstep and of the monotonic clock in real time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_NAN = float("nan")

REFUSAL_REASONS = ("non_finite", "out_of_range", "bad_quaternion", "gps_jump", "time_order", "time_future",
                   "radalt_inconsistent")
"""Why the flight software refused a sensor sample at its link boundary (flightsw/nav/sample_check.py);
each has a counter ``refused_<reason>`` in the dialect's PARAFOIL_INTEGRITY."""


@dataclass(frozen=True, slots=True)
class GpsSample:
    t_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    """Altitude above mean sea level (m)."""
    v_ned_mps: tuple[float, float, float]
    """Ground velocity, NED (m/s)."""
    fix_type: int
    """3 for a 3D fix; below 3 the sample carries no usable position."""


@dataclass(frozen=True, slots=True)
class ImuSample:
    t_s: float
    specific_force_body_mps2: tuple[float, float, float]
    """Accelerometer, body frame (m/s^2)."""
    omega_body_rad_s: tuple[float, float, float]
    """Gyro, body frame (rad/s)."""
    quat_wxyz: tuple[float, float, float, float]
    """Attitude solution of the IMU: body to NED rotation quaternion (w, x, y, z)."""
    pressure_hpa: float
    """Barometric static pressure (hPa)."""


@dataclass(frozen=True, slots=True)
class RadaltSample:
    t_s: float
    height_agl_m: float
    """Height above ground (m); NaN when not valid."""
    valid: bool


@dataclass(frozen=True, slots=True)
class LandingPoint:
    """Landing point (geodetic, WGS-84), origin of the local NED frame, and approach heading.

    ``approach_heading_deg`` is the direction flown on final, into the ground wind: the x
    axis of the Landing Point Frame (thesis section 3.3.1), degrees from north.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float
    """Altitude above mean sea level (m)."""
    approach_heading_deg: float

    def __post_init__(self) -> None:
        if not (-90.0 <= self.lat_deg <= 90.0 and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"landing point lat/lon out of range: {self.lat_deg}, {self.lon_deg}")
        if not all(math.isfinite(v) for v in (self.alt_m, self.approach_heading_deg)):
            raise ValueError("landing point altitude and approach heading must be finite")

    @property
    def approach_heading_rad(self) -> float:
        return math.radians(self.approach_heading_deg)


@dataclass(frozen=True, slots=True)
class NavState:
    t_s: float
    valid: bool
    """False until a 3D GPS fix, an IMU sample and a landing point are all available."""
    pos_ned_m: tuple[float, float, float]
    """Position, NED, origin at the landing point (m)."""
    v_ned_mps: tuple[float, float, float]
    """Ground velocity, NED (m/s)."""
    euler_rad: tuple[float, float, float]
    """Roll, pitch, yaw (rad)."""
    omega_body_rad_s: tuple[float, float, float]
    height_agl_m: float
    """Height above the landing point's ground (m)."""
    height_source: str
    """'radalt' or 'gps'."""
    wind_ne_mps: tuple[float, float]
    """Estimated wind at the vehicle: ground velocity minus estimated air velocity (m/s)."""
    air_heading_rad: float
    """Heading of the air velocity (rad from north); equals yaw with no sideslip."""
    wind_table_ne_mps: tuple[float, float] = (0.0, 0.0)
    """Wind of the uplinked table at the current height (m/s)."""
    pos_sigma_ned_m: tuple[float, float, float] = (_NAN, _NAN, _NAN)
    """1-sigma of ``pos_ned_m`` (m); NaN from a navigation that keeps no covariance."""
    vel_sigma_ned_mps: tuple[float, float, float] = (_NAN, _NAN, _NAN)
    """1-sigma of ``v_ned_mps`` (m/s)."""
    wind_sigma_ne_mps: tuple[float, float] = (_NAN, _NAN)
    """1-sigma of ``wind_ne_mps`` (m/s)."""
    airspeed_sl_mps: float = _NAN
    """Estimated horizontal airspeed in straight flight, sea-level equivalent (true airspeed
    times sqrt(sigma), ISA; m/s); NaN when not estimated (guidance then plans with its configured one)."""
    sink_sl_mps: float = _NAN
    """Estimated still-air sink in straight flight, sea-level equivalent (m/s, positive down); NaN when not estimated."""
    sink_rough_mps: float = _NAN
    """RMS of the GPS vertical velocity about the sink model over the last tens of seconds
    (m/s): how rough the air is vertically; NaN when not estimated."""


INVALID = NavState(0.0, False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                   float("nan"), "none", (0.0, 0.0), 0.0)
