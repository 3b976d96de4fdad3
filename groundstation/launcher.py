"""``parafoil-gcs launch``: start the CAN hub, the flight software and the simulator as separate
processes on loopback, upload the scenario's landing point, wind table and no-fly zones (signed), follow
telemetry to touchdown, print and write the summary, and stop every process it started,
whatever happens.

Bad input is refused before anything starts (exit code 2): the scenario, the seed, the key
file, the rerun viewer URL, and every output (``--summary``, ``--plot``, ``--rrd`` need an
existing folder; ``--keep-logs DIR`` is created). The scenario's ``[gnc]`` table goes to the
flight software as a ``--gnc`` file in the work folder; only the flight software knows its
keys, so a refused table stops it at start and the launcher reports its message, naming the
scenario file and the key (exit code 2). The logs are kept (``--keep-logs``) whatever happens.

``--sim-campaign DIR --sim-shot K`` are passed on to the simulator as ``--campaign DIR --shot K``
(it flies shot K of that Monte Carlo campaign: simulator/campaign/hil.py) without being
interpreted here: the launcher checks only that DIR is a folder, that both are given, and that
``--seed`` is not (the shot has its own world seed); ``--scenario`` must be the shot's scenario
file, which the simulator checks. A simulator that refuses its input at start (exit code 2) is
reported as bad input (exit code 2), with its message.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from typing import Any
from pathlib import Path

from links.can.bus import hub_channel
from links.mavlink.connection import (COMPID_FSW, COMPID_GCS_LAUNCHER, SYSID_GCS, SYSID_VEHICLE, LinkError, StatusTexts,
                                      dialect, generate_key, open_link, read_key, sign_ground_session, write_key)
from links.faultrelay import UdpRelay
from links.fence import fence_items
from links.mavlink.tlog import TelemetryLog
from links.mavlink.transfer import FenceKind, MissionKind, UploadError, WindTableKind, upload
from links.messages import REFUSAL_REASONS
from links.parent import PARENT_PID_ENV
from links.recording import RecordingError, check_output_file, check_viewer_url, write_blueprint_part
from links import scenario as scenario_mod

HUB_START_TIMEOUT_S = 15.0
FSW_START_TIMEOUT_S = 20.0
PROGRESS_PERIOD_S = 2.0
STOP_GRACE_S = 5.0
RESTARTS_MAX = 3
"""The supervisor starts a process that stopped during the flight again at most this often."""
PROCESS_NAMES = {"hub": "CAN hub", "fsw": "flight software", "sim": "simulator"}
SUPERVISED = ("hub", "fsw", "sim")
"""The processes the supervisor starts again (and ``[faults] kill_<name>_below_m`` may kill)."""
RECORDED = ("fsw", "sim")
"""The processes that write rerun parts (``<name>.rrd``, then ``<name>.restart<n>.rrd``)."""


class LaunchError(RuntimeError):
    pass


class LaunchInputError(LaunchError):
    """Bad input found once processes run (the flight software refused the scenario's [gnc], the
    simulator refused its input, e.g. a campaign shot out of range)."""


def free_ports(count: int, kind: int = socket.SOCK_DGRAM) -> list[int]:
    """``count`` different ports on 127.0.0.1 that are free now (the OS picks them). All are held
    until the last is picked: ports taken one by one, each socket closed before the next bind,
    can come back equal, and two processes then contend for one port."""
    sockets = [socket.socket(socket.AF_INET, kind) for _ in range(count)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """A port on 127.0.0.1 that is free now (the OS picks it); several at once: :func:`free_ports`."""
    return free_ports(1, kind)[0]


@dataclass
class Processes:
    procs: dict[str, subprocess.Popen] = field(default_factory=dict)
    cpus: set[int] | None = None
    """CPUs the processes are pinned to (None: wherever the OS puts them)."""

    def start(self, name: str, argv: list[str], log_dir: Path, again: bool = False,
              stdin_pipe: bool = False) -> subprocess.Popen:
        """Start ``argv`` as process ``name``, its output to ``name.log`` (appended to ``again``:
        a restart); ``stdin_pipe``: its stdin a pipe from here (else nothing)."""
        log = open(log_dir / f"{name}.log", "a" if again else "w")
        env = dict(os.environ, PYTHONUNBUFFERED="1", RERUN_ANALYTICS="false", **{PARENT_PID_ENV: str(os.getpid())})
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.PIPE if stdin_pipe else subprocess.DEVNULL, env=env)
        self.procs[name] = proc
        if self.cpus:
            try:
                os.sched_setaffinity(proc.pid, self.cpus)
            except OSError:  # it may already have exited; start-up failures are reported by the caller
                pass
        return proc

    def stop_all(self) -> None:
        """Stop the processes in reverse start order, each before the next (the simulator and
        the flight software let go of the CAN hub before the hub stops)."""
        deadline = time.monotonic() + STOP_GRACE_S
        for proc in reversed(list(self.procs.values())):
            if proc.stdin is not None:  # a simulator still waiting for its start line reads the end of input
                try:
                    proc.stdin.close()
                except OSError:
                    pass
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def lockstep_cpus(spec: str | None, realtime: bool) -> set[int] | None:
    """CPUs for the three processes: ``spec`` is a comma list or ``all``; by default a lockstep
    flight runs on the last CPU and a real-time one is not pinned.

    Lockstep is a strict relay (simulator, flight software, CAN hub, simulator: one computes
    at a time), so one CPU is enough, and on it each hand-over is a context switch instead of
    a wake-up on another CPU: measured on the 2-core machine, 42-45 sim s per wall s unpinned
    against 52-54 pinned (tests/benchmarks/test_bench_lockstep.py)."""
    if spec == "all" or (spec is None and realtime):
        return None
    allowed = os.sched_getaffinity(0)
    if spec is None:
        return {max(allowed)}
    try:
        cpus = {int(part) for part in spec.split(",")}
    except ValueError:
        raise LaunchError(f"--cpus {spec!r}: expected a comma list of CPU numbers or 'all'") from None
    if not cpus <= allowed:
        raise LaunchError(f"--cpus {spec!r}: this process may use CPUs {sorted(allowed)} only")
    return cpus


def wait_for_tcp(port: int, timeout_s: float, proc: subprocess.Popen, what: str) -> None:
    """Return once ``what`` (started as ``proc``) accepts TCP connections on 127.0.0.1:port."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise LaunchError(f"{what} exited at start (code {proc.returncode})")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.05)
    raise LaunchError(f"{what} did not listen on 127.0.0.1:{port} within {timeout_s:.0f} s")


def _tail(path: Path, lines: int = 8) -> str:
    try:
        return "\n".join(path.read_text().splitlines()[-lines:])
    except OSError:
        return ""


def check_inputs(args: argparse.Namespace) -> None:
    """Refuse bad input before anything starts (ScenarioError, RecordingError, LinkError, naming
    the option and the value); creates the ``--keep-logs`` folder."""
    if args.seed is not None:
        scenario_mod.check_seed(args.seed, "--seed")
    if (args.sim_campaign is None) != (args.sim_shot is None):
        raise LaunchError("--sim-campaign DIR and --sim-shot K go together (shot K of the campaign in folder DIR)")
    if args.sim_campaign is not None:
        if not Path(args.sim_campaign).is_dir():
            raise LaunchError(f"--sim-campaign {args.sim_campaign}: no such folder")
        if args.seed is not None:
            raise LaunchError("--seed and --sim-campaign: a campaign shot flies its own world seed; leave --seed out")
    if args.key:
        read_key(Path(args.key))
    if args.rerun_connect:
        check_viewer_url(args.rerun_connect)
    for option, path in (("--summary", args.summary), ("--plot", args.plot), ("--rrd", args.rrd),
                         ("--tlog", args.tlog)):
        if path:
            check_output_file(path, option)
    if args.keep_logs:
        folder = Path(args.keep_logs)
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except FileExistsError:
            raise RecordingError(f"--keep-logs {folder}: is a file, expected a folder") from None
        except OSError as exc:
            raise RecordingError(f"--keep-logs {folder}: cannot create the folder: {exc.strerror}") from None
        if not os.access(folder, os.W_OK | os.X_OK):
            raise RecordingError(f"--keep-logs {folder}: the folder is not writable")


def keep_logs(folder: Path, work: Path, names) -> None:
    """Copy the processes' logs into ``folder``; a failure is said, it does not end the launch."""
    for name in names:
        try:
            shutil.copy(work / f"{name}.log", folder / f"{name}.log")
        except OSError as exc:
            print(f"parafoil-gcs launch: --keep-logs {folder}: could not copy {name}.log: {exc.strerror}",
                  file=sys.stderr)


class LaunchStopped(Exception):
    """The launcher was sent SIGTERM, SIGHUP or SIGINT: it unwinds, and
    its ``finally`` stops every process it started."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)
"""Signals that stop a launch (a CI timeout, a closed terminal, Ctrl-C). SIGINT is handled here
too, not left to KeyboardInterrupt: a launcher started in the background by a shell inherits
SIGINT ignored, and ``kill -INT PID`` must stop it all the same."""


def _stop_launch(signum: int, _frame) -> None:
    for sig in STOP_SIGNALS:  # once: the processes' stop is not interrupted by the next
        signal.signal(sig, signal.SIG_IGN)
    raise LaunchStopped(signum)


def launch(args: argparse.Namespace) -> int:
    """``parafoil-gcs launch``: its processes are stopped however it ends: on return, on an
    error, on SIGTERM, SIGHUP or SIGINT to it alone (exit 128 + the signal) and, since each of
    them asks for SIGTERM when its parent dies (``links.parent.stop_with_parent``), on SIGKILL."""
    previous = {sig: signal.signal(sig, _stop_launch) for sig in STOP_SIGNALS}
    try:
        return _launch(args)
    except LaunchStopped as exc:
        print(f"parafoil-gcs launch: stopped by {exc}; the processes it started are stopped", file=sys.stderr)
        return 128 + exc.signum
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _launch(args: argparse.Namespace) -> int:
    try:
        scn = scenario_mod.load(args.scenario)
        check_inputs(args)
        cpus = lockstep_cpus(args.cpus, args.realtime)
    except (scenario_mod.ScenarioError, RecordingError, LinkError, LaunchError) as exc:
        print(f"parafoil-gcs launch: {exc}", file=sys.stderr)
        return 2
    procs = Processes(cpus=cpus)
    with tempfile.TemporaryDirectory(prefix="parafoil-launch-") as tmp:
        work = Path(tmp)
        try:
            return _fly(args, scn, work, procs)
        except LaunchInputError as exc:
            print(f"parafoil-gcs launch: {exc}", file=sys.stderr)
            return 2
        except (LaunchError, LinkError, UploadError) as exc:
            print(f"parafoil-gcs launch: {exc}", file=sys.stderr)
            for name in procs.procs:
                tail = _tail(work / f"{name}.log")
                if tail:
                    print(f"--- {name} log (last lines) ---\n{tail}", file=sys.stderr)
            return 1
        finally:
            for sig in STOP_SIGNALS:  # the stop itself is not cut short (launch restores the handlers)
                signal.signal(sig, signal.SIG_IGN)
            procs.stop_all()
            if args.keep_logs:
                keep_logs(Path(args.keep_logs), work, procs.procs)


def _said_at_start(log: Path, prog: str) -> str:
    """The one-line error a process printed before it stopped (``prog: ...``), or ""."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    said = [line for line in lines if line.startswith(f"{prog}: ")]
    return said[-1].removeprefix(f"{prog}: ") if said else ""


def _fly(args: argparse.Namespace, scn, work: Path, procs: Processes) -> int:
    """One launched flight: start the processes, upload, follow to touchdown, report."""
    flight = _Flight(args, scn, work, procs)
    try:
        flight.start_hub_and_fsw()
        flight.upload_mission()
        flight.release_simulator()
        flight.follow()
    finally:
        flight.stop_relays()
    summary = flight.summary()
    _write_outputs(args, scn, work, flight.tm, summary)
    if flight.tm.touchdown is None and not (args.realtime and scn.realtime_duration_s):
        print("parafoil-gcs launch: the flight ended without a touchdown", file=sys.stderr)
        return 1
    return 0


class _Flight:
    """The launcher's side of one flight: ports, key, processes and ground links, in order."""

    def __init__(self, args: argparse.Namespace, scn, work: Path, procs: Processes) -> None:
        self.args, self.scn, self.work, self.procs = args, scn, work, procs
        self.say = (lambda text: None) if args.quiet else (lambda text: print(text, flush=True))
        self.hub_port = args.hub_port or free_port(socket.SOCK_STREAM)
        udp = free_ports(5)  # sensors, truth, ground and the two relays' inner ports: all different
        self.sensor_port, self.truth_port = args.sensor_port or udp[0], udp[1]
        self.ground_port = args.ground_port or udp[2]
        """The ground port users attach to (the fault relay's when [faults.ground_link] asks for one)."""
        seed = args.seed if args.seed is not None else scn.seed
        self.relays: dict[str, UdpRelay] = {}
        """[faults.<link>]: the relay in that link (links/faultrelay.py), keyed by link."""
        self.sim_sensor_port = self.fsw_ground_port = None
        if scn.sensor_link_faults.any:  # the simulator sends to the relay, the relay to the fsw
            self.sim_sensor_port = udp[3]
            self.relays["sensor_link"] = UdpRelay(self.sim_sensor_port, self.sensor_port, scn.sensor_link_faults,
                                                  scn.sensor_link_faults, seed)
        if scn.ground_link_faults.any:  # the fsw listens behind the relay, the ground talks to the relay
            self.fsw_ground_port = udp[4]
            self.relays["ground_link"] = UdpRelay(self.ground_port, self.fsw_ground_port, scn.ground_link_faults,
                                                  scn.ground_link_faults, seed + 1)
        for relay in self.relays.values():
            relay.start()
        self.key_path = Path(args.key) if args.key else work / "flight.key"
        if not args.key:
            write_key(self.key_path, generate_key())
        self.recording_id = str(uuid.uuid4())
        self.channel = hub_channel(self.hub_port)
        self.clock = ["--realtime"] if args.realtime else []
        self.tm = Telemetry(self.say)
        self.argv: dict[str, list[str]] = {}
        """How the supervised processes (``hub``, ``fsw``, ``sim``) were started, without their
        rerun arguments: a restart starts them so again (:meth:`_start`)."""
        self.killed_at_m: dict[str, float] = {}
        """Process name -> height (m) at which ``[faults] kill_*_below_m`` killed it."""
        self.restarts: list[dict[str, Any]] = []
        """Each restart by the supervisor: the process, its exit code, and the height (m) then."""
        self.stalls: list[dict[str, Any]] = []
        """Each ``[faults] fsw_stalls`` stop made: flight time (s) and duration (s)."""
        self.tlog: TelemetryLog | None = None
        """``--tlog``: the ground link's telemetry log."""
        self.stalled_until: float | None = None
        """Wall time (monotonic s) at which the stopped flight software is let go on."""

    def _rerun_args(self, part: str) -> list[str]:
        a = self.args
        return ((["--rrd", str(self.work / part)] if a.rrd else [])
                + (["--rerun-connect", a.rerun_connect] if a.rerun_connect else [])
                + ["--recording-id", self.recording_id])

    def _start(self, name: str, again: bool = False, held: bool = False) -> subprocess.Popen:
        """Start process ``name`` from :attr:`argv`; the fsw and the simulator with their rerun
        arguments, a restarted one into a part of its own (``fsw.restart1.rrd``: the first
        part is not overwritten, and the merge takes every part). ``held``: the simulator
        starts up and waits for :meth:`release_simulator` (``--start-on-stdin``)."""
        argv = self.argv[name]
        if name in RECORDED:
            n = sum(r["process"] == name for r in self.restarts)
            argv = argv + self._rerun_args(f"{name}.restart{n + 1}.rrd" if again else f"{name}.rrd")
        if held:
            argv = argv + ["--start-on-stdin"]
        return self.procs.start(name, argv, self.work, again=again, stdin_pipe=held)

    def start_hub_and_fsw(self) -> None:
        """The CAN hub, then the flight software (and the simulator, held, starting up beside it),
        until the flight software's first heartbeat on the signed ground link."""
        py, work, scn = sys.executable, self.work, self.scn
        gnc_args: list[str] = []
        gnc_path = work / "gnc.toml"
        if scn.gnc:
            gnc_path.write_text(scenario_mod.gnc_toml(scn))
            gnc_args = ["--gnc", str(gnc_path)]
        self.argv["hub"] = [py, "-m", "links.can.hub", "--port", str(self.hub_port)]
        hub = self._start("hub")
        wait_for_tcp(self.hub_port, HUB_START_TIMEOUT_S, hub, "the CAN hub")
        self.truth = open_link(f"udpin:127.0.0.1:{self.truth_port}", SYSID_GCS, COMPID_GCS_LAUNCHER)
        self.argv["fsw"] = [
            py, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{self.sensor_port}",
            "--ground", f"udpin:127.0.0.1:{self.fsw_ground_port or self.ground_port}",
            "--key", str(self.key_path), "--state-dir", str(work / "state"), "--can-channel", self.channel, *self.clock,
            *gnc_args]
        fsw = self._start("fsw")
        self.start_simulator()  # its start-up (imports, model, kernels) beside the fsw's, held until released
        self.gcs = gcs = open_link(f"udpout:127.0.0.1:{self.ground_port}", SYSID_GCS, COMPID_GCS_LAUNCHER)
        if self.args.tlog:
            self.tlog = TelemetryLog(gcs, self.args.tlog)
        sign_ground_session(gcs, read_key(self.key_path))
        deadline = time.monotonic() + FSW_START_TIMEOUT_S
        while gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2) is None:
            self._heartbeat()
            if fsw.poll() is not None:
                said = _said_at_start(work / "fsw.log", "parafoil-fsw")
                if gnc_args and said.startswith(f"{gnc_path}: "):
                    raise LaunchInputError(f"{scn.path}: the flight software refused the [gnc] table: "
                                           f"{said.removeprefix(f'{gnc_path}: ')}")
                raise LaunchError(f"the flight software exited at start (code {fsw.returncode})"
                                  + (f": {said}" if said else ""))
            if time.monotonic() > deadline:
                raise LaunchError(f"no heartbeat from the flight software within {FSW_START_TIMEOUT_S:.0f} s")

    def stop_relays(self) -> None:
        for relay in self.relays.values():
            relay.stop()
        if self.tlog is not None:
            self.tlog.close()

    @property
    def fsw(self) -> subprocess.Popen:
        return self.procs.procs["fsw"]

    @property
    def sim(self) -> subprocess.Popen:
        return self.procs.procs["sim"]

    def _inject_kills(self, state) -> None:
        """``[faults] kill_<process>_below_m``: SIGKILL that process once, at that height."""
        for name in SUPERVISED:
            below = getattr(self.scn, f"kill_{name}_below_m")
            if below is None or name in self.killed_at_m or state is None or state.altitude_m > below:
                continue
            self.killed_at_m[name] = round(state.altitude_m, 1)
            proc = self.procs.procs[name]
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            self.say(f"  fault: {PROCESS_NAMES[name]} killed (SIGKILL) at {state.altitude_m:.0f} m")

    def _inject_stalls(self, state) -> None:
        """``[faults] fsw_stalls``: SIGSTOP the flight software at each row's flight time, SIGCONT
        it that long (wall s) later; the loop never waits for it."""
        now = time.monotonic()
        if self.stalled_until is not None and now >= self.stalled_until:
            self.fsw.send_signal(signal.SIGCONT)
            self.stalled_until = None
        if self.stalled_until is not None or state is None or len(self.stalls) >= len(self.scn.fsw_stalls):
            return
        at_s, duration_s = self.scn.fsw_stalls[len(self.stalls)]
        if state.time_usec / 1e6 >= at_s and self.fsw.poll() is None:
            self.fsw.send_signal(signal.SIGSTOP)
            self.stalled_until = now + duration_s
            self.stalls.append({"t_s": round(state.time_usec / 1e6, 2), "duration_s": duration_s})
            self.say(f"  fault: flight software stopped (SIGSTOP) for {duration_s:g} s at t={at_s:g} s")

    def _supervise(self) -> None:
        """The supervisor: the CAN hub or the flight software stopped during the flight, or the
        simulator killed by a signal (its own exit is the flight's end), is started again with
        the same arguments (the fsw's store brings back its uploads and its flight, the
        simulator's checkpoint its world; both ends of the bus reconnect by themselves), at
        most RESTARTS_MAX times each."""
        for name in SUPERVISED:
            proc = self.procs.procs[name]
            if proc.poll() is None or (name == "sim" and proc.returncode >= 0):
                continue
            before = sum(r["process"] == name for r in self.restarts)
            if before >= RESTARTS_MAX:
                raise LaunchError(f"the {PROCESS_NAMES[name]} stopped during the flight (code {proc.returncode}) "
                                  f"and has been restarted {RESTARTS_MAX} times already")
            self._start(name, again=True)
            height = self.tm.state.altitude_m if self.tm.state is not None else None
            self.restarts.append({"process": name, "code": proc.returncode,
                                  "altitude_m": None if height is None else round(height, 1)})
            self.say(f"  the {PROCESS_NAMES[name]} stopped (code {proc.returncode}); restarted")

    def _heartbeat(self) -> None:
        self.gcs.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0,
                                    dialect.MAV_STATE_ACTIVE)

    def upload_mission(self) -> None:
        """The landing point, then the wind table, then the scenario's no-fly zones if it has any,
        each acknowledged (signed ground link)."""
        scn, target = self.scn, (SYSID_VEHICLE, COMPID_FSW)
        self.lp_result = upload(self.gcs, MissionKind(), target, 0, [scn.landing_point])
        self.wind_result = upload(self.gcs, WindTableKind(), target, scn.wind_table_version, list(scn.wind_table))
        self.say(f"landing point and wind table v{scn.wind_table_version} uploaded "
                 f"({self.lp_result.round_trip_s * 1e3:.1f} ms, {self.wind_result.round_trip_s * 1e3:.1f} ms)")
        self.fence_result = None
        if scn.no_fly_zones_ne_m:
            self.fence_result = upload(self.gcs, FenceKind(), target, 0, fence_items(scn.fence))
            self.say(f"fence of {len(scn.no_fly_zones_ne_m)} no-fly zones uploaded "
                     f"({self.fence_result.round_trip_s * 1e3:.1f} ms)")

    def start_simulator(self) -> None:
        """The simulator started, held: it starts up beside the flight software and flies when
        :meth:`release_simulator` says so (``--start-on-stdin``)."""
        argv = [sys.executable, "-m", "simulator.app", "--scenario", str(self.scn.path),
                "--sensors", f"udpout:127.0.0.1:{self.sim_sensor_port or self.sensor_port}",
                "--truth", f"udpout:127.0.0.1:{self.truth_port}", "--state-dir", str(self.work / "sim_state"),
                "--can-channel", self.channel, *self.clock]
        if self.args.seed is not None:
            argv += ["--seed", str(self.args.seed)]
        if self.args.sim_campaign is not None:
            argv += ["--campaign", str(self.args.sim_campaign), "--shot", str(self.args.sim_shot)]
        self.argv["sim"] = argv
        self._start("sim", held=True)

    def release_simulator(self) -> None:
        """The uploads are in: the held simulator flies (it may have refused its input and
        exited meanwhile: :meth:`follow` reports that)."""
        self.started = time.monotonic()
        try:
            self.sim.stdin.write(b"go\n")
            self.sim.stdin.close()
        except OSError:  # BrokenPipeError: it exited
            pass
        self.say(f"flying scenario {self.scn.name} ({'real time' if self.args.realtime else 'lockstep'}); ports: "
                 f"sensors {self.sensor_port}, ground {self.ground_port} (attach with "
                 f"udpout:127.0.0.1:{self.ground_port}), CAN hub {self.hub_port}")

    def follow(self) -> None:
        """Telemetry until the simulator ends (touchdown or its duration), then the last books;
        stops every process."""
        tm, last_progress, last_hb = self.tm, 0.0, 0.0
        while True:
            now = time.monotonic()
            if now - last_hb > 1.0:
                self._heartbeat()
                last_hb = now
            tm.drain(self.gcs, self.truth)
            state = tm.state
            if now - last_progress > PROGRESS_PERIOD_S and state is not None:
                last_progress = now
                self.say(f"  t {state.time_usec / 1e6:6.1f} s  alt {state.altitude_m:7.1f} m  "
                         f"pos ({state.north_m:7.1f}, {state.east_m:7.1f}) m")
            if self.sim.poll() is not None and self.sim.returncode >= 0:
                break  # touchdown, its duration, or a failure of its own (not a kill: restarted below)
            self._inject_kills(state)
            self._inject_stalls(state)
            self._supervise()
            if now - self.started > self.args.timeout:
                raise LaunchError(f"no touchdown within {self.args.timeout:.0f} s of wall time")
            time.sleep(0.01)
        if self.stalled_until is not None:  # the flight ended during a stall: let it send its books
            self.fsw.send_signal(signal.SIGCONT)
            self.stalled_until = None
        self.wall_s = time.monotonic() - self.started
        self.flight_wall_s = time.monotonic() - (tm.flying_since or self.started)
        end = time.monotonic() + 0.3  # what the processes sent last
        while time.monotonic() < end:
            time.sleep(0.05)
            tm.drain(self.gcs, self.truth)
        if self.fsw.poll() is None:  # stopped first, it sends its final books (exact in real time too)
            self.fsw.send_signal(signal.SIGTERM)
            end = time.monotonic() + STOP_GRACE_S
            while self.fsw.poll() is None and time.monotonic() < end:
                time.sleep(0.05)
                tm.drain(self.gcs, self.truth)
            tm.drain(self.gcs, self.truth)
        self.procs.stop_all()
        if self.sim.returncode != 0:
            said = _said_at_start(self.work / "sim.log", "parafoil-sim")
            if self.sim.returncode == 2 and tm.state is None:  # refused its input before the first frame
                raise LaunchInputError("the simulator refused its input" + (f": {said}" if said else ""))
            raise LaunchError(f"the simulator failed (code {self.sim.returncode})" + (f": {said}" if said else ""))

    def summary(self) -> dict[str, Any]:
        """The flight's summary (JSON-ready): touchdown, frame and task books, integrity, uploads."""
        books, state, tm = self.tm.books, self.tm.state, self.tm
        status, integrity = books.status, books.integrity
        if status is None:
            raise LaunchError("no status telemetry from the flight software")
        summary = {
            "scenario": self.scn.name,
            "mode": "realtime" if self.args.realtime else "lockstep",
            "landed": tm.touchdown is not None,
            "touchdown": tm.touchdown,
            "frames": frames_summary(status, integrity),
            "tasks": {name: task_summary(t) for name, t in books.timing.items()},
            "integrity": integrity_summary(integrity) if integrity else None,
            "wind_table": {"version": status.wind_table_version, "layers": status.wind_table_layers},
            "uploads_ms": {"landing_point": round(self.lp_result.round_trip_s * 1e3, 2),
                           "wind_table": round(self.wind_result.round_trip_s * 1e3, 2),
                           **({"fence": round(self.fence_result.round_trip_s * 1e3, 2)} if self.fence_result else {})},
            "ground_refused": {"unsigned": status.gnd_unsigned_refused, "bad_signature": status.gnd_badsig_refused,
                               "stale": status.gnd_stale_refused, "future": status.gnd_future_refused},
            "link_faults": {link: {"forward": dict(r.forward.counts), "back": dict(r.back.counts)}
                            for link, r in self.relays.items()},
            "killed_at_m": self.killed_at_m,
            "restarts": self.restarts,
            "stalls": self.stalls,
            "wall_time_s": round(self.wall_s, 2),
            "flight_wall_s": round(self.flight_wall_s, 2),
            "sim_time_s": round(state.time_usec / 1e6, 2) if state else None,
            "can": {"valid": state.can_valid, "bad_crc": state.can_bad_crc, "stale": state.can_stale} if state else None,
            "recording_id": self.recording_id,
            "submodes": [{"t_s": round(t, 2), "submode": name, "height_m": round(h, 1)} for t, name, h in tm.modes],
            "guidance": guidance_summary(tm.guidance) if tm.guidance is not None else None,
        }
        if summary["sim_time_s"]:
            # the lockstep rate of the flight itself, from the simulator's first state to touchdown
            # (wall_time_s, from the simulator's release, also holds what is left of its start-up)
            summary["sim_s_per_wall_s"] = round(summary["sim_time_s"] / self.flight_wall_s, 2)
        return summary


def frames_summary(status, integrity) -> dict[str, Any]:
    """The summary's ``frames`` entry: counts and timing of the flight software's frames."""
    return {"count": status.frame_count, "overruns": status.overruns,
            "late_start": integrity.frames_late_start if integrity else None,
            "over_budget": integrity.frames_over_budget if integrity else None,
            "host_paused": integrity.frames_host_paused if integrity else None,
            "cpu_p99_ms": round(integrity.frame_cpu_p99_ms, 4) if integrity else None,
            "cpu_max_ms": round(integrity.frame_cpu_max_ms, 4) if integrity else None,
            "p50_ms": round(status.frame_p50_ms, 4), "p99_ms": round(status.frame_p99_ms, 4),
            "max_ms": round(status.frame_max_ms, 4)}


def _write_outputs(args: argparse.Namespace, scn, work: Path, tm: "Telemetry", summary: dict[str, Any]) -> None:
    """The merged rerun recording, the plot and the summary (stdout and ``--summary``)."""
    if args.rrd:
        write_blueprint_part(summary["recording_id"], str(work / "blueprint.rrd"))
        parts = [str(p) for name in (*RECORDED, "blueprint") for p in sorted(work.glob(f"{name}*.rrd"))]
        merged = subprocess.run([sys.executable, "-m", "rerun", "rrd", "merge", *parts, "-o", str(args.rrd)],
                                capture_output=True, text=True, env=dict(os.environ, CI="1", RERUN_ANALYTICS="false"))
        if merged.returncode != 0:
            raise LaunchError(f"rerun rrd merge failed: {merged.stderr.strip()[-300:]}")
        summary["rrd"] = str(args.rrd)
    if args.plot:
        plot_flight(Path(args.plot), scn, tm.track, tm.modes, tm.touchdown)
        summary["plot"] = str(args.plot)
    text = json.dumps(summary, indent=2)
    print(text)
    if args.summary:
        Path(args.summary).write_text(text + "\n")


@dataclass
class FswBooks:
    """The flight software's newest status, integrity counters and per-task timing books."""

    status: object = None
    integrity: object = None
    timing: dict[str, object] = field(default_factory=dict)

    def take(self, msg) -> bool:
        """Keep ``msg`` if it is one of the books; True if it was."""
        kind = msg.get_type()
        if kind == "PARAFOIL_STATUS":
            self.status = msg
        elif kind == "PARAFOIL_INTEGRITY":
            self.integrity = msg
        elif kind == "PARAFOIL_TASK_TIMING":
            self.timing[msg.name] = msg
        else:
            return False
        return True


SUBMODE_NAMES = {value: entry.name.removeprefix("PARAFOIL_SUBMODE_")
                 for value, entry in dialect.enums["PARAFOIL_SUBMODE"].items() if entry.name != "PARAFOIL_SUBMODE_ENUM_END"}


def touchdown_summary(msg) -> dict[str, float]:
    """PARAFOIL_TOUCHDOWN as the summary's ``touchdown`` entry (the simulator's rounding)."""
    return {"north_m": round(msg.north_m, 3), "east_m": round(msg.east_m, 3), "miss_m": round(msg.miss_m, 3),
            "heading_deg": round(msg.heading_deg, 2), "ground_speed_mps": round(msg.ground_speed_mps, 3),
            "sink_mps": round(msg.sink_mps, 3), "t_s": round(msg.t_s, 3)}


@dataclass
class Telemetry:
    """What the launcher keeps of a flight: the fsw's books and submode changes (ground link),
    the simulator's states, track and touchdown (truth link)."""

    say: Any
    books: FswBooks = field(default_factory=FswBooks)
    state: Any = None
    touchdown: dict[str, float] | None = None
    flying_since: float | None = None
    """Wall time of the simulator's first state: its start-up is over."""
    track: list[tuple[float, float, float, float]] = field(default_factory=list)
    modes: list[tuple[float, str, float]] = field(default_factory=list)
    """The submode changes: (sample time s, submode name, navigation height above the landing point m)."""
    guidance: Any = None
    """The newest PARAFOIL_GUIDANCE: the terminal guidance's state and cumulative books."""
    texts: StatusTexts = field(default_factory=StatusTexts)
    """The fsw's operator texts, chunks joined."""

    def drain(self, gcs, truth) -> None:
        while (msg := gcs.recv_match(blocking=False)) is not None:
            if self.books.take(msg):
                continue
            if msg.get_type() == "PARAFOIL_SUBMODE_CHANGE":
                self.modes.append((msg.time_usec / 1e6, SUBMODE_NAMES.get(msg.submode, str(msg.submode)),
                                   msg.height_agl_m))
            elif msg.get_type() == "PARAFOIL_GUIDANCE":
                self.guidance = msg
            elif msg.get_type() == "STATUSTEXT" and (text := self.texts.take(msg)) is not None:
                self.say(f"  fsw: {text}")
        while (msg := truth.recv_match(blocking=False)) is not None:
            if msg.get_type() == "PARAFOIL_TOUCHDOWN":
                self.touchdown = touchdown_summary(msg)
            elif msg.get_type() == "PARAFOIL_SIM_STATE":
                self.state = msg
                self.flying_since = self.flying_since or time.monotonic()
                self.track.append((msg.time_usec / 1e6, msg.north_m, msg.east_m, msg.altitude_m))


def guidance_summary(msg) -> dict[str, object]:
    """The last PARAFOIL_GUIDANCE as the summary's ``guidance`` entry: the terminal guidance's
    books (cumulative counts) and the plan in force at the end."""
    plan = dialect.enums["PARAFOIL_PLAN_STATUS"]
    return {"searches": msg.searches, "suboptimal_accepted": msg.suboptimal_accepted,
            "suboptimal_after": msg.suboptimal_after, "backup_entries": msg.backup_entries,
            "backup_recoveries": msg.backup_recoveries, "no_fly_zones": msg.no_fly_zones,
            "plan_status": plan[msg.plan_status].name.removeprefix("PARAFOIL_PLAN_").lower()
            if msg.plan_status in plan else str(msg.plan_status),
            "plan_method": msg.plan_method}


def task_summary(msg) -> dict[str, object]:
    """One PARAFOIL_TASK_TIMING as the summary's ``tasks`` entry."""
    return {"runs": msg.runs, "p50_ms": round(msg.p50_ms, 4), "p99_ms": round(msg.p99_ms, 4),
            "max_ms": round(msg.max_ms, 4), "budget_ms": round(msg.budget_ms, 3), "over_budget": msg.over_budget,
            "slot_misses": msg.slot_misses, "faults": msg.faults, "divider": msg.divider, "beside": bool(msg.beside)}


def integrity_summary(msg) -> dict[str, object]:
    """PARAFOIL_INTEGRITY as the summary's ``integrity`` entry: refusals by reason and the rest."""
    return {"refused": {reason: getattr(msg, f"refused_{reason}") for reason in REFUSAL_REASONS},
            "bad_datagrams": msg.bad_datagrams, "duplicate_samples": msg.duplicate_samples,
            "core_faults": msg.core_faults, "guidance_slot_misses": msg.guidance_slot_misses}


def plot_flight(path: Path, scn, track, modes, touchdown) -> None:
    """Ground track (north up) with the scenario's no-fly zones, and altitude against time with
    the submode changes marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_map, ax_alt) = plt.subplots(1, 2, figsize=(12, 5.5), gridspec_kw={"width_ratios": [1, 1.3]})
    if track:
        t, n, e, h = zip(*track)
        ax_map.plot(e, n, color="tab:blue", lw=1.2, label="flown (truth)")
        ax_map.plot(e[0], n[0], "o", color="tab:blue", label="start")
        ax_alt.plot(t, h, color="tab:blue")
    ax_map.plot(0, 0, "*", ms=14, color="tab:red", label="landing point")
    for k, zone in enumerate(scn.no_fly_zones_ne_m):
        ax_map.fill([e for _, e in zone], [n for n, _ in zone], color="tab:red", alpha=0.25, lw=1.0,
                    label="no-fly zone" if k == 0 else None)
    hdg = scn.landing_point.approach_heading_rad
    ax_map.annotate("", xy=(150 * math.sin(hdg), 150 * math.cos(hdg)), xytext=(0, 0),
                    arrowprops={"arrowstyle": "->", "color": "tab:red"})
    if touchdown:
        ax_map.plot(touchdown["east_m"], touchdown["north_m"], "x", ms=10, color="k",
                    label=f"touchdown, miss {touchdown['miss_m']:.1f} m")
    ax_map.set_xlabel("east (m)")
    ax_map.set_ylabel("north (m)")
    ax_map.set_aspect("equal", adjustable="datalim")
    ax_map.grid(alpha=0.3)
    ax_map.legend(loc="best", fontsize=8)
    ax_map.set_title(f"scenario {scn.name}: ground track")
    for t_mode, name, _ in modes:
        ax_alt.axvline(t_mode, color="gray", lw=0.8, ls="--")
        ax_alt.text(t_mode, ax_alt.get_ylim()[1], name, rotation=90, va="top", ha="right", fontsize=8)
    ax_alt.set_xlabel("simulation time (s)")
    ax_alt.set_ylabel("altitude above the landing point (m)")
    ax_alt.grid(alpha=0.3)
    ax_alt.set_title("altitude and submodes")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
