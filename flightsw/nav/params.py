"""Navigation filter tuning (PNAV): noise densities, priors and gates, with units.

Not thesis values (the thesis leaves navigation to its company's own part): each is the sensor
model of simulator/sensors/models.py or the campaign dispersions of
simulator/campaign/configs/windy.toml turned into a filter statistic, as the field says.
One frozen record, like flightsw/guidance/params.py and flightsw/control/params.py.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class NavParams:
    # --- translation filter (flightsw/nav/translation.py) ---
    accel_noise_mps2: float = 0.05
    """Velocity random walk of the strapdown propagation (m/s^2 per sqrt(Hz)): the accelerometer
    noise (0.03 m/s^2) plus the attitude error (0.2 deg x g = 0.034 m/s^2)."""
    accel_bias_sigma_mps2: float = 0.03
    """Prior 1-sigma of each accelerometer bias (m/s^2; the campaigns draw 0.02)."""
    accel_bias_walk_mps2_s: float = 1e-4
    """Random walk of the accelerometer biases (m/s^2 per sqrt(s))."""
    gps_pos_sigma_m: float = 1.2
    """White noise of a horizontal GPS position (m, the sensor's 1 m and some margin)."""
    gps_alt_sigma_m: float = 2.4
    """White noise of a GPS altitude (m)."""
    gps_vel_sigma_mps: float = 0.08
    """White noise of a GPS velocity component (m/s: 0.05 noise, 0.02 bias, margin)."""
    gps_bias_sigma_ned_m: tuple[float, float, float] = (1.0, 1.0, 2.0)
    """Prior 1-sigma of the GPS position bias, NED (m; a constant per flight, observable only in
    height, through the radar altimeter)."""
    baro_sigma_m: float = 0.6
    """White noise of the barometric altitude (m: 0.05 hPa is 0.45 m near the ground)."""
    baro_bias_sigma_m: float = 5.0
    """Prior 1-sigma of the barometric altitude bias (m: the campaigns' 0.2 hPa is 1.7 m; the
    weather's QNH error is larger)."""
    baro_bias_walk_m_s: float = 0.01
    """Random walk of the barometric bias (m per sqrt(s)): the pressure field along the descent."""
    radalt_sigma_m: float = 0.4
    """Radar altimeter noise at zero height (m); ``radalt_sigma_fraction`` of the height is added."""
    radalt_sigma_fraction: float = 0.006
    """Radar altimeter noise per height (-)."""
    radalt_bias_sigma_m: float = 0.5
    """Prior 1-sigma of the radar altimeter's bias (m; the campaigns draw 0.3): without it the
    radar's thousands of samples would make the height far more certain than it is."""
    height_divider: int = 5
    """Baro and radar heights are fused every this many frames (5 Hz): their errors are not
    white at 25 Hz, and each update costs a frame's budget share."""
    gate_sigma: float = 5.0
    """An innovation beyond this many of its own sigmas is refused (a radar spike, a GPS jump
    the link check let through); refusals are counted."""
    cov_period_s: float = 0.2
    """The covariance is propagated over this much flight at a time (s), the state every frame:
    the attitude turns the accelerometer-bias coupling by a degree or less in 0.2 s."""
    gps_max_delay_s: float = 0.5
    """Oldest GPS fix (measurement time before the frame time, s) that is still fused, at its own
    time: the filter keeps this much history and re-runs the frames since the fix."""
    pos_init_sigma_m: float = 3.0
    """Position 1-sigma at initialisation from the first fix (m)."""
    vel_init_sigma_mps: float = 0.5
    """Velocity 1-sigma at initialisation from the first fix (m/s)."""

    # --- air data and wind (flightsw/nav/air_data.py) ---
    table_wind_sigma_mps: float = 3.0
    """Prior 1-sigma of each horizontal wind component about the uplinked table's wind (m/s):
    the campaigns' knowledge error is 2.5 m/s per axis, clipped at 5."""
    wind_walk_mps_s: float = 0.05
    """Random walk of the wind estimate (m/s per sqrt(s)); 0.05 on the tuning shots (0.02 and
    0.1 were worse: too slow for the profile, too quick to take a gust for the wind)."""
    air_velocity_sigma_mps: float = 1.5
    """Prior 1-sigma of the sea-level forward and lateral air velocity in the heading frame
    (m/s): mass and aerodynamic dispersions move the trim airspeed by up to 10 %."""
    air_velocity_walk_mps_s: float = 0.005
    """Random walk of the sea-level air velocity (m/s per sqrt(s))."""
    sideslip_per_rate_mps: float = -25.0
    """Prior lateral sea-level air velocity per body yaw rate (m/s per rad/s): the Space-Rider-class
    6DOF turns with about 1.5 deg of sideslip per deg/s of yaw rate, against the turn."""
    sideslip_per_rate_sigma_mps: float = 15.0
    """Prior 1-sigma of ``sideslip_per_rate_mps``."""
    air_velocity_noise_mps: float = 2.5
    """Noise of a 5 Hz GPS ground velocity against the air-velocity model (m/s): gusts (correlated
    over tens of seconds, hence far above the receiver's 0.05 m/s; flightsw/nav/air_data.py), the
    sideslip's transients. Grows with the yaw rate by ``air_velocity_noise_per_rate``."""
    air_velocity_noise_per_rate: float = 10.0
    """Extra velocity noise per body yaw rate (m/s per rad/s): turn entries and exits."""
    sink_sigma_mps: float = 1.0
    """Prior 1-sigma of the sea-level sink in straight flight (m/s): the dispersions move it by
    up to 30 %."""
    sink_walk_mps_s: float = 0.005
    """Random walk of the sea-level sink (m/s per sqrt(s))."""
    turn_sink_sigma_m: float = 3.0
    """Prior 1-sigma of the extra sink per yaw rate (m/s per rad/s, about ``sink_per_hdr_m``)."""
    sink_noise_mps: float = 3.0
    """Noise of a GPS vertical velocity against the sink model (m/s): vertical gusts, correlated
    over tens of seconds. With 0.5 the estimate of a canopy that sinks as configured swung from
    4.14 to 4.83 m/s in the ``no_fly_zone`` flight's light turbulence; with 3.0 from 4.06 to
    4.57 m/s, and a canopy 25 % faster is still found within 0.25 m/s after 8 s of straight
    flight, by either navigation (0.2 s with 0.5; tests/flightsw/nav/test_filter_nav.py allows 60 s)."""
    sink_rough_weight: float = 0.005
    """Weight of each fix in the running mean of the squared residual of the GPS vertical
    velocity about the sink model (-): 0.005 at 5 Hz is about 40 s. Its root is the roughness of
    the air (vertical gusts), ``NavState.sink_rough_mps``."""
    sink_rough_prior_mps: float = 1.0
    """The roughness assumed before any fix (m/s): rough, so that nothing leans on the sink
    estimate until the air has shown itself still."""
    air_data_min_height_m: float = 15.0
    """Below this height (the flare's brakes, the ground's shear) the air-data states are held."""
