"""parafoil-sim: the world process. Vehicle dynamics, wind truth, sensors, winches, touchdown.

It applies only what arrives on CAN (LINE_COMMAND frames that pass the E2E checks). Links:
- ``--sensors udpout:127.0.0.1:PORT`` to the flight software (HIL_GPS at 5 Hz,
  PARAFOIL_RADALT, ATTITUDE_QUATERNION and HIL_SENSOR every 25 Hz frame);
- ``--truth udpout:127.0.0.1:PORT`` (optional) PARAFOIL_SIM_STATE for the ground station;
- CAN in on ``--can-interface``/``--can-channel``.

Lockstep (default): after sending frame k's samples the simulator waits for the command
tagged k, re-sending the samples if the flight software is slow to answer, then integrates
one frame; it gives up after ``FSW_SILENT_LIMIT_S`` without an answer. Real time: frames on
monotonic deadlines, the newest valid command applies, and with no valid command for
``COMMAND_TIMEOUT_S`` the winches go to neutral.

Subcommands: ``parafoil-sim envelope`` draws the command domain of a vehicle (thesis Fig.
3-2); ``parafoil-sim linearize`` prints the analytical and numerical linear models (Table 5).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np


from links.can import codec as can_codec
from links.can.bus import CanBusError, CanConfig, open_bus
from links.deflection import NEUTRAL, to_sym_asym
from links.mavlink import codec
from links.mavlink.connection import COMPID_SIMULATOR, SYSID_SIMULATOR, LinkError, dialect, open_link
from links.process import add_bus_and_recording_arguments, stop_on_signals
from links.recording import TIMELINE, open_recording
from links import scenario as scenario_mod
from simulator.actuators.winch import WinchPair
from simulator.dynamics import make_model
from simulator.dynamics.protocol import StartState
from links.atmosphere import density_kgpm3
from simulator.environment.wind import WindProfile, WindTruth
from simulator.sensors.models import RADALT_MAX_RANGE_M, SensorSuite
from simulator.vehicles.loader import VehicleFileError

FRAME_HZ = 25.0
GPS_DIVIDER = 5
"""GPS fix every this many frames (5 Hz)."""
COMMAND_TIMEOUT_S = 0.5
"""No valid line command for this long (simulated time): winches to neutral."""
LOCKSTEP_RESEND_S = 0.2
"""Lockstep: re-send a frame's samples after this long (wall) without its command."""
FSW_SILENT_LIMIT_S = 30.0
"""Lockstep: give up when the flight software has not answered for this long (wall)."""
TRUTH_DIVIDER = 5
TOUCHDOWN_REPEATS = 5


class Simulator:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.scn = scenario_mod.load(args.scenario)
        self.dt_s = 1.0 / FRAME_HZ
        seed = self.scn.seed if args.seed is None else args.seed
        sensor_seed, gust_seed = np.random.SeedSequence(seed).spawn(2)  # independent streams, one seed
        self.model = make_model(self.scn.model, dof=self.scn.dof)
        profile = WindProfile(np.array(self.scn.truth_altitude_m), np.array(self.scn.truth_north_mps),
                              np.array(self.scn.truth_east_mps))
        self.wind = WindTruth(profile, self.scn.turbulence, np.random.default_rng(gust_seed), shear=self.scn.shear)
        self.sensors_model = SensorSuite(self.scn.landing_point, np.random.default_rng(sensor_seed))
        self.winches = WinchPair()
        self.rx = can_codec.LineCommandReceiver()
        self.command = NEUTRAL
        self.last_valid_t_s = 0.0
        self.neutral = False
        self.t_s = 0.0
        self.k = 0
        start = StartState(self.scn.start_ned_m, math.radians(self.scn.start_heading_deg))
        pos = np.array(self.scn.start_ned_m)
        self.x = self.model.initial_state(start, self.wind.wind_ned_mps(0.0, pos), self._rho(pos))
        self.sensors = open_link(args.sensors, SYSID_SIMULATOR, COMPID_SIMULATOR)
        self.truth_link = open_link(args.truth, SYSID_SIMULATOR, COMPID_SIMULATOR) if args.truth else None
        self.bus = open_bus(CanConfig(args.can_interface, args.can_channel))
        self.rec = open_recording("truth", args.recording_id, args.rrd, args.rerun_connect)
        self.running = True
        # sample times: simulation time in lockstep; the shared monotonic clock in real time
        self.stamp_offset_s = time.monotonic() if args.realtime else 0.0
        self.say(f"scenario {self.scn.name}: {self.model.name} model, "
                 f"{'real time' if args.realtime else 'lockstep'}, seed {seed}, turbulence {self.scn.turbulence}")

    def say(self, text: str) -> None:
        print(f"[sim] {text}", flush=True)

    def _rho(self, pos_ned_m) -> float:
        return density_kgpm3(self.scn.landing_point.alt_m - float(pos_ned_m[2]))

    # ------------------------------------------------------------------ I/O

    def sample(self, truth) -> tuple:
        """This frame's sensor samples (noise drawn once per frame, so a re-send repeats them)."""
        t = self.t_s + self.stamp_offset_s
        gps = self.sensors_model.gps(t, truth) if self.k % GPS_DIVIDER == 0 else None
        return gps, self.sensors_model.radalt(t, truth), self.sensors_model.imu(t, truth)

    def send_samples(self, samples: tuple) -> None:
        gps, radalt, imu = samples
        mav = self.sensors.mav
        if gps is not None:
            codec.send_gps(mav, gps)
        codec.send_radalt(mav, radalt, RADALT_MAX_RANGE_M)
        codec.send_imu(mav, imu, int(imu.t_s * 1e3) & 0xFFFFFFFF)

    def drain_can(self, timeout_s: float, want_tag: int | None) -> bool:
        """Read the CAN frames that arrive within ``timeout_s``; each valid one becomes the command.

        Lockstep (``want_tag`` given): return True as soon as the command for that frame is in.
        Real time (``want_tag`` None): read everything until the timeout, so the newest valid
        command applies however many queued up; True if any valid one came."""
        deadline = time.monotonic() + timeout_s
        got = False
        while True:
            msg = self.bus.recv(timeout=max(deadline - time.monotonic(), 0.0))
            if msg is None:
                return got
            frame = self.rx.accept(msg)
            if frame is None:
                continue
            self.command = frame.lines
            self.last_valid_t_s = self.t_s
            got = True
            if want_tag is not None and frame.frame_tag == want_tag % can_codec.FRAME_TAG_MODULO:
                return True

    def send_truth(self, truth, flags: int) -> None:
        if self.truth_link is None:
            return
        n, e, d = (float(v) for v in truth.pos_ned_m)
        vn, ve, vd = (float(v) for v in truth.v_ned_mps)
        w = self.winches.position
        self.truth_link.mav.parafoil_sim_state_send(
            int(self.t_s * 1e6), n, e, -d, vn, ve, vd, math.degrees(float(truth.euler_rad[2])), w.left, w.right,
            self.rx.valid, self.rx.bad_crc, self.rx.stale, flags)

    def log_truth(self, truth) -> None:
        import rerun as rr

        # the samples' time base, as the flight software logs it: one timeline in both modes
        rr.set_time(TIMELINE, duration=self.t_s + self.stamp_offset_s, recording=self.rec)
        self.rec.log("/truth/position", rr.Points3D([truth.pos_ned_m.tolist()], radii=3.0, colors=[[255, 60, 60]]))
        self.rec.log("/truth/altitude_m", rr.Scalars(-float(truth.pos_ned_m[2])))
        self.rec.log("/truth/airspeed_mps", rr.Scalars(float(truth.airspeed_mps)))
        self.rec.log("/truth/winch_left", rr.Scalars(self.winches.position.left))
        self.rec.log("/truth/winch_right", rr.Scalars(self.winches.position.right))

    # ------------------------------------------------------------------ physics

    def flags(self) -> int:
        f = dialect.PARAFOIL_SIM_FLAG_WINCH_NEUTRAL if self.neutral else 0
        return f | (0 if self.args.realtime else dialect.PARAFOIL_SIM_FLAG_LOCKSTEP)

    def integrate(self) -> None:
        stale = self.t_s - self.last_valid_t_s > COMMAND_TIMEOUT_S
        if stale and not self.neutral:
            self.say(f"no valid line command for {COMMAND_TIMEOUT_S} s at t={self.t_s:.2f} s: winches to neutral")
        elif not stale and self.neutral:
            self.say(f"line commands back at t={self.t_s:.2f} s")
        self.neutral = stale
        lines = self.winches.step(NEUTRAL if stale else self.command, self.dt_s)
        pos = self.x[0:3]
        self.x = self.model.step(self.x, self.dt_s, to_sym_asym(lines), self.wind.wind_ned_mps(self.t_s, pos),
                                 self._rho(pos))
        self.t_s = (self.k + 1) * self.dt_s
        self.k += 1

    def touchdown(self, before_pos, before_t, truth) -> dict:
        """Interpolate the ground crossing between the last two frames."""
        h0, h1 = -float(before_pos[2]), -float(truth.pos_ned_m[2])
        f = h0 / (h0 - h1) if h0 != h1 else 1.0
        pos = before_pos + f * (truth.pos_ned_m - before_pos)
        vn, ve, vd = (float(v) for v in truth.v_ned_mps)
        return {"north_m": round(float(pos[0]), 3), "east_m": round(float(pos[1]), 3),
                "miss_m": round(math.hypot(float(pos[0]), float(pos[1])), 3),
                "heading_deg": round(math.degrees(float(truth.euler_rad[2])) % 360.0, 2),
                "ground_speed_mps": round(math.hypot(vn, ve), 3), "sink_mps": round(vd, 3),
                "t_s": round(before_t + f * self.dt_s, 3)}

    def truth(self):
        pos = self.x[0:3]
        return self.model.truth(self.x, to_sym_asym(self.winches.position), self.wind.wind_ned_mps(self.t_s, pos),
                                self._rho(pos))

    # ------------------------------------------------------------------ loops

    def run(self) -> dict | None:
        silent_since = time.monotonic()
        period = self.dt_s
        next_deadline = time.monotonic()
        while self.running:
            truth = self.truth()
            samples = self.sample(truth)
            self.send_samples(samples)
            if self.k % TRUTH_DIVIDER == 0:
                self.send_truth(truth, self.flags())
                if self.rec is not None:
                    self.log_truth(truth)
            if self.args.realtime:
                next_deadline += period
                self.drain_can(max(0.0, next_deadline - time.monotonic()), None)
                if self.scn.realtime_duration_s is not None and self.t_s >= self.scn.realtime_duration_s:
                    self.say(f"real-time duration {self.scn.realtime_duration_s} s reached")
                    return None
            else:
                # strict barrier: the frame is integrated only with its own command, so a flight
                # replays bit for bit however slow the machine is; samples are re-sent meanwhile
                while not self.drain_can(LOCKSTEP_RESEND_S, self.k):
                    if time.monotonic() - silent_since > FSW_SILENT_LIMIT_S:
                        raise RuntimeError(f"no line command for frame {self.k} (t={self.t_s:.2f} s) within "
                                           f"{FSW_SILENT_LIMIT_S:.0f} s: is the flight software running?")
                    self.send_samples(samples)
                silent_since = time.monotonic()
            before_pos, before_t = truth.pos_ned_m.copy(), self.t_s
            self.integrate()
            if self.x[2] >= 0.0:
                after = self.truth()
                td = self.touchdown(before_pos, before_t, after)
                self.t_s = td["t_s"]
                for _ in range(TOUCHDOWN_REPEATS):
                    self.send_truth(after, self.flags() | dialect.PARAFOIL_SIM_FLAG_TOUCHDOWN)
                self.say("touchdown " + json.dumps(td))
                return td
        return None

    def close(self) -> None:
        for closer in (self.sensors.close, self.bus.shutdown):
            try:
                closer()
            except Exception:  # noqa: BLE001
                pass
        if self.truth_link is not None:
            self.truth_link.close()
        if self.rec is not None:
            self.rec.flush()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="parafoil-sim", description="Parafoil simulator process (vehicle, wind, sensors, winches). "
                                "Also: 'parafoil-sim envelope --help', 'parafoil-sim linearize --help'.")
    p.add_argument("--scenario", default="default", help="shipped scenario name or .toml path (default %(default)s)")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--sensors", default="udpout:127.0.0.1:14600", help="sensor link URL to the flight software")
    p.add_argument("--truth", help="truth link URL to the ground station, e.g. udpout:127.0.0.1:14650")
    p.add_argument("--realtime", action="store_true", help="run on the monotonic clock instead of lockstep")
    add_bus_and_recording_arguments(p, "flight software")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["envelope"]:
        from simulator.envelope import main as envelope_main

        return envelope_main(argv[1:])
    if argv[:1] == ["linearize"]:
        from simulator.linearize import main as linearize_main

        return linearize_main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        sim = Simulator(args)
    except (scenario_mod.ScenarioError, VehicleFileError, LinkError, CanBusError, OSError, ValueError) as exc:
        print(f"parafoil-sim: {exc}", file=sys.stderr)
        return 2

    stop_on_signals(lambda: setattr(sim, "running", False))
    try:
        sim.run()
    except RuntimeError as exc:
        print(f"parafoil-sim: {exc}", file=sys.stderr)
        return 1
    finally:
        sim.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
