"""parafoil-fsw: the onboard process. Wires MAVLink in/out and CAN out to the PGNC cores.

Links (all loopback):
- sensors in: ``--sensors udpin:127.0.0.1:PORT`` (HIL_SENSOR, ATTITUDE_QUATERNION, HIL_GPS,
  PARAFOIL_RADALT from the simulator);
- ground: ``--ground udpin:127.0.0.1:PORT`` (telemetry out to every ground peer heard;
  signed wind-table, landing-point and fence (no-fly zone) uploads in, with ``--key``);
- CAN out: LINE_COMMAND frames on ``--can-interface``/``--can-channel``.

GNC parameters: the defaults of :class:`flightsw.config.GncConfig`, or ``--gnc FILE`` (a TOML
file of GncConfig keys; ``parafoil-gcs launch`` writes a scenario's ``[gnc]`` table to one).
A refused file stops the process before it opens any link: one line naming the file and the
key on stderr, exit code 2.

Clocks: ``--lockstep`` (default) runs one frame per sensor sample, at the sample's time, and
answers it with one CAN frame tagged with the sample's frame number; ``--realtime`` runs
frames on monotonic deadlines and uses the newest samples.
"""

from __future__ import annotations

import argparse
import functools
import importlib.metadata
import math
from collections import deque
import os
import select
import sys
import time
from pathlib import Path

from flightsw import parameters, store, streams
from flightsw.config import ConfigError, GncConfig
from flightsw.executive import RealTimeClock, ThreadRunner
from flightsw.modes.submode import Submode
from flightsw.hostwatch import HostWatch
from flightsw.intake import SensorIntake
from flightsw.nav.sample_check import Verdict
from flightsw.pgnc import FrameInputs, FrameOutputs, Pgnc
from flightsw.store import STATE_FILE
from links import timebase
from links.can import codec as can_codec
from links.can.bus import CanBusError, CanConfig, ReconnectingBus
from links.mavlink.connection import (COMPID_FSW, GROUND_REFUSAL_REASONS, SYSID_VEHICLE, LinkError, SignedGroundLink,
                                      dialect, one_datagram, open_link, read_key, recv_datagram)
from links.mavlink.transfer import AnswerAgain, Complete, Failed, ListReceiver, Request
from links.fence import (MAX_FENCE_ITEMS, NO_FENCE, FenceError, fence_from_items, fence_items, polygons_ne_m,
                         zones_around_origin)
from links.messages import REFUSAL_REASONS, LandingPoint
from links.mavlink import ftp
from links.mission import MAX_MISSION_ITEMS, MissionError, MissionItem, landing_point_of
from links.parent import stop_with_parent
from links.process import add_bus_and_recording_arguments, stop_on_signals
from links.recording import (TIMELINE, FswFrameLog, RecordingError, log_landing_point, log_no_fly_zones,
                             open_recording)
from links.wind_table import MAX_LAYERS, NO_TABLE, WindLayer, WindTableError, make_table

PLAN_STATUS = {"none": dialect.PARAFOIL_PLAN_NONE, "optimal": dialect.PARAFOIL_PLAN_OPTIMAL,
               "suboptimal": dialect.PARAFOIL_PLAN_SUBOPTIMAL, "unacceptable": dialect.PARAFOIL_PLAN_UNACCEPTABLE,
               "backup": dialect.PARAFOIL_PLAN_BACKUP}
"""flightsw.guidance.terminal.TerminalStatus.plan_status -> the dialect's PARAFOIL_PLAN_STATUS."""
GUIDANCE_LAW = {"simple law": dialect.PARAFOIL_LAW_SIMPLE, "plan": dialect.PARAFOIL_LAW_PLAN,
                "backup": dialect.PARAFOIL_LAW_BACKUP, "final corrections": dialect.PARAFOIL_LAW_FINAL_CORRECTIONS}
"""flightsw.guidance.interface.GuidanceOutput.law -> the dialect's PARAFOIL_GUIDANCE_LAW."""
LOCKSTEP_IDLE_POLL_S = 0.05
"""Lockstep: after this long without a sample the flight software sends its full books."""
FAULT_TEXT_PERIOD_S = 1.0
"""At most one STATUSTEXT per task about its core faults this often (wall s)."""
REFUSAL_TEXT_PERIOD_S = 1.0
"""At most one STATUSTEXT (and one log line) about refused ground packets this often (wall s):
a flood of bad packets must not become a flood of replies; the counts are in PARAFOIL_STATUS."""
SENSOR_FRESH_S = 1.0
"""SYS_STATUS: a sensor is healthy with a sample accepted this recently (s of sample time)."""
SENSOR_GYRO, SENSOR_ACCEL = dialect.MAV_SYS_STATUS_SENSOR_3D_GYRO, dialect.MAV_SYS_STATUS_SENSOR_3D_ACCEL
SENSOR_BARO, SENSOR_GPS = dialect.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE, dialect.MAV_SYS_STATUS_SENSOR_GPS
CAPABILITIES = (dialect.MAV_PROTOCOL_CAPABILITY_MISSION_INT | dialect.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | dialect.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | dialect.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE)
"""AUTOPILOT_VERSION.capabilities: what the ground link offers (missions and fences as
MISSION_ITEM_INT, parameters cast to float, MAVLink 2)."""
try:
    PACKAGE_VERSION = importlib.metadata.version("parafoil-stack")
except importlib.metadata.PackageNotFoundError:  # run from a source tree that was not installed
    PACKAGE_VERSION = "0.0.0"
TEXT_CHUNK_BYTES = 50
"""STATUSTEXT's text field (bytes)."""
STATUSTEXT_CHUNKS_MAX = 4
"""A longer operator text is cut after this many chunks."""
PARAM_BURST = 16
"""At most this many PARAM_VALUEs of a parameter list go out per ground poll (between frames)."""
REALTIME_NICE = -10
"""Niceness increment in real time (negative raises priority; needs root or CAP_SYS_NICE)."""
GIL_SWITCH_INTERVAL_S = 0.0005
"""Interpreter switch interval: how long the frame may wait for the GIL held by the guidance
worker thread before it gets it (Python's default, 5 ms, would be an eighth of the frame)."""


class FlightSoftware:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.base_config = GncConfig.from_toml(args.gnc) if args.gnc else GncConfig()
        """The ``--gnc`` configuration (or the defaults): what the parameters set from the ground are kept against."""
        self.store_path = Path(args.state_dir) / STATE_FILE if args.state_dir else None
        self.start_notes: list[tuple[str, int]] = []
        """What the start has to say once the ground link is open (text, severity)."""
        self.stored = self._read_store()
        self.config = self._with_stored_params(self.base_config, self.stored)
        """The configuration flown (a live PARAM_SET replaces it between frames)."""
        self.param_config = self.config
        """The configuration as set (with the AT_START sets that wait for the next start)."""
        self.streams = streams.StreamRates()
        """The standard telemetry's rates (SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM; flightsw/streams.py)."""
        self.text_id = 0
        """The id of the last chunked STATUSTEXT (1 to 65535)."""
        self.stream_senders = {streams.GLOBAL_POSITION_INT: self._send_position, streams.ATTITUDE: self._send_attitude,
                               streams.SYS_STATUS: self._send_sys_status,
                               streams.CURRENT_MODE: self._send_current_mode}
        self.param_queue: deque[tuple[tuple[int, int], int]] = deque()
        """PARAM_VALUEs still to send for a PARAM_REQUEST_LIST: (peer, index)."""
        self.period_s = self.config.frame_period_s
        sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
        self.pgnc = Pgnc(self.config, ThreadRunner("pgui"), wait_for_guidance=not args.realtime)
        hbeat = next(t for t in self.pgnc.executive.tasks if t.name == "hbeat")
        self.heartbeat_period_s = hbeat.divider * self.period_s
        """Heartbeats at the task table's rate, and at most that often in wall time (lockstep is faster)."""
        self._frame: tuple[FrameOutputs, float, int] | None = None
        """The frame whose outputs the I/O tasks send: (outputs, sample time s, CAN tag)."""
        self.intake = SensorIntake(self.config)
        self.faults_told: dict[str, tuple[int, float]] = {}
        """Per task: the fault count last reported by STATUSTEXT, and when (wall s)."""
        self.refusals_told = (0, -math.inf)
        """The ground refusals' total last reported by STATUSTEXT, and when (wall s)."""
        self.books_sent_frames = -1
        self.task_cursor = 0
        self.landing_point: LandingPoint | None = None
        self.wind_table = NO_TABLE
        self.wind_rx = ListReceiver(MAX_LAYERS)
        self.mission: tuple[MissionItem, ...] = ()
        """The accepted mission list, as it came (a download returns it; links/mission.py)."""
        self.mission_rx = ListReceiver(MAX_MISSION_ITEMS)
        self.fence = NO_FENCE
        self.fence_rx = ListReceiver(MAX_FENCE_ITEMS)
        self.last_frame_t_s: float | None = None
        self.lines_out = can_codec.LineCommandSender()
        self.frames_run = 0
        self.host_watch: HostWatch | None = None
        """Real time: tells a frame that ran long because the machine stopped (flightsw/hostwatch.py)."""
        self.submode = Submode.STANDBY
        self.last_outputs: FrameOutputs | None = None
        self.last_heartbeat_wall = 0.0
        self.running = True
        self.sensors = open_link(args.sensors, SYSID_VEHICLE, COMPID_FSW)
        self.ground = open_link(args.ground, SYSID_VEHICLE, COMPID_FSW)
        self.key_at_start = read_key(args.key) if args.key else None
        """The ``--key`` file's key; a rotated one differs, and is what the store keeps."""
        self.signing = SignedGroundLink(self.ground, self.key_at_start) if args.key else None
        self.bus = ReconnectingBus(CanConfig(args.can_interface, args.can_channel),
                                   lambda text: self.text(text, dialect.MAV_SEVERITY_WARNING))
        self.rec = None
        try:
            self.rec = open_recording("fsw", args.recording_id, args.rrd, args.rerun_connect)
        except RecordingError:  # the links and the bus are open: closed now, not by the collector at
            self.close()         # exit (there a bus could close after its socket: a traceback, now and then)
            raise
        self.io = {"lines": self._io_lines, "tlm": self._io_telemetry, "integ": self._io_integrity,
                   "hbeat": self._io_heartbeat}
        """The I/O tasks of the task table (flightsw/pgnc.py) this process has links for."""
        if self.rec is not None:
            self.io["rerun"] = self._io_rerun
            self.rec_frames = FswFrameLog(self.rec)
        self.text(f"parafoil-fsw up ({'real time' if args.realtime else 'lockstep'}), "
                  f"{'signed' if self.signing else 'UNSIGNED'} ground link")
        self.restore()
        if args.gnc:
            print(f"[fsw] GNC configuration from {args.gnc}", flush=True)

    # ------------------------------------------------------------------ ground link

    def text(self, message: str, severity: int = dialect.MAV_SEVERITY_INFO) -> None:
        """The log line, and STATUSTEXT to the ground: in one message up to 50 bytes, else in
        chunks of 50 with a common id (MAVLink 2's ``id``/``chunk_seq``, which MAVProxy joins;
        a last chunk of exactly 50 is followed by an empty one, which marks the end), at most
        STATUSTEXT_CHUNKS_MAX of them."""
        print(f"[fsw] {message}", flush=True)
        data = message.encode()[:TEXT_CHUNK_BYTES * STATUSTEXT_CHUNKS_MAX]
        if len(data) <= TEXT_CHUNK_BYTES:
            self.ground.mav.statustext_send(severity, data)
            return
        self.text_id = self.text_id % 65535 + 1
        chunks = [data[k:k + TEXT_CHUNK_BYTES] for k in range(0, len(data), TEXT_CHUNK_BYTES)]
        if len(chunks[-1]) == TEXT_CHUNK_BYTES:
            chunks.append(b"")
        for seq, chunk in enumerate(chunks):
            self.ground.mav.statustext_send(severity, chunk, self.text_id, seq)

    def _peer(self, msg) -> tuple[int, int]:
        return (msg.get_srcSystem(), msg.get_srcComponent())

    def handle_ground(self, msg, now_s: float) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.report_refusals()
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
        elif kind == "MISSION_COUNT" and msg.mission_type == dialect.MAV_MISSION_TYPE_FENCE:
            if msg.count == 0:  # the mission protocol's empty upload: no zones
                self._set_fence(NO_FENCE, self._peer(msg))
            else:
                self._fence_actions(self.fence_rx.on_count(now_s, 0, msg.count, self._peer(msg)))
        elif kind == "MISSION_ITEM_INT" and msg.mission_type == dialect.MAV_MISSION_TYPE_FENCE:
            self._fence_actions(self.fence_rx.on_item(now_s, 0, msg.seq, msg, self._peer(msg)))
        elif kind == "SETUP_SIGNING" and self._for_me(msg):
            self.rotate_key(bytes(msg.secret_key))
        elif kind == "MISSION_CLEAR_ALL" and msg.mission_type == dialect.MAV_MISSION_TYPE_FENCE:
            self._set_fence(NO_FENCE, self._peer(msg))
        elif kind == "MISSION_REQUEST_LIST" and self._for_me(msg):
            self.ground.mav.mission_count_send(*self._peer(msg), len(self._download(msg.mission_type)), msg.mission_type)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and self._for_me(msg):
            self._send_download_item(msg)
        elif kind == "REQUEST_DATA_STREAM" and self._for_me(msg):
            self.streams.data_stream(msg.req_stream_id, msg.req_message_rate, bool(msg.start_stop))
        elif kind == "PARAM_REQUEST_LIST" and self._for_me(msg):
            self.param_queue = deque((self._peer(msg), p.index) for p in parameters.PARAMS)
        elif kind == "PARAM_REQUEST_READ" and self._for_me(msg):
            self._param_read(msg)
        elif kind == "PARAM_SET" and self._for_me(msg):
            self._param_set(msg)
        elif kind == "FILE_TRANSFER_PROTOCOL" and self._for_me(msg):
            if (reply := ftp.nak(bytes(msg.payload))) is not None:  # no files: fall back at once
                self.ground.mav.file_transfer_protocol_send(0, *self._peer(msg), list(reply))
        elif kind == "COMMAND_LONG" and self._for_me(msg):
            self.command(msg)

    def _for_me(self, msg) -> bool:
        """Addressed to this component, or broadcast (system or component 0, as MAVLink has it)."""
        return msg.target_system in (0, SYSID_VEHICLE) and msg.target_component in (0, COMPID_FSW)

    def _download(self, mission_type: int) -> list:
        """What a download of ``mission_type`` returns: the accepted mission list, the fence's
        items, nothing for other types."""
        if mission_type == dialect.MAV_MISSION_TYPE_MISSION:
            return list(self.mission)
        if mission_type == dialect.MAV_MISSION_TYPE_FENCE:
            return [MissionItem(f.frame, f.command, 0, 1, f.vertex_count, 0.0, 0.0, 0.0, f.lat_e7, f.lon_e7, 0.0)
                    for f in fence_items(self.fence)]
        return []

    def _send_download_item(self, msg) -> None:
        """One item of a download (MISSION_ITEM_INT; MISSION_ITEM for the float request), or
        MISSION_ACK MAV_MISSION_INVALID_SEQUENCE for a seq the list does not have."""
        items, peer, mission_type = self._download(msg.mission_type), self._peer(msg), msg.mission_type
        if not 0 <= msg.seq < len(items):
            self.ground.mav.mission_ack_send(*peer, dialect.MAV_MISSION_INVALID_SEQUENCE, mission_type)
            return
        i = items[msg.seq]
        head = (*peer, msg.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2, i.param3, i.param4)
        if msg.get_type() == "MISSION_REQUEST_INT":
            self.ground.mav.mission_item_int_send(*head, i.x, i.y, i.z, mission_type)
        else:
            self.ground.mav.mission_item_send(*head, i.x / 1e7, i.y / 1e7, i.z, mission_type)

    # ------------------------------------------------------------------ parameters

    def _param_value(self, p: parameters.Param) -> None:
        self.ground.mav.param_value_send(p.param_id.encode(), parameters.value_of(self.param_config, p), p.param_type,
                                         len(parameters.PARAMS), p.index)

    def _param_read(self, msg) -> None:
        """PARAM_REQUEST_READ by index (>= 0) or by id: its PARAM_VALUE."""
        try:
            p = (parameters.PARAMS[msg.param_index] if 0 <= msg.param_index < len(parameters.PARAMS)
                 else parameters.lookup(msg.param_id))
        except parameters.ParamError as exc:
            self.text(f"refused {exc}", dialect.MAV_SEVERITY_NOTICE)
            return
        self._param_value(p)

    def _param_set(self, msg) -> None:
        """PARAM_SET, validated as a --gnc file is; answered with the PARAM_VALUE in force (the
        old one after a refusal, with the reason in a STATUSTEXT). A live parameter is flown
        from the next frame; an AT_START one is kept for the next start."""
        try:
            config, p = parameters.set_param(self.param_config, msg.param_id, msg.param_value)
            running = (self.config if p.at_start else
                       parameters.with_field(self.config, p.field, getattr(config, p.field)))
            if p.at_start and self.store_path is None:
                raise parameters.ParamError(f"{p.param_id}: applies at a start, and no --state-dir keeps it")
        except parameters.ParamError as exc:
            self.text(f"refused {exc}", dialect.MAV_SEVERITY_WARNING)
            try:
                self._param_value(parameters.lookup(msg.param_id))
            except parameters.ParamError:
                pass
            return
        previous, self.param_config = self.param_config, config
        if self.store_path is not None and not self.persist():  # said why; the set does not happen
            self.param_config = previous
            self._param_value(p)
            return
        if p.at_start:
            self.text(f"{p.param_id} set: applies at the next start", dialect.MAV_SEVERITY_NOTICE)
        else:  # flown from the next frame (the cores) and at once here (the intake's checks, the commands)
            self.config = self.intake.check.config = running
            self.pgnc.reconfigure(running)
        self._param_value(p)

    def send_params(self) -> None:
        """Up to PARAM_BURST queued PARAM_VALUEs of a PARAM_REQUEST_LIST (a long list does not
        cost one frame the whole list)."""
        for _ in range(min(PARAM_BURST, len(self.param_queue))):
            _, index = self.param_queue.popleft()
            self._param_value(parameters.PARAMS[index])

    def command(self, msg) -> None:
        """A COMMAND_LONG for this component (signed, like everything taken from the ground):
        always answered with a COMMAND_ACK. MAV_CMD_INJECT_FAILURE goes to the sensor intake
        (flightsw/failures.py); other commands are unsupported."""
        after = None
        if msg.command == dialect.MAV_CMD_INJECT_FAILURE:
            result, text = self.intake.failures.command(msg.param1, msg.param2, msg.param3,
                                                        enabled=self.config.failure_injection == 1)
            self.text(text, dialect.MAV_SEVERITY_WARNING if result == dialect.MAV_RESULT_ACCEPTED
                      else dialect.MAV_SEVERITY_NOTICE)
        elif msg.command == dialect.MAV_CMD_SET_MESSAGE_INTERVAL:
            result, text = self.streams.set_interval(msg.param1, msg.param2)
            self.text(text, dialect.MAV_SEVERITY_INFO if result == dialect.MAV_RESULT_ACCEPTED
                      else dialect.MAV_SEVERITY_NOTICE)
        elif msg.command == dialect.MAV_CMD_GET_MESSAGE_INTERVAL:
            msg_id = int(msg.param1) if math.isfinite(msg.param1) else -1
            result = dialect.MAV_RESULT_ACCEPTED
            after = functools.partial(self.ground.mav.message_interval_send, msg_id, self.streams.interval_us(msg_id))
        elif msg.command == dialect.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            result, after = dialect.MAV_RESULT_ACCEPTED, self._send_autopilot_version
        elif msg.command == dialect.MAV_CMD_REQUEST_MESSAGE:
            after = self._requested(msg.param1, msg.param2)
            result = dialect.MAV_RESULT_UNSUPPORTED if after is None else dialect.MAV_RESULT_ACCEPTED
        else:
            result = dialect.MAV_RESULT_UNSUPPORTED
        self.ground.mav.command_ack_send(msg.command, result, 0, 0, *self._peer(msg))
        if after is not None:  # a requested message follows its ACK
            after()

    def _requested(self, msg_id: float, param2: float):
        """What sends the message MAV_CMD_REQUEST_MESSAGE asks for; None for one not offered."""
        index = int(param2) if math.isfinite(param2) and param2 >= 0 else 0
        return {dialect.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self._send_autopilot_version,
                dialect.MAVLINK_MSG_ID_AVAILABLE_MODES: lambda: self._send_available_modes(index),
                dialect.MAVLINK_MSG_ID_CURRENT_MODE: self._send_current_mode,
                dialect.MAVLINK_MSG_ID_SYS_STATUS: self._send_sys_status,
                dialect.MAVLINK_MSG_ID_PARAFOIL_STATUS: lambda: self.send_status(self.last_outputs,
                                                                                   self.last_frame_t_s or 0.0),
                }.get(int(msg_id) if math.isfinite(msg_id) else -1)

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
                    self._wind_ack(action.peer, (action.version, dialect.WIND_TABLE_ERROR_INVALID, exc.index or 0))
                    self.text(f"wind v{action.version} refused: {exc}", dialect.MAV_SEVERITY_WARNING)
                    continue
                self.wind_table = table  # one assignment: the next frame sees the whole new table
                self.persist()
                self._wind_ack(action.peer, (action.version, dialect.WIND_TABLE_ACCEPTED, len(table.layers)))
                self.text(f"wind table v{table.version} active, {len(table.layers)} layers")
            elif isinstance(action, AnswerAgain):
                self.ground.mav.wind_table_ack_send(*action.peer, *action.answer)

    def _wind_ack(self, peer, answer: tuple[int, int, int]) -> None:
        """WIND_TABLE_ACK (version, result, item) of a complete upload, kept for a repeated last item."""
        self.ground.mav.wind_table_ack_send(*peer, *answer)
        self.wind_rx.answered(answer)

    def _mission_ack(self, peer, result: int, mission_type: int) -> None:
        """MISSION_ACK of a complete mission or fence upload, kept for a repeated last item."""
        self.ground.mav.mission_ack_send(*peer, result, mission_type)
        rx = self.fence_rx if mission_type == dialect.MAV_MISSION_TYPE_FENCE else self.mission_rx
        rx.answered((result, mission_type))

    def _mission_actions(self, actions) -> None:
        for action in actions:
            if isinstance(action, Request):
                self.ground.mav.mission_request_int_send(*action.peer, action.seq, dialect.MAV_MISSION_TYPE_MISSION)
            elif isinstance(action, Failed):
                self.ground.mav.mission_ack_send(*action.peer, dialect.MAV_MISSION_ERROR, dialect.MAV_MISSION_TYPE_MISSION)
                self.text(f"landing point refused: {action.reason}", dialect.MAV_SEVERITY_WARNING)
            elif isinstance(action, Complete):
                mission = tuple(MissionItem.of(item) for item in action.items)
                try:
                    lp, ignored = landing_point_of(mission)
                except MissionError as exc:
                    # the reason first: the uploader reports the last text it heard with the refusal
                    self.text(f"landing point refused: {exc}", dialect.MAV_SEVERITY_WARNING)
                    self._mission_ack(action.peer, dialect.MAV_MISSION_INVALID, dialect.MAV_MISSION_TYPE_MISSION)
                    continue
                self.landing_point, self.mission = lp, mission
                self.persist()
                if ignored:
                    self.text(f"mission items ignored: {', '.join(ignored)}", dialect.MAV_SEVERITY_NOTICE)
                if self.rec is not None:
                    log_landing_point(self.rec, lp.approach_heading_rad)
                self._mission_ack(action.peer, dialect.MAV_MISSION_ACCEPTED, dialect.MAV_MISSION_TYPE_MISSION)
                self.text(f"landing point set, approach {lp.approach_heading_deg:.0f} deg")
                self._fence_in_place()
            elif isinstance(action, AnswerAgain):
                self.ground.mav.mission_ack_send(*action.peer, *action.answer)

    def _fence_actions(self, actions) -> None:
        fence_type = dialect.MAV_MISSION_TYPE_FENCE
        for action in actions:
            if isinstance(action, Request):
                self.ground.mav.mission_request_int_send(*action.peer, action.seq, fence_type)
            elif isinstance(action, Failed):
                self.ground.mav.mission_ack_send(*action.peer, dialect.MAV_MISSION_ERROR, fence_type)
                self.text(f"fence refused: {action.reason}", dialect.MAV_SEVERITY_WARNING)
            elif isinstance(action, Complete):
                try:
                    fence = fence_from_items(action.items)
                except FenceError as exc:
                    # the reason first: the uploader reports the last text it heard with the refusal
                    self.text(f"fence refused: {exc}", dialect.MAV_SEVERITY_WARNING)
                    self._mission_ack(action.peer, dialect.MAV_MISSION_INVALID, fence_type)
                    continue
                self._set_fence(fence, action.peer, uploaded=True)
            elif isinstance(action, AnswerAgain):
                self.ground.mav.mission_ack_send(*action.peer, *action.answer)

    def _set_fence(self, fence, peer, uploaded: bool = False) -> None:
        """Replace the fence in one assignment (the next guidance snapshot sees all of it) and ack."""
        self.fence = fence
        self.persist()
        if uploaded:  # the ACK of a list: kept for a repeated last item
            self._mission_ack(peer, dialect.MAV_MISSION_ACCEPTED, dialect.MAV_MISSION_TYPE_FENCE)
        else:  # a clear (count 0, MISSION_CLEAR_ALL): no items to repeat
            self.ground.mav.mission_ack_send(*peer, dialect.MAV_MISSION_ACCEPTED, dialect.MAV_MISSION_TYPE_FENCE)
        self.text(f"fence set, {len(fence.polygons)} no-fly zones" if fence.polygons else "fence cleared")
        self._fence_in_place()

    def _fence_in_place(self) -> None:
        """With a landing point and a fence: draw the zones, and warn when the landing point is
        inside one (every plan to it then crosses a zone: the guidance flies its backup)."""
        if self.landing_point is None:
            return
        zones = polygons_ne_m(self.fence, self.landing_point)
        if self.rec is not None:
            log_no_fly_zones(self.rec, zones)
        for k in zones_around_origin(zones):
            self.text(f"landing point inside no-fly zone {k}", dialect.MAV_SEVERITY_WARNING)

    def rotate_key(self, key: bytes) -> None:
        """A SETUP_SIGNING that passed the signing policy (signed with the key in force): sign
        with its key from now on, and keep it in the store (a restart uses it, not ``--key``).
        Signing is never turned off from the ground: an all-zero key is refused; so is a
        rotation that the store cannot keep (the key in force stays)."""
        if self.signing is None:
            self.text("signing key refused: the ground link is not signed", dialect.MAV_SEVERITY_WARNING)
            return
        if not any(key):
            self.text("signing key refused: signing cannot be turned off", dialect.MAV_SEVERITY_WARNING)
            return
        if self.store_path is None:
            self.text("signing key refused: no --state-dir to keep it in", dialect.MAV_SEVERITY_WARNING)
            return
        old = self.signing.key
        self.signing.rotate(key)
        if not self.persist():
            self.signing.rotate(old)
            return
        self.text("signing key rotated", dialect.MAV_SEVERITY_NOTICE)

    # ------------------------------------------------------------------ persistent store

    def _read_store(self) -> store.Stored | None:
        """The store (None if there is none); one that fails validation is set aside as
        ``state.json.bad`` and said at start."""
        if self.store_path is None:
            return None
        self.store_path.parent.mkdir(parents=True, exist_ok=True)
        try:
            return store.load(self.store_path)
        except store.StoreError as exc:
            self.store_path.replace(self.store_path.with_name(self.store_path.name + ".bad"))
            self.start_notes.append((f"store refused: {exc}", dialect.MAV_SEVERITY_ERROR))
            return None

    def _with_stored_params(self, base: GncConfig, stored: store.Stored | None) -> GncConfig:
        """``base`` with the parameters set from the ground before a restart; ``base`` alone
        (and said) if they no longer make a valid configuration with it."""
        if stored is None or not stored.params:
            return base
        try:
            config = GncConfig.from_mapping({**parameters.fields_of(base), **stored.params}, where="store params")
        except ConfigError as exc:
            self.start_notes.append((f"stored params refused: {exc}", dialect.MAV_SEVERITY_ERROR))
            return base
        self.start_notes.append((f"{len(stored.params)} params from the store", dialect.MAV_SEVERITY_INFO))
        return config

    def restore(self) -> None:
        """Take back what the store kept (flightsw/store.py): the uploads, the signing streams
        (a replay of an upload seen before the restart stays refused) and, if the flight was
        under way, resume it. A store that fails validation is set aside as ``state.json.bad``
        and the flight software starts empty, saying so."""
        for text, severity in self.start_notes:
            self.text(text, severity)
        stored = self.stored
        if stored is None:
            return
        self.wind_table, self.landing_point, self.fence = stored.wind_table, stored.landing_point, stored.fence
        self.mission = stored.mission
        if self.signing is not None:
            self.ground.mav.signing.stream_timestamps.update(stored.signing_streams)
            if stored.signing_key is not None and stored.signing_key != self.signing.key:
                self.signing.rotate(stored.signing_key)
                self.text("signing key from the store (rotated in flight), not --key", dialect.MAV_SEVERITY_NOTICE)
        flying = stored.submode not in (Submode.STANDBY, Submode.DEPLOY, Submode.LANDED)
        if flying:
            self.pgnc.modes.resume(stored.submode)
        if self.landing_point is not None and self.rec is not None:
            log_landing_point(self.rec, self.landing_point.approach_heading_rad)
        self._fence_in_place()
        self.text(f"restored wind v{self.wind_table.version}, landing point "
                  f"{'set' if self.landing_point else 'none'}, {len(self.fence.polygons)} zones"
                  + (f", flight resumed from {stored.submode.name}" if flying else ""))

    def persist(self) -> bool:
        """Write the store (after an accepted upload, a submode change, a key rotation); False
        (and said) if it could not be written."""
        if self.store_path is None:
            return False
        streams = dict(self.ground.mav.signing.stream_timestamps) if self.signing is not None else {}
        rotated = self.signing.key if self.signing is not None and self.signing.key != self.key_at_start else None
        try:
            store.save(self.store_path, store.Stored(self.wind_table, self.landing_point, self.fence, streams,
                                                     self.submode, rotated, self.mission,
                                                     parameters.overrides(self.param_config, self.base_config)))
        except OSError as exc:
            self.text(f"store not written: {exc.strerror}", dialect.MAV_SEVERITY_ERROR)
            return False
        return True

    def poll_ground(self) -> None:
        now_s = time.monotonic()
        while (batch := recv_datagram(self.ground)) is not None:
            for msg in batch:
                self.handle_ground(msg, now_s)
        self._wind_actions(self.wind_rx.tick(now_s))
        self._mission_actions(self.mission_rx.tick(now_s))
        self._fence_actions(self.fence_rx.tick(now_s))
        self.send_params()
        if now_s - self.last_heartbeat_wall >= self.heartbeat_period_s:
            self.send_heartbeat(now_s)  # also while no frames run (before the flight, a paused simulator)

    def send_heartbeat(self, now_s: float) -> None:
        self.report_refusals()  # the refusals of the last second, if any
        self.last_heartbeat_wall = now_s
        base = dialect.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | dialect.MAV_MODE_FLAG_AUTO_ENABLED
        status = dialect.MAV_STATE_STANDBY if self.submode in (Submode.STANDBY, Submode.LANDED) else dialect.MAV_STATE_ACTIVE
        self.ground.mav.heartbeat_send(dialect.MAV_TYPE_PARAFOIL, dialect.MAV_AUTOPILOT_GENERIC, base,
                                       int(self.submode), status)
        if self.last_outputs is None:  # no frames yet: still tell the ground what is loaded
            self.send_status(None, 0.0)
            self._send_sys_status()
            self._send_current_mode()

    # ------------------------------------------------------------------ sensors and frames

    def run_frame(self, frame_index: int, t_s: float, tag: int, deadline_s: float | None = None) -> None:
        started, cpu_started = time.perf_counter(), time.thread_time()
        latest = self.intake.latest
        inputs = FrameInputs(t_s, latest.gps, latest.imu, latest.radalt, self.landing_point, self.wind_table,
                             self.fence)
        out, _ = self.pgnc.step(frame_index, inputs)
        self._frame = (out, t_s, tag)
        self.last_outputs = out
        with one_datagram(self.ground):  # this frame's telemetry in one datagram per ground peer
            self.pgnc.executive.run_io(frame_index, self.io)
            self.send_streams(frame_index, out, t_s)
            if out.faulted:
                self.report_faults()
            if out.submode != self.submode:
                previous, self.submode = self.submode, out.submode
                self.persist()
                self.ground.mav.parafoil_submode_change_send(int(t_s * 1e6), int(out.submode), int(previous),
                                                             out.nav.height_agl_m)
                self.text(f"submode {out.submode.name} at h={out.nav.height_agl_m:.0f} m")
                self._send_current_mode()
                self.send_heartbeat(time.monotonic())
        self.last_frame_t_s = t_s
        self.frames_run += 1
        elapsed_ms = (time.perf_counter() - started) * 1e3
        cpu_ms = (time.thread_time() - cpu_started) * 1e3
        now = time.monotonic()
        missed = deadline_s is not None and now > deadline_s
        stopped_ms = 0.0
        if self.host_watch is not None and elapsed_ms > self.pgnc.executive.frame_budget_ms:
            stopped_ms = self.host_watch.stopped_s(now - elapsed_ms * 1e-3, now) * 1e3
        if missed:
            window_ms = (self.host_watch.stopped_s(deadline_s - self.period_s, now) * 1e3
                         if self.host_watch is not None else float("nan"))
            print(f"[fsw] frame {frame_index} missed its deadline by {(now - deadline_s) * 1e3:.1f} ms (ran "
                  f"{elapsed_ms:.1f} ms, {cpu_ms:.1f} ms on the CPU clock; the machine stopped {window_ms:.1f} ms "
                  f"since the frame's start time; monotonic {now:.3f} s)", flush=True)
        self.pgnc.executive.record_frame(elapsed_ms, missed, cpu_ms, stopped_ms)

    # the I/O tasks of the task table, on the frame in self._frame
    def _io_lines(self) -> None:
        out, _, tag = self._frame
        self.bus.send(self.lines_out.frame(out.control.lines, tag))

    def _io_telemetry(self) -> None:
        out, t_s, _ = self._frame
        self.send_telemetry(out, t_s)
        self.send_task_timing(t_s)

    def _io_integrity(self) -> None:
        self.send_integrity(self._frame[1])

    def _io_heartbeat(self) -> None:
        now = time.monotonic()
        if now - self.last_heartbeat_wall >= self.heartbeat_period_s:
            self.send_heartbeat(now)

    def report_refusals(self) -> None:
        """One STATUSTEXT for the ground packets refused since the last one, at most every
        REFUSAL_TEXT_PERIOD_S: the refusal itself when it is the only one, else the count by
        reason and the last refused message."""
        if self.signing is None:
            return
        total, (told, told_wall) = self.signing.refused_total, self.refusals_told
        now = time.monotonic()
        if total == told or now - told_wall < REFUSAL_TEXT_PERIOD_S:
            return
        self.refusals_told = (total, now)
        if total - told == 1:
            self.text(f"refused {self.signing.last_refusal}", dialect.MAV_SEVERITY_WARNING)
        else:
            self.text(f"refused {total - told}, last {self.signing.last_refusal}",
                      dialect.MAV_SEVERITY_WARNING)
            counts = ", ".join(f"{n} {reason}" for reason, n in self.signing.refused.items() if n)
            print(f"[fsw] ground refusals since start: {counts}", flush=True)

    def _io_rerun(self) -> None:
        out, t_s, _ = self._frame
        self.log_rerun(out, t_s)

    def report_faults(self) -> None:
        """STATUSTEXT for each task with a new core fault (at most one per task per second)."""
        now = time.monotonic()
        for name, books in self.pgnc.executive.books.items():
            told, told_wall = self.faults_told.get(name, (0, -math.inf))
            if books.faults != told and now - told_wall >= FAULT_TEXT_PERIOD_S:
                self.faults_told[name] = (books.faults, now)
                self.text(f"{name} fault {books.faults}: {books.last_fault}", dialect.MAV_SEVERITY_ERROR)

    def send_streams(self, frame_index: int, out: FrameOutputs, t_s: float) -> None:
        """The standard messages due in this frame at their rates (flightsw/streams.py)."""
        for msg_id in self.streams.due(frame_index):
            self.stream_senders[msg_id](out, t_s)

    def _send_position(self, out: FrameOutputs, t_s: float) -> None:
        nav, gps = out.nav, self.intake.latest.gps
        if nav.valid and gps is not None:
            vn, ve, vd = nav.v_ned_mps
            hdg_cdeg = int(round(math.degrees(nav.euler_rad[2]) % 360.0 * 100)) % 36000
            self.ground.mav.global_position_int_send(
                int(t_s * 1e3) & 0xFFFFFFFF, int(round(gps.lat_deg * 1e7)), int(round(gps.lon_deg * 1e7)),
                int(round(gps.alt_m * 1e3)), int(round(nav.height_agl_m * 1e3)), int(round(vn * 100)),
                int(round(ve * 100)), int(round(vd * 100)), hdg_cdeg)

    def _send_attitude(self, out: FrameOutputs, t_s: float) -> None:
        nav = out.nav
        if nav.valid:
            self.ground.mav.attitude_send(int(t_s * 1e3) & 0xFFFFFFFF, *nav.euler_rad, *nav.omega_body_rad_s)

    def _send_sys_status(self, out: FrameOutputs | None = None, t_s: float | None = None) -> None:
        """SYS_STATUS: the sensors the flight software reads (present, used, healthy: a sample
        accepted within SENSOR_FRESH_S and no failure injected), the frame's load (its median
        time over the period, per mille), no battery, the ground refusals as comm errors."""
        latest, failures = self.intake.latest, self.intake.failures.active
        now = self.last_frame_t_s
        fresh = {bit: sample is not None and now is not None and now - sample.t_s <= SENSOR_FRESH_S and unit not in failures
                 for bit, sample, unit in ((SENSOR_GPS, latest.gps, dialect.FAILURE_UNIT_SENSOR_GPS),
                                           (SENSOR_GYRO | SENSOR_ACCEL, latest.imu, None),
                                           (SENSOR_BARO, latest.imu, dialect.FAILURE_UNIT_SENSOR_BARO))}
        present = SENSOR_GPS | SENSOR_GYRO | SENSOR_ACCEL | SENSOR_BARO
        health = sum(bit for bit, ok in fresh.items() if ok)
        load = min(1000, round(self.pgnc.executive.stats().p50_ms / (self.period_s * 1e3) * 1000))
        refused = min(0xFFFF, sum(self.signing.refused.values())) if self.signing is not None else 0
        self.ground.mav.sys_status_send(present, present, health, load, 0xFFFF, -1, -1, 0, refused, 0, 0, 0, 0)

    def _send_current_mode(self, out: FrameOutputs | None = None, t_s: float | None = None) -> None:
        """CURRENT_MODE: the submode as a custom mode (no standard mode fits a parafoil's submodes)."""
        self.ground.mav.current_mode_send(dialect.MAV_STANDARD_MODE_NON_STANDARD, int(self.submode), 0)

    def _send_available_modes(self, index: int) -> None:
        """AVAILABLE_MODES of one submode (``index`` 1..N) or of all (0): chosen by the manager, not the user."""
        modes = list(Submode)
        for k, mode in enumerate(modes, start=1):
            if index in (0, k):
                self.ground.mav.available_modes_send(len(modes), k, dialect.MAV_STANDARD_MODE_NON_STANDARD, int(mode),
                                                     dialect.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE, mode.name.encode())

    def _send_autopilot_version(self) -> None:
        major, minor, patch = (int(x) for x in (PACKAGE_VERSION.split(".") + ["0", "0"])[:3])
        self.ground.mav.autopilot_version_send(
            CAPABILITIES, (major << 24) | (minor << 16) | (patch << 8) | dialect.FIRMWARE_VERSION_TYPE_DEV,
            0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0)

    def send_telemetry(self, out: FrameOutputs, t_s: float) -> None:
        self.send_status(out, t_s)
        self.send_wind(out, t_s)
        self.send_guidance(out, t_s)

    def send_guidance(self, out: FrameOutputs, t_s: float) -> None:
        """PARAFOIL_GUIDANCE: the TERGUID logic's state and books (section 6.3), the plan in force."""
        st = self.pgnc.terminal_status
        plan_status = PLAN_STATUS.get(st.plan_status, dialect.PARAFOIL_PLAN_NONE)
        if st.backup_active:
            plan_status = dialect.PARAFOIL_PLAN_BACKUP
        self.ground.mav.parafoil_guidance_send(
            int(t_s * 1e6), int(out.submode), GUIDANCE_LAW.get(out.guidance.law, dialect.PARAFOIL_LAW_SIMPLE),
            plan_status, st.plan_method.encode()[:16], int(st.optimal_available), int(st.backup_active),
            min(st.pgui_cycle_counter, 255), min(st.sol_lost_counter, 65535), st.searches,
            min(st.suboptimal_accepted, 65535), min(st.suboptimal_after, 65535), min(st.backup_entries, 65535),
            min(st.backup_recoveries, 65535), st.solve_ms, out.guidance.energy_excess_m,
            min(len(self.pgnc.no_fly_zones()), 255))

    def send_wind(self, out: FrameOutputs, t_s: float) -> None:
        """PARAFOIL_WIND: the active table at the vehicle's height, the estimate and its sigma, the
        guidance's drift, the estimated air data and the position's sigma."""
        nav, drift = out.nav, out.guidance.drift_ne_m
        self.ground.mav.parafoil_wind_send(int(t_s * 1e6), self.wind_table.version, nav.height_agl_m,
                                           *nav.wind_table_ne_mps, *nav.wind_ne_mps, *drift,
                                           max(nav.wind_sigma_ne_mps), nav.airspeed_sl_mps, nav.sink_sl_mps,
                                           max(nav.pos_sigma_ned_m[:2]))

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
            hdg_cmd, hdr_cmd, left, right,
            *((self.signing.refused[r] for r in GROUND_REFUSAL_REASONS) if self.signing
              else (0,) * len(GROUND_REFUSAL_REASONS)),
            self.intake.failures.mask)

    def send_task_timing(self, t_s: float, index: int | None = None) -> None:
        """PARAFOIL_TASK_TIMING of one task: the next in round robin, or ``index``."""
        books = list(self.pgnc.executive.books.values())
        if index is None:
            index, self.task_cursor = self.task_cursor, (self.task_cursor + 1) % len(books)
        b = books[index]
        t = b.timing
        self.ground.mav.parafoil_task_timing_send(
            int(t_s * 1e6), index, len(books), b.spec.name.encode(), b.spec.divider, int(b.spec.beside),
            b.spec.budget_ms, t.count, t.percentile_ms(0.5), t.percentile_ms(0.99), t.max_ms, t.over_budget,
            b.slot_misses, b.faults)

    def send_integrity(self, t_s: float) -> None:
        ex, intake = self.pgnc.executive, self.intake
        stats = ex.stats()
        self.ground.mav.parafoil_integrity_send(
            int(t_s * 1e6), *(intake.check.refused[r] for r in REFUSAL_REASONS), intake.bad_datagrams,
            intake.duplicate_samples, ex.faults, stats.late_start, stats.over_budget,
            ex.books["pgui"].slot_misses, stats.cpu_p99_ms, stats.cpu_max_ms, stats.host_paused)

    def send_books(self) -> None:
        """Status, integrity and every task's timing: the flight's final books for the ground."""
        t_s = self.last_frame_t_s or 0.0
        if self.last_outputs is not None:
            self.send_status(self.last_outputs, t_s)
        self.send_integrity(t_s)
        for index in range(len(self.pgnc.executive.books)):
            self.send_task_timing(t_s, index)
        self.books_sent_frames = self.frames_run

    def log_rerun(self, out: FrameOutputs, t_s: float) -> None:
        import rerun as rr

        rr.set_time(TIMELINE, duration=t_s, recording=self.rec)
        self.rec_frames.log(out)
        self.rec.log("/fsw/executive/frame_p99_ms", rr.Scalars(self.pgnc.executive.stats().p99_ms))

    # ------------------------------------------------------------------ loops

    def read_sensors(self):
        """The messages of every queued sensor datagram, datagram by datagram (a bad one cannot
        eat the next), as they are read: a frame's batch runs its frame before the next read."""
        while (batch := recv_datagram(self.sensors, bookkeeping=False)) is not None:
            yield from batch

    def loop_lockstep(self) -> None:
        fds = [self.sensors.port, self.ground.port]
        frame_index = 0
        while self.running:
            readable, _, _ = select.select(fds, [], [], LOCKSTEP_IDLE_POLL_S)
            if not readable and self.frames_run != self.books_sent_frames:
                self.send_books()  # the simulator paused or landed: the ground gets the final books
            if self.sensors.port in readable:
                for msg in self.read_sensors():
                    closed = self.intake.take(msg, self.last_frame_t_s, self.landing_point)
                    if closed is None:
                        continue
                    verdict, t_s = closed
                    if verdict is Verdict.REPEAT:
                        # the simulator repeated a sample it got no answer for: answer again
                        if (again := self.lines_out.repeat()) is not None:
                            self.bus.send(again)
                    elif verdict is Verdict.ACCEPT:
                        self.run_frame(frame_index, t_s, timebase.frame_index(t_s))
                        frame_index += 1
            self.poll_ground()

    def loop_realtime(self) -> None:
        try:
            # a flight process outranks ground tools sharing the CPU; needs privilege, best effort
            os.nice(REALTIME_NICE)
        except OSError:
            self.text("could not raise the process priority; frame deadlines may slip under load")
        self.host_watch = HostWatch()
        clock = RealTimeClock(self.period_s)

        def idle(timeout_s: float) -> None:
            readable, _, _ = select.select([self.sensors.port, self.ground.port], [], [], timeout_s)
            if self.sensors.port in readable:
                for msg in self.read_sensors():
                    self.intake.take(msg, self.last_frame_t_s, self.landing_point)
            self.poll_ground()

        while self.running:
            frame_index, _ = clock.wait_next(idle)
            # frame time on the monotonic clock, the time base of the simulator's samples in real time
            t_s = clock.t0 + frame_index * self.period_s
            self.run_frame(frame_index, t_s, frame_index, clock.deadline_of(frame_index))

    def close(self) -> None:
        self.pgnc.close()
        if self.host_watch is not None:
            self.host_watch.close()
        try:
            self.send_books()
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass
        for closer in (self.sensors.close, self.ground.close, self.bus.shutdown):
            try:
                closer()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
        if self.rec is not None:
            self.rec.flush()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="parafoil-fsw", description="Parafoil flight software (PGNC) onboard process. Also: 'parafoil-fsw params --help' (the GNC parameter table).")
    p.add_argument("--sensors", default="udpin:127.0.0.1:14600", help="sensor link URL (default %(default)s)")
    p.add_argument("--ground", default="udpin:127.0.0.1:14550", help="ground link URL (default %(default)s)")
    p.add_argument("--key", help="signing key file (parafoil-gcs keygen); without it the ground link is unsigned")
    p.add_argument("--state-dir", metavar="DIR", help="keep the accepted uploads, the signing streams and whether "
                   "the flight is under way in DIR/state.json (written atomically) and resume from it at start; "
                   "without it nothing survives a restart")
    p.add_argument("--gnc", metavar="FILE", help="TOML file of GNC parameters (flightsw/config.py GncConfig keys; "
                   "unknown keys are errors); default: the built-in values")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true", default=True, help="one frame per simulator sample (default)")
    mode.add_argument("--realtime", action="store_true", help="frames on the monotonic clock at 25 Hz")
    add_bus_and_recording_arguments(p, "simulator")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["params"]:
        from flightsw.paramdoc import main as params_main

        return params_main(argv[1:])
    args = build_parser().parse_args(argv)
    stop_with_parent()
    try:
        fsw = FlightSoftware(args)
    except (ConfigError, LinkError, CanBusError, RecordingError, OSError) as exc:
        print(f"parafoil-fsw: {exc}", file=sys.stderr)
        return 2

    stop_on_signals(lambda: setattr(fsw, "running", False))
    try:
        fsw.loop_realtime() if args.realtime else fsw.loop_lockstep()
    finally:
        fsw.close()
        stats = fsw.pgnc.executive.stats()
        tasks = ", ".join(f"{name} p99 {b.timing.percentile_ms(0.99):.2f} max {b.timing.max_ms:.2f} ms "
                          f"({b.timing.over_budget} over budget, {b.slot_misses} slot misses, {b.faults} faults)"
                          for name, b in fsw.pgnc.executive.books.items())
        print(f"[fsw] stopped after {stats.count} frames, {stats.late_start} late starts, {stats.over_budget} over "
              f"budget, {stats.host_paused} host-paused, p99 {stats.p99_ms:.3f} ms, max {stats.max_ms:.2f} ms; {tasks}; refused "
              f"{dict(fsw.intake.check.refused) or 'none'}, {fsw.intake.bad_datagrams} bad datagrams", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
