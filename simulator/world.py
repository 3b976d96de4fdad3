"""The simulated world of one flight, without I/O: vehicle dynamics, wind truth, sensors,
winches, touchdown. The simulator process (simulator/app.py) wraps it with its links; an
in-process flight (simulator/campaign/inprocess.py) wraps it with the flight-software cores.

A campaign shot (simulator/campaign/dispersions.py) flies a dispersed world through the optional
parameters of :class:`World`: its own vehicle parameters, sensor noise and biases, and a
perturbation of the trimmed start state. Without them the world is the scenario's, bit for bit.

Time: frame ``k`` covers ``[k dt, (k + 1) dt)`` with ``dt = links.timebase.FRAME_PERIOD_S``; :meth:`World.samples`
draws frame ``k``'s sensor samples once (a re-send repeats them), :meth:`World.step`
integrates the frame with the winch command, :meth:`World.touchdown` interpolates the
ground crossing. Every random draw comes from the scenario's seed (or the one given).
"""

from __future__ import annotations

import dataclasses
import math
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from links.atmosphere import density_kgpm3
from links.deflection import NEUTRAL, LineDeflection, to_sym_asym
from links.mavlink import codec
from links.mavlink.connection import one_datagram
from links.messages import GpsSample, ImuSample, RadaltSample
from links.scenario import Scenario
from links.timebase import FRAME_PERIOD_S
from simulator.actuators.winch import WinchPair
from simulator.dynamics import make_model
from simulator.dynamics.protocol import StartState
from simulator.environment.wind import WindProfile, WindTruth
from simulator.sensors.models import RADALT_MAX_RANGE_M, SensorBias, SensorNoise, SensorSuite
from simulator.vehicles.params import VehicleParams

GPS_DIVIDER = 5
"""GPS fix every this many frames (5 Hz)."""


@dataclass(frozen=True, slots=True)
class Samples:
    """One frame's sensor samples (GPS only on every ``GPS_DIVIDER``-th frame)."""

    gps: GpsSample | None
    radalt: RadaltSample
    imu: ImuSample


@dataclass(frozen=True, slots=True)
class StartPerturbation:
    """A perturbation of the trimmed start state (thesis section 7.1: initial velocity and attitude).

    Added to the model's trimmed straight glide at the start: ``roll_rad`` and ``pitch_rad`` to
    the Euler angles (rad), ``v_body_mps`` (u, v, w) to the body-axis velocity (m/s). The 6DOF
    model takes all of it; the 4DOF model the roll and u, w (it has no pitch or sideslip state,
    eqs. 59-63); the 3DOF model none (its state is position and heading, eqs. 47-50). The start
    position and heading are the scenario's own (disperse them there)."""

    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    v_body_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)


def perturb_start(model_name: str, x, perturbation: StartPerturbation) -> np.ndarray:
    """The start state ``x`` of model ``model_name`` ("6dof", "4dof", "3dof") with ``perturbation``
    added (a new array); see :class:`StartPerturbation` for what each model takes."""
    x = np.array(x, dtype=float)
    p = perturbation
    if model_name == "6dof":  # [n, e, d, phi, theta, psi, u, v, w, p, q, r] (simulator/dynamics/sixdof.py)
        x[3] += p.roll_rad
        x[4] += p.pitch_rad
        x[6:9] += np.asarray(p.v_body_mps, dtype=float)
    elif model_name == "4dof":  # [n, e, d, phi, psi, psidot, u, w] (simulator/dynamics/fourdof.py)
        x[3] += p.roll_rad
        x[6] += p.v_body_mps[0]
        x[7] += p.v_body_mps[2]
    elif model_name != "3dof":
        raise ValueError(f"start perturbation: unknown model {model_name!r} (6dof, 4dof or 3dof)")
    return x


def send_samples(link, samples: Samples) -> None:
    """A frame's samples on the sensor link, in one datagram: HIL_GPS (when due),
    PARAFOIL_RADALT, ATTITUDE_QUATERNION, then HIL_SENSOR, which closes the batch (a link that
    carries messages, not bytes, the in-process one, takes them in that order as they are)."""
    with (nullcontext() if getattr(link, "carries_messages", False) else one_datagram(link)):
        if samples.gps is not None:
            codec.send_gps(link.mav, samples.gps)
        codec.send_radalt(link.mav, samples.radalt, RADALT_MAX_RANGE_M)
        codec.send_imu(link.mav, samples.imu, int(samples.imu.t_s * 1e3) & 0xFFFFFFFF)


def _in_window(rows, now_s: float) -> list:
    """The fault rows ``(start s, duration s, ...)`` in force at flight time ``now_s``."""
    return [row for row in rows if row[0] <= now_s < row[0] + row[1]]


class World:
    """One flight's physics. ``stamp_offset_s`` is added to sample times (the shared monotonic
    clock in real time; 0 in lockstep).

    Optional, for dispersed campaign shots (each None: the scenario's world): ``vehicle`` flies
    these parameters instead of the scenario's vehicle file; ``sensor_noise`` and
    ``sensor_bias`` set the sensors' noise sigmas and constant biases; ``start_perturbation``
    is added to the trimmed start state (:class:`StartPerturbation`)."""

    def __init__(self, scn: Scenario, seed: int | None = None, stamp_offset_s: float = 0.0,
                 vehicle: VehicleParams | None = None, sensor_noise: SensorNoise | None = None,
                 sensor_bias: SensorBias | None = None,
                 start_perturbation: StartPerturbation | None = None) -> None:
        self.scn = scn
        self.seed = scn.seed if seed is None else seed
        self.dt_s = FRAME_PERIOD_S
        self.stamp_offset_s = stamp_offset_s
        sensor_seed, gust_seed = np.random.SeedSequence(self.seed).spawn(2)  # independent streams, one seed
        self.model = make_model(vehicle if vehicle is not None else scn.model, dof=scn.dof)
        profile = WindProfile(np.array(scn.truth_altitude_m), np.array(scn.truth_north_mps),
                              np.array(scn.truth_east_mps))
        self.wind = WindTruth(profile, scn.turbulence, np.random.default_rng(gust_seed), shear=scn.shear)
        self.sensors = SensorSuite(scn.landing_point, np.random.default_rng(sensor_seed), sensor_noise, sensor_bias)
        self.winches = WinchPair()
        self.t_s = 0.0
        self.k = 0
        start = StartState(scn.start_ned_m, math.radians(scn.start_heading_deg))
        pos = np.array(scn.start_ned_m)
        self.x = self.model.initial_state(start, self.wind.wind_ned_mps(0.0, pos), self._rho(pos))
        if scn.start_roll_deg:  # the scenario's deployment transient, beside a campaign's perturbation
            p = start_perturbation or StartPerturbation()
            start_perturbation = StartPerturbation(p.roll_rad + math.radians(scn.start_roll_deg), p.pitch_rad,
                                                   p.v_body_mps)
        if start_perturbation is not None:
            self.x = perturb_start(self.model.name, self.x, start_perturbation)
        self._air_state: np.ndarray | None = None
        """The state :attr:`_air_at_state` was computed for (wind and density hold while it does)."""
        self._air_at_state: tuple[np.ndarray, float] = (np.zeros(3), 0.0)

    STATIC = ("scn", "model")
    """What never changes in flight: built again from the scenario (and the shot) at a restart."""

    def dynamic_state(self) -> dict:
        """Everything that changes in flight (state, time, winches, the sensors' and the gusts'
        generators), for the simulator's checkpoint (simulator/checkpoint.py)."""
        return {name: value for name, value in vars(self).items() if name not in self.STATIC}

    def restore_state(self, state: dict) -> None:
        """Go on from a :meth:`dynamic_state` of this flight (a world built from the same
        scenario and shot)."""
        vars(self).update(state)

    def warm_up(self) -> None:
        """Load the model's compiled kernels (0.3 s from numba's disk cache, 1.7 s to compile) on
        a copy of the state, in still air, so that a real-time simulator starts its clock after
        it, not with a late first frame; nothing of the world changes (no generator drawn, no
        state)."""
        controls = to_sym_asym(self.winches.position)
        rho = self._rho(self.x[0:3])
        self.model.truth(self.x.copy(), controls, np.zeros(3), rho)
        self.model.step(self.x.copy(), self.dt_s, controls, np.zeros(3), rho)

    def _air_now(self) -> tuple[np.ndarray, float]:
        """The true wind at the vehicle now (NED, m/s) and the air density there (kg/m^3):
        computed once per state, since the frame's truth and its integration step ask for them
        at the same time and place."""
        if self._air_state is not self.x:
            self._air_at_state = (self.wind.wind_ned_mps(self.t_s, self.x[0:3]), self._rho(self.x[0:3]))
            self._air_state = self.x
        return self._air_at_state

    def wind_now_ned_mps(self) -> np.ndarray:
        """The true wind at the vehicle now (NED, m/s): for telemetry and recordings."""
        return self._air_now()[0]

    def _rho(self, pos_ned_m) -> float:
        return density_kgpm3(self.scn.landing_point.alt_m - float(pos_ned_m[2]))

    def truth(self):
        """The vehicle truth now (links to the model's VehicleTruth)."""
        return self.model.truth(self.x, to_sym_asym(self.winches.position), *self._air_now())

    def samples(self, truth) -> Samples:
        """This frame's sensor samples (noise drawn once per frame), with the scenario's sensor
        faults (``[faults]``: GPS dropouts and jumps, radar spikes and invalid readings, gyro
        bias steps). A fault changes what a sensor reports, never the noise drawn, so the rest
        of the flight's noise is the one without it."""
        t, now, scn = self.t_s + self.stamp_offset_s, self.t_s, self.scn
        gps = None
        if self.k % GPS_DIVIDER == 0:
            jump = [row[2:] for row in _in_window(scn.gps_jumps, now)]
            seen = dataclasses.replace(truth, pos_ned_m=truth.pos_ned_m + np.array([*np.sum(jump, axis=0), 0.0])) \
                if jump else truth
            gps = self.sensors.gps(t, seen)
            if _in_window(scn.gps_dropouts, now):
                gps = None  # the receiver lost lock (drawn and dropped)
        radalt = self.sensors.radalt(t, truth)
        spike = [h for at, h in scn.radalt_spikes if at <= now < at + self.dt_s]
        if spike:
            radalt = dataclasses.replace(radalt, height_agl_m=spike[0])
        if _in_window(scn.radalt_invalid, now):
            radalt = dataclasses.replace(radalt, valid=False)
        imu = self.sensors.imu(t, truth)
        steps = [(x, y, z) for at, x, y, z in scn.gyro_bias_steps if at <= now]
        if steps:
            bias = np.radians(np.sum(steps, axis=0))
            imu = dataclasses.replace(imu, omega_body_rad_s=tuple(float(w + b) for w, b in zip(imu.omega_body_rad_s, bias)))
        return Samples(gps, radalt, imu)

    def step(self, command: LineDeflection, neutral: bool = False) -> None:
        """Integrate one frame with the winches driven to ``command`` (to neutral if ``neutral``)."""
        lines = self.winches.step(NEUTRAL if neutral else command, self.dt_s)
        self.x = self.model.step(self.x, self.dt_s, to_sym_asym(lines), *self._air_now())
        self.k += 1
        self.t_s = self.k * self.dt_s

    @property
    def on_ground(self) -> bool:
        return bool(self.x[2] >= 0.0)

    def touchdown(self, before_pos, before_t: float, truth) -> dict:
        """Interpolate the ground crossing between the last two frames (``truth`` after it)."""
        h0, h1 = -float(before_pos[2]), -float(truth.pos_ned_m[2])
        f = h0 / (h0 - h1) if h0 != h1 else 1.0
        pos = before_pos + f * (truth.pos_ned_m - before_pos)
        vn, ve, vd = (float(v) for v in truth.v_ned_mps)
        return {"north_m": round(float(pos[0]), 3), "east_m": round(float(pos[1]), 3),
                "miss_m": round(math.hypot(float(pos[0]), float(pos[1])), 3),
                "heading_deg": round(math.degrees(float(truth.euler_rad[2])) % 360.0, 2),
                "ground_speed_mps": round(math.hypot(vn, ve), 3), "sink_mps": round(vd, 3),
                "t_s": round(before_t + f * self.dt_s, 3)}
