"""parafoil-sim: the world process. Vehicle dynamics, wind truth, sensors, winches, touchdown.

It applies only what arrives on CAN (LINE_COMMAND frames that pass the E2E checks). Links:
- ``--sensors udpout:127.0.0.1:PORT`` to the flight software (HIL_GPS at 5 Hz,
  PARAFOIL_RADALT, ATTITUDE_QUATERNION and HIL_SENSOR every 25 Hz frame);
- ``--truth udpout:127.0.0.1:PORT`` (optional) PARAFOIL_SIM_STATE for the ground station,
  and PARAFOIL_TOUCHDOWN when the vehicle lands;
- CAN in on ``--can-interface``/``--can-channel``.

Lockstep (default): after sending frame k's samples the simulator waits for the command
tagged k, re-sending the samples if the flight software is slow to answer, then integrates
one frame; it gives up after ``FSW_SILENT_LIMIT_S`` without an answer. Real time: frames on
monotonic deadlines, the newest valid command applies, and with no valid command for
``COMMAND_TIMEOUT_S`` the winches go to neutral.

Restart (``--state-dir DIR``): the simulator keeps a checkpoint of each frame's world in DIR
(simulator/checkpoint.py); killed and started again with the same arguments, it goes on from
the frame it was about to send, and a lockstep flight lands as if it had never stopped.

A campaign shot (``--campaign DIR --shot K``, simulator/campaign/hil.py): the simulator
re-draws shot K of the campaign in folder DIR from its stored config and seed and flies it:
the shot's scenario (dispersed start, wind truth, world seed) and what a scenario file cannot
carry (the dispersed vehicle parameters, sensor noise and biases, the start perturbation).
``--scenario`` may then be omitted; given, it must be the shot's own scenario (the file the
launcher uploads from, written by ``links.scenario.to_toml``) or the simulator refuses it,
naming the fields that differ. ``--seed`` is refused (the shot has its own world seed). A
missing folder, a folder without a campaign, or a shot index out of range is refused at start
(exit code 2).

Subcommands: ``parafoil-sim envelope`` draws the command domain of a vehicle (thesis Fig.
3-2); ``parafoil-sim linearize`` prints the analytical and numerical linear models (Table 5);
``parafoil-sim step-response`` plots the heading-rate step response, 6DOF against the linear
models (simulator/step_response.py).
"""

from __future__ import annotations

import argparse
import json
import math
import select
import sys
import time
from pathlib import Path

import numpy as np

from links.can import codec as can_codec
from links.can.bus import CanBusError, CanConfig, ReconnectingBus
from links.deflection import NEUTRAL
from links.faultrelay import FaultPlan
from links.mavlink.connection import COMPID_SIMULATOR, SYSID_SIMULATOR, LinkError, dialect, open_link
from links.parent import stop_with_parent
from links.process import add_bus_and_recording_arguments, int_at_least, stop_on_signals
from links.recording import TIMELINE, RecordingError, TruthFrameLog, open_recording
from links import scenario as scenario_mod
from simulator.checkpoint import Checkpoint, CheckpointError, fingerprint
from simulator.vehicles.loader import VehicleFileError
from simulator.world import Samples, World, send_samples

COMMAND_TIMEOUT_S = 0.5
"""No valid line command for this long (simulated time): winches to neutral."""
CAN_FAULT_STREAM = 7
"""The ``[faults.can]`` generator is seeded with (flight seed, this): its own stream, so the CAN
faults of a flight replay from its seed and change no other draw."""
LOCKSTEP_RESEND_MAX_S = 0.2
"""Lockstep: re-send a frame's samples after at most this long (wall) without its command."""
LOCKSTEP_RESEND_MIN_S = 0.002
"""... and after at least this long (a re-send before the answer could come is wasted)."""
LOCKSTEP_RESEND_FACTOR = 3.0
"""... else after this many times the usual answer time (its running mean): a lost datagram
costs a few answer times, not the whole LOCKSTEP_RESEND_MAX_S (20 % loss would multiply the
wall time of a flight by ten)."""


FSW_SILENT_LIMIT_S = 30.0
"""Lockstep: give up when the flight software has not answered for this long (wall)."""
START_POLL_S = 0.2
"""``--start-on-stdin``: how often the wait for the start line looks whether it was stopped (s)."""
TRUTH_DIVIDER = 5
TOUCHDOWN_REPEATS = 5
DEFAULT_SCENARIO = "default"
"""The scenario flown without --scenario (and without --campaign)."""


class ResendTimer:
    """When to re-send a lockstep frame's samples: ``LOCKSTEP_RESEND_FACTOR`` times the running
    mean of the answer times of frames answered without a re-send, within
    [LOCKSTEP_RESEND_MIN_S, LOCKSTEP_RESEND_MAX_S]. Wall time only: the flight itself does not
    depend on it (the barrier waits for each frame's own command)."""

    SMOOTHING = 0.05
    """Weight of the newest answer time in the running mean."""

    def __init__(self) -> None:
        self.mean_answer_s = LOCKSTEP_RESEND_MAX_S / LOCKSTEP_RESEND_FACTOR
        self.resends = 0
        """Frames' samples sent again (the caller counts them)."""

    @property
    def timeout_s(self) -> float:
        return min(LOCKSTEP_RESEND_MAX_S, max(LOCKSTEP_RESEND_MIN_S, LOCKSTEP_RESEND_FACTOR * self.mean_answer_s))

    def answered(self, after_s: float) -> None:
        """A frame's command came ``after_s`` (wall s) after its first send, without a re-send."""
        self.mean_answer_s += self.SMOOTHING * (after_s - self.mean_answer_s)


def campaign_shot(args: argparse.Namespace):
    """The campaign shot of ``--campaign DIR --shot K`` (simulator/campaign/hil.py:
    ``CampaignShot``), None without them. ValueError (the campaign's own errors, all
    ValueErrors) for one without the other, ``--seed`` with them, a missing folder, a shot out
    of range, or a ``--scenario`` that is not the shot's."""
    if args.campaign is None and args.shot is None:
        return None
    if args.campaign is None or args.shot is None:
        raise ValueError("--campaign DIR and --shot K go together (shot K of the campaign in folder DIR)")
    if args.seed is not None:
        raise ValueError("--seed: a campaign shot flies its own world seed (drawn from the campaign's seed and the "
                         "shot index); leave --seed out")
    from simulator.campaign.hil import check_scenario, load_shot

    shot = load_shot(args.campaign, args.shot)
    if args.scenario is not None:
        check_scenario(scenario_mod.load(args.scenario), shot)
    return shot


class Simulator:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        shot = campaign_shot(args)
        # sample times: simulation time in lockstep; the shared monotonic clock in real time
        stamp_offset_s = time.monotonic() if args.realtime else 0.0
        if shot is None:
            self.scn = scenario_mod.load(args.scenario or DEFAULT_SCENARIO)
            self.world = World(self.scn, args.seed, stamp_offset_s)
        else:
            self.scn = shot.scenario
            self.world = World(self.scn, None, stamp_offset_s, vehicle=shot.shot.vehicle,
                               sensor_noise=shot.shot.sensor_noise, sensor_bias=shot.shot.sensor_bias,
                               start_perturbation=shot.shot.start_perturbation)
        self.rx = can_codec.LineCommandReceiver()
        self.can_faults = (FaultPlan(self.scn.can_faults, np.random.default_rng([self.world.seed, CAN_FAULT_STREAM]))
                           if self.scn.can_faults.any else None)
        """``[faults.can]``: what happens to each line-command frame read (None: nothing)."""
        self.command = NEUTRAL
        self.last_valid_t_s = 0.0
        self.neutral = False
        self.resend = ResendTimer()
        self.sensors = open_link(args.sensors, SYSID_SIMULATOR, COMPID_SIMULATOR)
        self.truth_link = open_link(args.truth, SYSID_SIMULATOR, COMPID_SIMULATOR) if args.truth else None
        self.bus = ReconnectingBus(CanConfig(args.can_interface, args.can_channel), self.say)
        self.checkpoint = None
        """``--state-dir``: the checkpoint written before each frame (simulator/checkpoint.py)."""
        self.rec = None
        try:
            self.rec = open_recording("truth", args.recording_id, args.rrd, args.rerun_connect)
        except RecordingError:  # the links and the bus are open: closed now, not by the collector at exit
            self.close()
            raise
        self.truth_log: TruthFrameLog | None = None
        self.running = True
        if args.state_dir:
            Path(args.state_dir).mkdir(parents=True, exist_ok=True)
            self.checkpoint = Checkpoint(Path(args.state_dir), fingerprint(
                scenario_mod.to_toml(self.scn), self.world.seed, args.campaign, args.shot, args.realtime))
        if shot is not None:
            self.say(f"campaign {shot.campaign.config_name} seed {shot.campaign.seed} shot {shot.shot.index} "
                     f"({shot.campaign_dir})")
            for name in shot.changed_inputs():
                self.say(f"warning: the {name} file changed since the campaign ran; the shot may differ from its row")
        self.say(f"scenario {self.scn.name}: {self.world.model.name} model, "
                 f"{'real time' if args.realtime else 'lockstep'}, seed {self.world.seed}, "
                 f"turbulence {self.scn.turbulence}")
        if self.checkpoint is not None and (state := self.checkpoint.load()) is not None:
            self.resume(state)

    def resume(self, state: dict) -> None:
        """Go on from a checkpoint: the frame it was written before is sent again (in real time
        on the monotonic clock of now, :meth:`run`: the world stood still while the simulator
        was down)."""
        self.world.restore_state(state["world"])
        self.rx, self.can_faults = state["rx"], state["can_faults"]
        self.command, self.last_valid_t_s, self.neutral = state["command"], state["last_valid_t_s"], state["neutral"]
        self.say(f"resumed from {self.checkpoint.path} at frame {self.world.k} (t={self.t_s:.2f} s, "
                 f"h={-float(self.world.x[2]):.0f} m)")

    def save_checkpoint(self) -> None:
        """The world of the frame about to be sent (``--state-dir``; simulator/checkpoint.py)."""
        if self.checkpoint is not None:
            self.checkpoint.save(self.world.k, {"world": self.world.dynamic_state(), "rx": self.rx, "can_faults": self.can_faults,
                                  "command": self.command, "last_valid_t_s": self.last_valid_t_s,
                                  "neutral": self.neutral})

    @property
    def t_s(self) -> float:
        return self.world.t_s

    def say(self, text: str) -> None:
        print(f"[sim] {text}", flush=True)

    # ------------------------------------------------------------------ I/O

    def send_samples(self, samples: Samples) -> None:
        send_samples(self.sensors, samples)

    def drain_can(self, timeout_s: float, want_tag: int | None) -> bool:
        """Read the CAN frames that arrive within ``timeout_s``; each valid one becomes the command.

        Lockstep (``want_tag`` given): return True as soon as the command for that frame is in;
        only that frame's command applies (a late answer to an earlier frame does not).
        Real time (``want_tag`` None): read everything until the timeout, so the newest valid
        command applies however many queued up; True if any valid one came."""
        deadline = time.monotonic() + timeout_s
        got = False
        while True:
            msg = self.bus.recv(timeout=max(deadline - time.monotonic(), 0.0))
            if msg is None:
                return got
            for msg in self._through_can_faults(msg):
                frame = self.rx.accept(msg)
                if frame is None:
                    continue
                if want_tag is not None and frame.frame_tag != want_tag % can_codec.FRAME_TAG_MODULO:
                    continue
                self.command = frame.lines
                self.last_valid_t_s = self.t_s
                got = True
                if want_tag is not None:
                    return True

    def _through_can_faults(self, msg) -> list:
        """``msg`` as ``[faults.can]`` delivers it: dropped, doubled, held back behind the next
        frame (then its counter is stale) or with a bit flipped (then its CRC fails)."""
        if self.can_faults is None:
            return [msg]
        return [type(msg)(arbitration_id=msg.arbitration_id, data=data, is_extended_id=msg.is_extended_id)
                for _, data in self.can_faults.apply(bytes(msg.data), 0.0)]

    def send_truth(self, truth, flags: int) -> None:
        if self.truth_link is None:
            return
        n, e, d = (float(v) for v in truth.pos_ned_m)
        vn, ve, vd = (float(v) for v in truth.v_ned_mps)
        w = self.world.winches.position
        self.truth_link.mav.parafoil_sim_state_send(
            int(self.t_s * 1e6), n, e, -d, vn, ve, vd, math.degrees(float(truth.euler_rad[2])), w.left, w.right,
            self.rx.valid, self.rx.bad_crc, self.rx.stale, flags)

    def log_truth(self, truth) -> None:
        import rerun as rr

        # the samples' time base, as the flight software logs it: one timeline in both modes
        t_s = self.t_s + self.world.stamp_offset_s
        rr.set_time(TIMELINE, duration=t_s, recording=self.rec)
        if self.truth_log is None:
            self.truth_log = TruthFrameLog(self.rec)
        self.truth_log.log(t_s, truth, self.world.winches.position, self.world.wind_now_ned_mps())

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
        self.world.step(self.command, neutral=stale)

    # ------------------------------------------------------------------ loops

    def wait_for_start(self) -> bool:
        """``--start-on-stdin``: True once a line comes on stdin; False on end of input or when
        stopped (SIGTERM, SIGINT) meanwhile."""
        while self.running:
            if select.select([sys.stdin], [], [], START_POLL_S)[0]:
                return bool(sys.stdin.readline())
        return False

    def run(self) -> dict | None:
        self.world.warm_up()
        if self.args.start_on_stdin and not self.wait_for_start():
            self.say("stopped before the first frame")
            return None
        if self.args.realtime:  # the clock starts now, at the world's time (0, or a checkpoint's)
            self.world.stamp_offset_s = time.monotonic() - self.world.t_s
        silent_since = time.monotonic()
        period = self.world.dt_s
        next_deadline = time.monotonic()
        world = self.world  # (after a resume: the checkpoint's)
        while self.running:
            self.save_checkpoint()
            truth = world.truth()
            samples = world.samples(truth)
            self.send_samples(samples)
            if world.k % TRUTH_DIVIDER == 0:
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
                sent_at, resent = time.monotonic(), False
                while self.running and not self.drain_can(self.resend.timeout_s, world.k):
                    if time.monotonic() - silent_since > FSW_SILENT_LIMIT_S:
                        raise RuntimeError(f"no line command for frame {world.k} (t={self.t_s:.2f} s) within "
                                           f"{FSW_SILENT_LIMIT_S:.0f} s: is the flight software running?")
                    self.send_samples(samples)
                    resent = True
                    self.resend.resends += 1
                if not self.running:  # stopped (SIGTERM, SIGINT) while waiting for the command
                    return None
                silent_since = time.monotonic()
                if not resent:
                    self.resend.answered(silent_since - sent_at)
            before_pos, before_t = truth.pos_ned_m.copy(), self.t_s
            self.integrate()
            if world.on_ground:
                after = world.truth()
                td = world.touchdown(before_pos, before_t, after)
                world.t_s = td["t_s"]
                for _ in range(TOUCHDOWN_REPEATS):
                    self.send_truth(after, self.flags() | dialect.PARAFOIL_SIM_FLAG_TOUCHDOWN)
                    if self.truth_link is not None:
                        self.truth_link.mav.parafoil_touchdown_send(
                            td["t_s"], td["north_m"], td["east_m"], td["miss_m"], td["heading_deg"],
                            td["ground_speed_mps"], td["sink_mps"])
                self.say("touchdown " + json.dumps(td))
                if self.checkpoint is not None:
                    self.checkpoint.clear()
                if not self.args.realtime:
                    self.say(f"lockstep: {self.resend.resends} re-sends, answers in {self.resend.mean_answer_s * 1e3:.1f} ms "
                             f"on average (re-send after {self.resend.timeout_s * 1e3:.1f} ms)")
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
        if self.checkpoint is not None:
            self.checkpoint.close()
        if self.rec is not None:
            self.rec.flush()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="parafoil-sim", description="Parafoil simulator process (vehicle, wind, sensors, winches). "
                                "Also: 'parafoil-sim envelope --help', 'parafoil-sim linearize --help', "
                                "'parafoil-sim step-response --help', 'parafoil-sim hdr-lut --help', "
                                "'parafoil-sim tracker-model --help'.")
    p.add_argument("--scenario", help=f"shipped scenario name or .toml path (default {DEFAULT_SCENARIO}; with "
                   "--campaign the shot's own, and a file given must be that one)")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--campaign", metavar="DIR", help="fly a shot of the Monte Carlo campaign in this folder "
                   "(parafoil-mc run --out DIR): its dispersed scenario, vehicle, sensors and start; with --shot")
    p.add_argument("--shot", type=int_at_least(0), metavar="K", help="the shot index within --campaign (0 to shots - 1)")
    p.add_argument("--sensors", default="udpout:127.0.0.1:14600", help="sensor link URL to the flight software")
    p.add_argument("--truth", help="truth link URL to the ground station, e.g. udpout:127.0.0.1:14650")
    p.add_argument("--realtime", action="store_true", help="run on the monotonic clock instead of lockstep")
    p.add_argument("--start-on-stdin", action="store_true", help="start up (scenario, model, compiled kernels), "
                   "then wait for a line on stdin before the first frame (the launcher starts the simulator while "
                   "the flight software starts, and lets it fly once the uploads are in); end of input: no flight")
    p.add_argument("--state-dir", metavar="DIR", help="keep a checkpoint of each frame here; started again with the "
                   "same arguments after being killed, the simulator goes on from it (simulator/checkpoint.py)")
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
    if argv[:1] == ["step-response"]:
        from simulator.step_response import main as step_response_main

        return step_response_main(argv[1:])
    if argv[:1] == ["hdr-lut"]:
        from simulator.hdr_lut import main as hdr_lut_main

        return hdr_lut_main(argv[1:])
    if argv[:1] == ["tracker-model"]:
        from simulator.tracker_model import main as tracker_model_main

        return tracker_model_main(argv[1:])
    args = build_parser().parse_args(argv)
    stop_with_parent()
    try:
        sim = Simulator(args)
    except (scenario_mod.ScenarioError, VehicleFileError, CheckpointError, LinkError, CanBusError, OSError, ValueError) as exc:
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
