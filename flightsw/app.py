"""parafoil-fsw: the onboard process. Wires MAVLink in/out and CAN out to the PGNC cores.

Links (all loopback):
- sensors in: ``--sensors udpin:127.0.0.1:PORT`` (HIL_SENSOR, ATTITUDE_QUATERNION, HIL_GPS,
  PARAFOIL_RADALT from the simulator);
- ground: ``--ground udpin:127.0.0.1:PORT`` (telemetry out to every ground peer heard;
  signed wind-table and landing-point uploads in, with ``--key``);
- CAN out: LINE_COMMAND frames on ``--can-interface``/``--can-channel``.

Clocks: ``--lockstep`` (default) runs one frame per sensor sample, at the sample's time, and
answers it with one CAN frame tagged with the sample's frame number; ``--realtime`` runs
frames on monotonic deadlines and uses the newest samples.
"""

from __future__ import annotations

import argparse
import math
import os
import select
import sys
import time
from dataclasses import dataclass

from flightsw.config import GncConfig
from flightsw.executive import RealTimeClock
from flightsw.modes.submode import Submode
from flightsw.pgnc import FrameInputs, FrameOutputs, Pgnc
from links.can import codec as can_codec
from links.can.bus import CanBusError, CanConfig, open_bus
from links.mavlink import codec
from links.mavlink.connection import (COMPID_FSW, SYSID_VEHICLE, LinkError, SignedGroundLink, dialect,
                                      open_link, read_key)
from links.mavlink.transfer import Complete, Failed, ListReceiver, Request
from links.messages import LandingPoint
from links.process import add_bus_and_recording_arguments, stop_on_signals
from links.recording import TIMELINE, open_recording
from links.wind_table import MAX_LAYERS, NO_TABLE, WindLayer, WindTableError, make_table

TELEMETRY_DIVIDER = 5
"""Position/attitude/status telemetry every this many frames (5 Hz)."""
HEARTBEAT_PERIOD_S = 1.0
RERUN_DIVIDER = 5
LOCKSTEP_IDLE_POLL_S = 0.05
REALTIME_NICE = -10
"""Niceness increment in real time (negative raises priority; needs root or CAP_SYS_NICE)."""


def frame_tag(t_s: float, period_s: float) -> int:
    return int(round(t_s / period_s))


@dataclass
class Latest:
    gps: object = None
    imu: object = None
    attitude: object = None
    radalt: object = None


@dataclass
class Counters:
    duplicate_samples: int = 0
    """Sensor batches the simulator re-sent (answered again with the last command)."""


class FlightSoftware:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.config = GncConfig()
        self.period_s = self.config.frame_period_s
        self.pgnc = Pgnc(self.config)
        self.latest = Latest()
        self.counters = Counters()
        self.landing_point: LandingPoint | None = None
        self.wind_table = NO_TABLE
        self.wind_rx = ListReceiver(MAX_LAYERS)
        self.mission_rx = ListReceiver(1)
        self.last_frame_t_s: float | None = None
        self.last_can: object = None
        self.can_counter = 0
        self.submode = Submode.STANDBY
        self.last_outputs: FrameOutputs | None = None
        self.last_heartbeat_wall = 0.0
        self.running = True
        self.sensors = open_link(args.sensors, SYSID_VEHICLE, COMPID_FSW)
        self.ground = open_link(args.ground, SYSID_VEHICLE, COMPID_FSW)
        self.signing = SignedGroundLink(self.ground, read_key(args.key)) if args.key else None
        self.bus = open_bus(CanConfig(args.can_interface, args.can_channel))
        self.rec = open_recording("fsw", args.recording_id, args.rrd, args.rerun_connect)
        self.text(f"parafoil-fsw up ({'real time' if args.realtime else 'lockstep'}), "
                  f"{'signed' if self.signing else 'UNSIGNED'} ground link")

    # ------------------------------------------------------------------ ground link

    def text(self, message: str, severity: int = dialect.MAV_SEVERITY_INFO) -> None:
        print(f"[fsw] {message}", flush=True)
        self.ground.mav.statustext_send(severity, message[:50].encode())

    def _peer(self, msg) -> tuple[int, int]:
        return (msg.get_srcSystem(), msg.get_srcComponent())

    def handle_ground(self, msg, now_s: float) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            if self.signing and self.signing.last_refusal:
                self.text(f"refused {self.signing.last_refusal}", dialect.MAV_SEVERITY_WARNING)
                self.signing.last_refusal = ""
            return
        if kind == "WIND_TABLE_COUNT":
            if msg.version <= self.wind_table.version:
                self.ground.mav.wind_table_ack_send(*self._peer(msg), msg.version, dialect.WIND_TABLE_ERROR_VERSION, 0)
                self.text(f"wind v{msg.version} refused: active is v{self.wind_table.version}",
                          dialect.MAV_SEVERITY_WARNING)
                return
            self._wind_actions(self.wind_rx.on_count(now_s, msg.version, msg.count, self._peer(msg)))
        elif kind == "WIND_TABLE_ITEM":
            layer = WindLayer(msg.altitude_m, msg.wind_north_mps, msg.wind_east_mps)
            self._wind_actions(self.wind_rx.on_item(now_s, msg.version, msg.seq, layer, self._peer(msg)))
        elif kind == "MISSION_COUNT" and msg.mission_type == dialect.MAV_MISSION_TYPE_MISSION:
            self._mission_actions(self.mission_rx.on_count(now_s, 0, msg.count, self._peer(msg)))
        elif kind == "MISSION_ITEM_INT" and msg.mission_type == dialect.MAV_MISSION_TYPE_MISSION:
            self._mission_actions(self.mission_rx.on_item(now_s, 0, msg.seq, msg, self._peer(msg)))

    def _wind_actions(self, actions) -> None:
        for action in actions:
            if isinstance(action, Request):
                self.ground.mav.wind_table_request_send(*action.peer, action.version, action.seq)
            elif isinstance(action, Failed):
                self.ground.mav.wind_table_ack_send(*action.peer, action.version, action.result, action.seq)
                self.text(f"wind v{action.version} refused: {action.reason}", dialect.MAV_SEVERITY_WARNING)
            elif isinstance(action, Complete):
                try:
                    table = make_table(action.version, action.items)
                except WindTableError as exc:
                    self.ground.mav.wind_table_ack_send(*action.peer, action.version, dialect.WIND_TABLE_ERROR_INVALID,
                                                        exc.index or 0)
                    self.text(f"wind v{action.version} refused: {exc}", dialect.MAV_SEVERITY_WARNING)
                    continue
                self.wind_table = table  # one assignment: the next frame sees the whole new table
                self.ground.mav.wind_table_ack_send(*action.peer, action.version, dialect.WIND_TABLE_ACCEPTED,
                                                    len(table.layers))
                self.text(f"wind table v{table.version} active, {len(table.layers)} layers")

    def _mission_actions(self, actions) -> None:
        for action in actions:
            if isinstance(action, Request):
                self.ground.mav.mission_request_int_send(*action.peer, action.seq, dialect.MAV_MISSION_TYPE_MISSION)
            elif isinstance(action, Failed):
                self.ground.mav.mission_ack_send(*action.peer, dialect.MAV_MISSION_ERROR, dialect.MAV_MISSION_TYPE_MISSION)
                self.text(f"landing point refused: {action.reason}", dialect.MAV_SEVERITY_WARNING)
            elif isinstance(action, Complete):
                item = action.items[0]
                try:
                    if item.command != dialect.MAV_CMD_NAV_LAND:
                        raise ValueError(f"item 0 is command {item.command}, expected MAV_CMD_NAV_LAND")
                    lp = LandingPoint(item.x * 1e-7, item.y * 1e-7, float(item.z), float(item.param4))
                except ValueError as exc:
                    self.ground.mav.mission_ack_send(*action.peer, dialect.MAV_MISSION_INVALID,
                                                     dialect.MAV_MISSION_TYPE_MISSION)
                    self.text(f"landing point refused: {exc}", dialect.MAV_SEVERITY_WARNING)
                    continue
                self.landing_point = lp
                self.ground.mav.mission_ack_send(*action.peer, dialect.MAV_MISSION_ACCEPTED,
                                                 dialect.MAV_MISSION_TYPE_MISSION)
                self.text(f"landing point set, approach {lp.approach_heading_deg:.0f} deg")

    def poll_ground(self) -> None:
        now_s = time.monotonic()
        while (msg := self.ground.recv_match(blocking=False)) is not None:
            self.handle_ground(msg, now_s)
        self._wind_actions(self.wind_rx.tick(now_s))
        self._mission_actions(self.mission_rx.tick(now_s))
        if now_s - self.last_heartbeat_wall >= HEARTBEAT_PERIOD_S:
            self.send_heartbeat(now_s)

    def send_heartbeat(self, now_s: float) -> None:
        self.last_heartbeat_wall = now_s
        base = dialect.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | dialect.MAV_MODE_FLAG_AUTO_ENABLED
        status = dialect.MAV_STATE_STANDBY if self.submode in (Submode.STANDBY, Submode.LANDED) else dialect.MAV_STATE_ACTIVE
        self.ground.mav.heartbeat_send(dialect.MAV_TYPE_PARAFOIL, dialect.MAV_AUTOPILOT_GENERIC, base,
                                       int(self.submode), status)
        if self.last_outputs is None:  # no frames yet: still tell the ground what is loaded
            self.send_status(None, 0.0)

    # ------------------------------------------------------------------ sensors and frames

    def handle_sensor(self, msg) -> float | None:
        """Store a sample; returns the frame time when ``msg`` closes a frame's batch."""
        kind = msg.get_type()
        if kind == "HIL_GPS":
            self.latest.gps = codec.decode_gps(msg)
        elif kind == "PARAFOIL_RADALT":
            self.latest.radalt = codec.decode_radalt(msg)
        elif kind == "ATTITUDE_QUATERNION":
            self.latest.attitude = msg
        elif kind == "HIL_SENSOR" and self.latest.attitude is not None:
            self.latest.imu = codec.decode_imu(msg, self.latest.attitude)
            return self.latest.imu.t_s
        return None

    def run_frame(self, frame_index: int, t_s: float, tag: int, deadline_s: float | None = None) -> None:
        started = time.perf_counter()
        inputs = FrameInputs(t_s, self.latest.gps, self.latest.imu, self.latest.radalt, self.landing_point,
                             self.wind_table)
        out, _ = self.pgnc.step(frame_index, inputs)
        self.last_can = can_codec.encode(out.control.lines, self.can_counter, tag)
        self.can_counter = (self.can_counter + 1) % can_codec.COUNTER_MODULO
        self.bus.send(self.last_can)
        if out.submode != self.submode:
            self.submode = out.submode
            self.text(f"submode {out.submode.name} at h={out.nav.height_agl_m:.0f} m")
            self.send_heartbeat(time.monotonic())
        self.last_outputs = out
        if frame_index % TELEMETRY_DIVIDER == 0:
            self.send_telemetry(out, t_s)
        if self.rec is not None and frame_index % RERUN_DIVIDER == 0:
            self.log_rerun(out, t_s)
        self.last_frame_t_s = t_s
        late = deadline_s is not None and time.monotonic() > deadline_s
        if late:
            print(f"[fsw] frame {frame_index} overran its deadline by {(time.monotonic() - deadline_s) * 1e3:.1f} ms"
                  f" (ran {(time.perf_counter() - started) * 1e3:.1f} ms)", flush=True)
        self.pgnc.executive.record_frame((time.perf_counter() - started) * 1e3, late=late)

    def send_telemetry(self, out: FrameOutputs, t_s: float) -> None:
        mav, nav, gps = self.ground.mav, out.nav, self.latest.gps
        boot_ms = int(t_s * 1e3) & 0xFFFFFFFF
        if nav.valid and gps is not None:
            vn, ve, vd = nav.v_ned_mps
            hdg_cdeg = int(round(math.degrees(nav.euler_rad[2]) % 360.0 * 100)) % 36000
            mav.global_position_int_send(boot_ms, int(round(gps.lat_deg * 1e7)), int(round(gps.lon_deg * 1e7)),
                                         int(round(gps.alt_m * 1e3)), int(round(nav.height_agl_m * 1e3)),
                                         int(round(vn * 100)), int(round(ve * 100)), int(round(vd * 100)), hdg_cdeg)
            roll, pitch, yaw = nav.euler_rad
            p, q, r = nav.omega_body_rad_s
            mav.attitude_send(boot_ms, roll, pitch, yaw, p, q, r)
        self.send_status(out, t_s)

    def send_status(self, out: FrameOutputs | None, t_s: float) -> None:
        """PARAFOIL_STATUS: with the frame's outputs, or (before the first frame) the bare state."""
        stats = self.pgnc.executive.stats()
        hdg_cmd = hdr_cmd = float("nan")
        left = right = 0.0
        if out is not None:
            g, c = out.guidance, out.control
            hdg_cmd = math.degrees(g.hdg_cmd_rad) if math.isfinite(g.hdg_cmd_rad) else float("nan")
            hdr_cmd, left, right = math.degrees(c.hdr_cmd_rad_s), c.lines.left, c.lines.right
        self.ground.mav.parafoil_status_send(
            int(t_s * 1e6), stats.count, stats.overruns, stats.p50_ms, stats.p99_ms, stats.max_ms,
            self.wind_table.version, len(self.wind_table.layers), int(self.submode), int(self.landing_point is not None),
            hdg_cmd, hdr_cmd, left, right, self.signing.unsigned_refused if self.signing else 0,
            self.signing.badsig_refused if self.signing else 0)

    def log_rerun(self, out: FrameOutputs, t_s: float) -> None:
        import rerun as rr

        rec = self.rec
        rr.set_time(TIMELINE, duration=t_s, recording=rec)
        nav = out.nav
        if nav.valid:
            n, e, d = nav.pos_ned_m
            rec.log("/fsw/nav/position", rr.Points3D([[n, e, d]], radii=3.0, colors=[[40, 120, 255]]))
            rec.log("/fsw/nav/height_agl_m", rr.Scalars(nav.height_agl_m))
        path = out.guidance.planned_path_ne_m
        if path:
            # the plan descends from the present height to the ground at its end (constant sink)
            h = max(nav.height_agl_m, 0.0)
            last = max(len(path) - 1, 1)
            strip = [[pn, pe, -h * (1.0 - k / last)] for k, (pn, pe) in enumerate(path)]
            rec.log("/fsw/guidance/planned_path", rr.LineStrips3D([strip], colors=[[255, 170, 0]]))
        rec.log("/fsw/control/line_left", rr.Scalars(out.control.lines.left))
        rec.log("/fsw/control/line_right", rr.Scalars(out.control.lines.right))
        rec.log("/fsw/control/hdr_cmd_deg_s", rr.Scalars(math.degrees(out.control.hdr_cmd_rad_s)))
        rec.log("/fsw/modes/submode", rr.Scalars(int(out.submode)))
        rec.log("/fsw/executive/frame_p99_ms", rr.Scalars(self.pgnc.executive.stats().p99_ms))

    # ------------------------------------------------------------------ loops

    def loop_lockstep(self) -> None:
        fds = [self.sensors.port, self.ground.port]
        frame_index = 0
        while self.running:
            readable, _, _ = select.select(fds, [], [], LOCKSTEP_IDLE_POLL_S)
            if self.sensors.port in readable:
                while (msg := self.sensors.recv_match(blocking=False)) is not None:
                    t_s = self.handle_sensor(msg)
                    if t_s is None:
                        continue
                    if self.last_frame_t_s is not None and t_s <= self.last_frame_t_s:
                        # the simulator repeated a sample it got no answer for: answer again
                        self.counters.duplicate_samples += 1
                        if self.last_can is not None:
                            self.bus.send(self.last_can)
                        continue
                    self.run_frame(frame_index, t_s, frame_tag(t_s, self.period_s))
                    frame_index += 1
            self.poll_ground()

    def loop_realtime(self) -> None:
        try:
            # a flight process outranks ground tools sharing the CPU; needs privilege, best effort
            os.nice(REALTIME_NICE)
        except OSError:
            self.text("could not raise the process priority; frame deadlines may slip under load")
        clock = RealTimeClock(self.period_s)

        def idle(timeout_s: float) -> None:
            readable, _, _ = select.select([self.sensors.port, self.ground.port], [], [], timeout_s)
            if self.sensors.port in readable:
                while (msg := self.sensors.recv_match(blocking=False)) is not None:
                    self.handle_sensor(msg)
            self.poll_ground()

        while self.running:
            frame_index, _ = clock.wait_next(idle)
            # frame time on the monotonic clock, the time base of the simulator's samples in real time
            t_s = clock.t0 + frame_index * self.period_s
            self.run_frame(frame_index, t_s, frame_index, clock.deadline_of(frame_index))

    def close(self) -> None:
        for closer in (self.sensors.close, self.ground.close, self.bus.shutdown):
            try:
                closer()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
        if self.rec is not None:
            self.rec.flush()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="parafoil-fsw", description="Parafoil flight software (PGNC) onboard process.")
    p.add_argument("--sensors", default="udpin:127.0.0.1:14600", help="sensor link URL (default %(default)s)")
    p.add_argument("--ground", default="udpin:127.0.0.1:14550", help="ground link URL (default %(default)s)")
    p.add_argument("--key", help="signing key file (parafoil-gcs keygen); without it the ground link is unsigned")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true", default=True, help="one frame per simulator sample (default)")
    mode.add_argument("--realtime", action="store_true", help="frames on the monotonic clock at 25 Hz")
    add_bus_and_recording_arguments(p, "simulator")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        fsw = FlightSoftware(args)
    except (LinkError, CanBusError, OSError) as exc:
        print(f"parafoil-fsw: {exc}", file=sys.stderr)
        return 2

    stop_on_signals(lambda: setattr(fsw, "running", False))
    try:
        fsw.loop_realtime() if args.realtime else fsw.loop_lockstep()
    finally:
        stats = fsw.pgnc.executive.stats()
        tasks = ", ".join(f"{name} max {t.max_ms:.2f} ms ({t.overruns} over budget)"
                          for name, t in fsw.pgnc.executive.task_stats.items())
        print(f"[fsw] stopped after {stats.count} frames, {stats.overruns} overruns, p99 {stats.p99_ms:.3f} ms,"
              f" max {stats.max_ms:.2f} ms; {tasks}", flush=True)
        fsw.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
