"""One flight in-process, lockstep: the real flight-software cores against the simulated world.

The flight software is :class:`flightsw.pgnc.Pgnc` with the onboard task table and executive
(PGUI in its own rate group, run by :class:`flightsw.executive.InlineRunner`: in lockstep the
same flight as the onboard worker thread, bit for bit) fed by the onboard sensor intake
(:class:`flightsw.intake.SensorIntake`). The world is :class:`simulator.world.World`. Between
them: the sensor samples as MAVLink messages quantised as the wire quantises them
(:class:`links.inprocess.InProcessLink`; ``bytes_on_wire=True``: as datagrams of MAVLink bytes), the
lines as LINE_COMMAND CAN frames through the E2E codec, and the uplinked landing point, fence and
wind table quantised as their MAVLink items are. No sockets, no subprocesses, no clock.

``before_frame(k, flight)`` is called before frame ``k``'s samples are sent: tests use it
to inject packets on the link or to break a core, as a hostile peer or a bug would.
``after_frame(k, flight, truth)`` is called once frame ``k``'s line command is in, before the
world integrates it (``truth`` the world's truth the frame's samples came from,
``flight.last_outputs`` the flight software's outputs): a recorder reads, never writes.

A campaign shot (simulator/campaign/shot.py) flies a dispersed world through the optional
``vehicle``, ``sensor_noise``, ``sensor_bias`` and ``start_perturbation`` (passed to
:class:`simulator.world.World`). The result carries what a campaign row needs beyond the
touchdown: the touchdown velocity, every terminal-guidance search's class and time, whether
the Point-to-Target backup flew, the frame books (each frame's core time booked as the onboard
process books its frames).

Without ``config`` the flight flies the scenario's ``[gnc]`` table (the defaults for the keys it
does not give), as ``parafoil-gcs launch`` has the onboard process do; a refused table raises
:class:`flightsw.config.ConfigError` naming the scenario file and the key.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from flightsw.config import GncConfig
from flightsw.executive import InlineRunner
from flightsw.intake import SensorIntake
from flightsw.modes.submode import Submode
from flightsw.nav.sample_check import Verdict
from flightsw.pgnc import FrameInputs, FrameOutputs, Pgnc
from links import timebase
from links.can import codec as can_codec
from links.inprocess import InProcessLink
from links.mavlink.connection import COMPID_SIMULATOR, SYSID_SIMULATOR
from links.messages import REFUSAL_REASONS, LandingPoint
from flightsw.guidance.plan import STATUSES
from links.scenario import Scenario
from links.fence import uplinked
from links.wind_table import WindLayer, make_table
from simulator.sensors.models import SensorBias, SensorNoise
from simulator.vehicles.params import VehicleParams
from simulator.world import StartPerturbation, World, send_samples

MAX_FLIGHT_S = 3600.0
"""An in-process flight that has not touched down after this much simulated time stops (s)."""


def _f32(value: float) -> float:
    return float(np.float32(value))


def uplinked_landing_point(lp: LandingPoint) -> LandingPoint:
    """The landing point as the vehicle holds it after a MISSION_ITEM_INT (degE7, float32)."""
    return LandingPoint(round(lp.lat_deg * 1e7) * 1e-7, round(lp.lon_deg * 1e7) * 1e-7, _f32(lp.alt_m),
                        _f32(lp.approach_heading_deg))


def uplinked_layers(layers) -> tuple[WindLayer, ...]:
    """Wind layers as the vehicle holds them after WIND_TABLE_ITEM (float32 fields)."""
    return tuple(WindLayer(_f32(l.altitude_m), _f32(l.wind_north_mps), _f32(l.wind_east_mps)) for l in layers)


@dataclass
class FlightResult:
    touchdown: dict[str, Any] | None
    """As the simulator reports it (north_m, east_m, miss_m, heading_deg, ...); None if none."""
    frames: int
    submodes: list[tuple[float, str]] = field(default_factory=list)
    """(simulated time s, submode name) at each change."""
    books: dict[str, Any] = field(default_factory=dict)
    """The executive's timing and fault books (``frames``, ``tasks``)."""
    integrity: dict[str, Any] = field(default_factory=dict)
    """Refusals by reason, bad datagrams, duplicate samples."""
    touchdown_v_ned_mps: tuple[float, float, float] | None = None
    """Ground velocity of the vehicle at the frame after the ground crossing (NED, m/s; what the
    touchdown's ``ground_speed_mps`` and ``sink_mps`` are rounded from); None without a touchdown."""
    plans: dict[str, int] = field(default_factory=dict)
    """Terminal-guidance searches by the class of the plan they returned (every status of
    ``flightsw.guidance.plan.STATUSES``, zero included): ENEMNG searches and TERGUID active cycles."""
    search_ms: list[float] = field(default_factory=list)
    """Wall time of each terminal-guidance search (ms; one or two solves, what the PGUI cycle pays)."""
    backup_used: bool = False
    """The Point-to-Target backup flew at some frame (thesis section 6.1.2)."""
    backup_from: tuple[float, float] | None = None
    """(simulated time s, true height above the landing point m) of the first frame the backup
    flew; None if it never did."""
    flight_s: float = 0.0
    """Simulated time flown (s): the touchdown time, or where the flight stopped."""


class InProcessFlight:
    def __init__(self, scn: Scenario, seed: int | None = None, config: GncConfig | None = None,
                 before_frame: Callable[[int, "InProcessFlight"], None] | None = None, *,
                 vehicle: VehicleParams | None = None, sensor_noise: SensorNoise | None = None,
                 sensor_bias: SensorBias | None = None, start_perturbation: StartPerturbation | None = None,
                 after_frame: Callable[[int, "InProcessFlight", Any], None] | None = None,
                 bytes_on_wire: bool = False) -> None:
        self.config = config if config is not None else GncConfig.from_mapping(dict(scn.gnc), where=f"{scn.path}: gnc")
        self.world = World(scn, seed, vehicle=vehicle, sensor_noise=sensor_noise, sensor_bias=sensor_bias,
                           start_perturbation=start_perturbation)
        self.pgnc = Pgnc(self.config, InlineRunner(), wait_for_guidance=True)
        self.intake = SensorIntake(self.config)
        self.link = InProcessLink(SYSID_SIMULATOR, COMPID_SIMULATOR, bytes_on_wire)
        self.can_rx = can_codec.LineCommandReceiver()
        self.landing_point = uplinked_landing_point(scn.landing_point)
        self.wind_table = make_table(scn.wind_table_version, uplinked_layers(scn.wind_table))
        self.fence = uplinked(scn.fence)
        self.before_frame = before_frame
        self.after_frame = after_frame
        self.last_outputs: FrameOutputs | None = None
        self.plans = {status: 0 for status in STATUSES}
        self.search_ms: list[float] = []
        self.backup_used = False
        self._observe_searches()
        self.lines_out = can_codec.LineCommandSender()
        self._last_frame_t_s: float | None = None
        self._frames = 0

    def _observe_searches(self) -> None:
        """Book the class and wall time of every terminal-guidance search: the core's own search
        (``TerminalGuidance._search``) is wrapped on this flight's instance, its plan passed on
        unchanged, so the flight is the same whether anyone reads the books or not."""
        terminal = self.pgnc.terminal
        if terminal is None:
            return
        search = terminal._search

        def observed(inp):
            start = time.perf_counter()
            plan = search(inp)
            self.search_ms.append((time.perf_counter() - start) * 1e3)
            self.plans[plan.status] += 1
            return plan

        terminal._search = observed

    def _fsw(self) -> list:
        """The flight software's side: take the queued datagrams, run the frames they close;
        returns the CAN frames it sent."""
        sent = []
        for msg in self.link.receive():
            closed = self.intake.take(msg, self._last_frame_t_s, self.landing_point)
            if closed is None:
                continue
            verdict, t_s = closed
            if verdict is Verdict.ACCEPT:
                latest = self.intake.latest
                out, elapsed_ms = self.pgnc.step(self._frames, FrameInputs(t_s, latest.gps, latest.imu, latest.radalt,
                                                                           self.landing_point, self.wind_table,
                                                                           self.fence))
                self.pgnc.executive.record_frame(elapsed_ms)
                self.last_outputs, self._last_frame_t_s = out, t_s
                terminal = self.pgnc.terminal
                self.backup_used = self.backup_used or (terminal is not None and terminal.backup_active)
                self._frames += 1
                sent.append(self.lines_out.frame(out.control.lines, timebase.frame_index(t_s)))
            elif verdict is Verdict.REPEAT and (again := self.lines_out.repeat()) is not None:
                sent.append(again)
        return sent

    def run(self) -> FlightResult:
        world, submodes = self.world, []
        submode = Submode.STANDBY
        touchdown = touchdown_v = backup_from = None
        while world.t_s < MAX_FLIGHT_S:
            if self.before_frame is not None:
                self.before_frame(world.k, self)
            truth = world.truth()
            samples = world.samples(truth)
            command = None
            for _attempt in range(2):  # a batch the flight software did not answer is re-sent once
                send_samples(self.link, samples)
                for frame in self._fsw():
                    accepted = self.can_rx.accept(frame)
                    if accepted is not None and accepted.frame_tag == world.k % can_codec.FRAME_TAG_MODULO:
                        command = accepted.lines
                if command is not None:
                    break
            if command is None:
                raise RuntimeError(f"in-process flight: no line command for frame {world.k} (t={world.t_s:.2f} s)")
            if self.last_outputs is not None and self.last_outputs.submode != submode:
                submode = self.last_outputs.submode
                submodes.append((round(world.t_s, 2), submode.name))
            if self.backup_used and backup_from is None:
                backup_from = (round(world.t_s, 2), round(-float(truth.pos_ned_m[2]), 3))
            if self.after_frame is not None:
                self.after_frame(world.k, self, truth)
            before_pos, before_t = truth.pos_ned_m.copy(), world.t_s
            world.step(command)
            if world.on_ground:
                after = world.truth()
                touchdown = world.touchdown(before_pos, before_t, after)
                touchdown_v = tuple(float(v) for v in after.v_ned_mps)
                break
        refused = self.intake.check.refused
        return FlightResult(touchdown, self._frames, submodes, self.pgnc.executive.report(),
                            {"refused": {r: refused[r] for r in REFUSAL_REASONS},
                             "bad_datagrams": self.intake.bad_datagrams,
                             "duplicate_samples": self.intake.duplicate_samples},
                            touchdown_v_ned_mps=touchdown_v, plans=dict(self.plans), search_ms=list(self.search_ms),
                            backup_used=self.backup_used, backup_from=backup_from,
                            flight_s=touchdown["t_s"] if touchdown is not None else world.t_s)
