"""One campaign shot drawn from (config, seed, index): pure, no I/O, nothing else.

:func:`draw_shot` seeds ``numpy.random.SeedSequence([seed, index])`` and spawns one child stream
per group of dispersions (start, mass, aerodynamics, sensors, wind, knowledge error, and the
world's own sensor-noise and gust streams), so a shot depends on nothing but the config, the
campaign seed and its index, in whatever order or process the shots fly, and changing one
group's magnitude never reshuffles another group's draws. Every group draws the same numbers
whatever its magnitudes (a zero sigma gives a zero deviation), so the drawn columns are the
same for every config.

What a shot draws (thesis section 7.1; magnitudes from the config, simulator/campaign/config.py):

- start: position (north, east, altitude) and air heading about the scenario's start; roll,
  pitch and body-axis velocity (u, v, w) added to the trimmed glide (``StartPerturbation``);
- mass: mass and each inertia entry scaled by ``1 + sigma_rel z``; the centre of mass shifted by
  ``(dx, dz)`` along body x and z, which moves the apparent-mass centre by ``-(dx, dz)`` relative
  to it (``r_bm`` of eq. 65; this model's aerodynamic coefficients act about the centre of mass,
  eqs. 29-30, so they are not re-referenced);
- aerodynamics: every coefficient of eqs. (29)-(30) scaled by ``1 + sigma_rel z``;
- sensors: each noise sigma of ``SensorNoise`` scaled by ``1 + noise_sigma_rel z``; a constant
  bias per sensor axis (``SensorBias``);
- wind truth: the direction it blows from at the ground, uniform over the compass; the speed at
  the profile top, uniform in [min, max]; the ground speed as a fraction of it, uniform;
  speed linear in height between them, direction veering linearly by a uniform angle; log
  shear on with a probability; a Dryden turbulence level drawn with weights;
- the uploaded table: the truth's mean profile plus a Gauss-Markov knowledge error in altitude
  (``knowledge_error_profile``), clipped per layer;
- the world seed (sensor noise and gusts of the flight, ``simulator.world.World``).

``z`` is a standard normal draw truncated at ``TRUNCATION_SIGMAS`` (redrawn beyond it). The
approach heading is into the drawn ground wind (with no wind configured: the scenario's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from links.scenario import Scenario
from links.wind_table import WindLayer
from simulator.campaign.config import TRUNCATION_SIGMAS, CampaignConfig
from simulator.environment.wind import WindProfile, knowledge_error_profile
from simulator.sensors.models import SensorBias, SensorNoise
from simulator.vehicles.params import VehicleParams
from simulator.world import StartPerturbation

GROUPS = ("start", "mass", "aero", "sensors", "wind", "knowledge", "world")
"""The child streams of a shot's SeedSequence, in spawn order."""
AERO_COEFFICIENTS = ("cd_0", "cd_alpha2", "cd_ds", "cy_beta", "clift_0", "clift_alpha", "clift_ds", "cm_0",
                     "cm_alpha", "cm_q", "croll_beta", "croll_p", "croll_r", "croll_da", "cn_beta", "cn_p", "cn_r",
                     "cn_da")
"""The VehicleParams fields of eqs. (29)-(30) that the aerodynamic dispersion scales."""
INERTIA_FIELDS = ("ixx_kgm2", "iyy_kgm2", "izz_kgm2", "ixz_kgm2")
NOISE_FIELDS = tuple(f.name for f in fields(SensorNoise))
WORLD_SEED_BITS = 63
"""The world seed is drawn below 2**63 (a scenario seed, links/scenario.py: SEED_MAX)."""


@dataclass(frozen=True)
class Shot:
    """Everything one shot flies, drawn from (config, seed, index)."""

    index: int
    seed: int
    """The campaign seed."""
    scenario: Scenario
    """In memory: the dispersed start, landing point (approach heading), wind truth, uploaded
    table, and the world seed (``scenario.seed``) for the flight's sensor noise and gusts."""
    vehicle: VehicleParams
    sensor_noise: SensorNoise
    sensor_bias: SensorBias
    start_perturbation: StartPerturbation
    drawn: dict[str, Any]
    """The drawn values, flat: ``d_...`` names with units (the campaign table's columns)."""


def truncated_normal(rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` standard normal draws, each redrawn until within +-TRUNCATION_SIGMAS."""
    out = np.empty(count)
    for i in range(count):
        z = rng.standard_normal()
        while abs(z) > TRUNCATION_SIGMAS:
            z = rng.standard_normal()
        out[i] = z
    return out


def shot_streams(seed: int, index: int) -> dict[str, np.random.Generator]:
    """One generator per group of :data:`GROUPS`, from ``SeedSequence([seed, index])``."""
    if seed < 0 or index < 0:
        raise ValueError(f"seed and shot index must not be negative, got seed {seed}, index {index}")
    children = np.random.SeedSequence([seed, index]).spawn(len(GROUPS))
    return {name: np.random.default_rng(child) for name, child in zip(GROUPS, children)}


def _start(config: CampaignConfig, rng: np.random.Generator) -> tuple[dict[str, float], StartPerturbation]:
    s = config.start
    z = truncated_normal(rng, 9)
    d = {"d_start_north_m": s.north_sigma_m * z[0], "d_start_east_m": s.east_sigma_m * z[1],
         "d_start_altitude_m": s.altitude_sigma_m * z[2], "d_start_heading_deg": s.heading_sigma_deg * z[3],
         "d_start_roll_deg": s.roll_sigma_deg * z[4], "d_start_pitch_deg": s.pitch_sigma_deg * z[5],
         "d_start_u_mps": s.velocity_sigma_mps * z[6], "d_start_v_mps": s.velocity_sigma_mps * z[7],
         "d_start_w_mps": s.velocity_sigma_mps * z[8]}
    d = {k: float(v) for k, v in d.items()}
    perturbation = StartPerturbation(math.radians(d["d_start_roll_deg"]), math.radians(d["d_start_pitch_deg"]),
                                     (d["d_start_u_mps"], d["d_start_v_mps"], d["d_start_w_mps"]))
    return d, perturbation


def _vehicle(config: CampaignConfig, mass_rng: np.random.Generator,
             aero_rng: np.random.Generator) -> tuple[dict[str, float], VehicleParams]:
    base, m, a = config.vehicle, config.mass, config.aero
    z = truncated_normal(mass_rng, 3 + len(INERTIA_FIELDS))
    d: dict[str, float] = {"d_mass_rel": float(m.mass_sigma_rel * z[0]), "d_com_x_m": float(m.com_sigma_m * z[1]),
                           "d_com_z_m": float(m.com_sigma_m * z[2])}
    changes: dict[str, float] = {"mass_kg": base.mass_kg * (1.0 + d["d_mass_rel"]),
                                 "apparent_mass_centre_x_m": base.apparent_mass_centre_x_m - d["d_com_x_m"],
                                 "apparent_mass_centre_z_m": base.apparent_mass_centre_z_m - d["d_com_z_m"]}
    for name, zi in zip(INERTIA_FIELDS, z[3:]):
        rel = float(m.inertia_sigma_rel * zi)
        d[f"d_{name.removesuffix('_kgm2')}_rel"] = rel
        changes[name] = getattr(base, name) * (1.0 + rel)
    za = truncated_normal(aero_rng, len(AERO_COEFFICIENTS))
    for name, zi in zip(AERO_COEFFICIENTS, za):
        rel = float(a.sigma_rel * zi)
        d[f"d_{name}_rel"] = rel
        changes[name] = getattr(base, name) * (1.0 + rel)
    return d, replace(base, **changes)


def _sensors(config: CampaignConfig, rng: np.random.Generator) -> tuple[dict[str, float], SensorNoise, SensorBias]:
    s = config.sensors
    nominal = SensorNoise()
    scale = 1.0 + s.noise_sigma_rel * truncated_normal(rng, len(NOISE_FIELDS))
    d: dict[str, float] = {f"d_{name}_scale": float(k) for name, k in zip(NOISE_FIELDS, scale)}
    noise = replace(nominal, **{name: getattr(nominal, name) * float(k) for name, k in zip(NOISE_FIELDS, scale)})
    z = truncated_normal(rng, 17)
    gps = (s.gps_pos_bias_sigma_m * z[0], s.gps_pos_bias_sigma_m * z[1], s.gps_alt_bias_sigma_m * z[2])
    vel = tuple(s.gps_vel_bias_sigma_mps * z[3:6])
    gyro_deg_s = tuple(s.gyro_bias_sigma_deg_s * z[6:9])
    accel = tuple(s.accel_bias_sigma_mps2 * z[9:12])
    att_deg = tuple(s.attitude_bias_sigma_deg * z[12:15])
    baro, radalt = s.baro_bias_sigma_hpa * z[15], s.radalt_bias_sigma_m * z[16]
    for axis, value in zip(("north", "east", "down"), gps):
        d[f"d_bias_gps_{axis}_m"] = float(value)
    for axis, value in zip(("north", "east", "down"), vel):
        d[f"d_bias_gps_v_{axis}_mps"] = float(value)
    for axis, value in zip("xyz", gyro_deg_s):
        d[f"d_bias_gyro_{axis}_deg_s"] = float(value)
    for axis, value in zip("xyz", accel):
        d[f"d_bias_accel_{axis}_mps2"] = float(value)
    for axis, value in zip(("roll", "pitch", "yaw"), att_deg):
        d[f"d_bias_{axis}_deg"] = float(value)
    d["d_bias_baro_hpa"], d["d_bias_radalt_m"] = float(baro), float(radalt)
    bias = SensorBias(gps_pos_ned_m=tuple(float(v) for v in gps), gps_vel_ned_mps=tuple(float(v) for v in vel),
                      gyro_rad_s=tuple(math.radians(float(v)) for v in gyro_deg_s),
                      accel_mps2=tuple(float(v) for v in accel),
                      attitude_rad=tuple(math.radians(float(v)) for v in att_deg),
                      baro_hpa=float(baro), radalt_m=float(radalt))
    return d, noise, bias


def wind_profile(from_deg: float, speed_top_mps: float, ground_fraction: float, veer_deg: float,
                 top_m: float, spacing_m: float) -> WindProfile:
    """The drawn mean wind: at height ``h`` (0 to ``top_m``, layers every ``spacing_m``) it blows
    from ``from_deg + veer_deg h / top_m`` (deg from north) at
    ``speed_top_mps (f + (1 - f) h / top_m)`` with ``f = ground_fraction``; NED components of the
    air's velocity (towards: ``-speed (cos, sin)(from)``)."""
    altitude = np.unique(np.append(np.arange(0.0, top_m, spacing_m), top_m))
    frac = altitude / top_m
    speed = speed_top_mps * (ground_fraction + (1.0 - ground_fraction) * frac)
    direction = np.radians(from_deg + veer_deg * frac)
    return WindProfile(altitude, -speed * np.cos(direction), -speed * np.sin(direction))


def _wind(config: CampaignConfig, rng: np.random.Generator) -> tuple[dict[str, Any], WindProfile]:
    w = config.wind
    u = rng.random(5)
    from_deg = 360.0 * u[0]
    speed = w.speed_min_mps + (w.speed_max_mps - w.speed_min_mps) * u[1]
    fraction = w.ground_fraction_min + (w.ground_fraction_max - w.ground_fraction_min) * u[2]
    veer = w.veer_max_deg * (2.0 * u[3] - 1.0)
    shear = bool(u[4] < w.shear_probability)
    weights = np.asarray(w.turbulence_weights) / sum(w.turbulence_weights)
    turbulence = str(w.turbulence[int(rng.choice(len(w.turbulence), p=weights))])
    d = {"d_wind_from_deg": float(from_deg), "d_wind_speed_top_mps": float(speed),
         "d_wind_ground_fraction": float(fraction), "d_wind_veer_deg": float(veer), "d_wind_shear": shear,
         "d_wind_turbulence": turbulence}
    return d, wind_profile(from_deg, speed, fraction, veer, w.top_m, w.layer_spacing_m)


def _table(config: CampaignConfig, truth: WindProfile, rng: np.random.Generator) -> tuple[dict[str, float], tuple[WindLayer, ...]]:
    k = config.knowledge
    table = knowledge_error_profile(truth, rng, k.sigma_mps, k.correlation_m, k.max_mps, k.spacing_m)
    alt, north, east = (np.asarray(getattr(table, n), dtype=float) for n in ("altitude_m", "north_mps", "east_mps"))
    err = np.hypot(north - np.interp(alt, truth.altitude_m, truth.north_mps),
                   east - np.interp(alt, truth.altitude_m, truth.east_mps))
    d = {"d_table_error_rms_mps": float(np.sqrt(np.mean(err**2))), "d_table_error_max_mps": float(np.max(err))}
    return d, tuple(WindLayer(float(a), float(n), float(e)) for a, n, e in zip(alt, north, east))


def draw_shot(config: CampaignConfig, seed: int, index: int) -> Shot:
    """Shot ``index`` of the campaign ``(config, seed)``; the same shot for the same arguments."""
    rng = shot_streams(seed, index)
    base = config.scenario
    d_start, perturbation = _start(config, rng["start"])
    d_vehicle, vehicle = _vehicle(config, rng["mass"], rng["aero"])
    d_sensors, noise, bias = _sensors(config, rng["sensors"])
    d_wind, truth = _wind(config, rng["wind"])
    d_table, layers = _table(config, truth, rng["knowledge"])
    world_seed = int(rng["world"].integers(0, 2**WORLD_SEED_BITS, dtype=np.uint64))

    north, east, down = base.start_ned_m
    heading_deg = math.remainder(base.start_heading_deg + d_start["d_start_heading_deg"], 360.0)  # exact, [-180, 180]
    approach_deg = d_wind["d_wind_from_deg"] if config.wind.speed_max_mps > 0.0 else base.landing_point.approach_heading_deg
    scenario = replace(
        base, name=f"{config.name} shot {index}", seed=world_seed,
        start_ned_m=(north + d_start["d_start_north_m"], east + d_start["d_start_east_m"],
                     down - d_start["d_start_altitude_m"]),
        start_heading_deg=heading_deg,
        landing_point=replace(base.landing_point, approach_heading_deg=approach_deg),
        truth_altitude_m=tuple(float(v) for v in truth.altitude_m),
        truth_north_mps=tuple(float(v) for v in truth.north_mps),
        truth_east_mps=tuple(float(v) for v in truth.east_mps),
        wind_table=layers, turbulence=d_wind["d_wind_turbulence"], shear=d_wind["d_wind_shear"])
    drawn = {**d_start, **d_vehicle, **d_sensors, **d_wind, **d_table, "d_approach_heading_deg": float(approach_deg),
             "d_world_seed": world_seed}
    return Shot(index, seed, scenario, vehicle, noise, bias, perturbation, drawn)
