"""The PGNC chain (PNAV -> PMNG -> PGUI -> PCON) and its task table; pure, no I/O.

The onboard process (flightsw/app.py) feeds each frame's newest checked samples and uplinked
data in and takes the line command out; the in-process flight (simulator/campaign/inprocess.py)
flies the same object with :class:`flightsw.executive.InlineRunner`, the same flight bit for bit.
``task_table`` is the one place where rates, slots and budgets are declared.

PGUI is its own rate group (thesis 2.3 and 6.3: 2.5 Hz, every 10th frame): at its slot the
frame snapshots the guidance input (navigation state, submode, landing point, wind table)
and hands the cycle to the worker; the cycle's output (and the terminal guidance status
PMNG reads) is in force from the next slot on, 0.4 s later. PCON tracks the output in
force every frame; it is made for that delay (the pursuit point lives in the air frame of
the plan's time and is moved with the wind to the present frame).

Core faults (an exception, or a non-finite output refused by the frame's checks) are caught
by the executive: the faulty core is reset, and for up to ``GncConfig.fault_hold_s`` the
frame commands the last good lines, then neutral lines, until the chain runs clean again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

from flightsw.config import GncConfig
from flightsw.control.heading import NEUTRAL_OUTPUT, ControlInput, ControlOutput, HeadingControl
from flightsw.executive import CoreFault, Executive, InlineRunner, Runner, TaskSpec
from flightsw.guidance.final import FinalCorrections
from flightsw.guidance.interface import IDLE, GuidanceInput, GuidanceOutput
from flightsw.guidance.simple import SimpleGuidance
from flightsw.guidance.terminal import NO_STATUS, TerminalGuidance, TerminalStatus
from flightsw.guidance.zones import guidance_zones
from flightsw.modes.submode import ModeInput, Submode, SubmodeManager, energy_held
from flightsw.nav.estimator import FilterNav
from flightsw.nav.passthrough import NavInput, PassThroughNav
from links.messages import INVALID, NavState
from links.fence import NO_FENCE, Fence
from links.messages import GpsSample, ImuSample, LandingPoint, RadaltSample
from links.wind_table import NO_TABLE, WindTable


TERMINAL_MODES = (Submode.TERGUID, Submode.FINAL, Submode.FLARE)
"""Submodes flown on the direct-method plan when terminal guidance is on: the final
corrections and the flare keep re-planning to the landing point instead of jumping to
another law near the ground."""


def task_table(config: GncConfig) -> tuple[TaskSpec, ...]:
    """Rates, slots and budgets of the PGNC tasks and of the onboard process's I/O, in execution
    order (budget in ms; names fit PARAFOIL_TASK_TIMING's 8 characters).

    PGUI is a beside task: its budget is the worker's time for one cycle (an active TERGUID
    cycle solves up to twice); its result is taken up at its next slot, ``guidance_divider``
    frames (0.4 s) after it started. The I/O tasks run after the cores, in the onboard process
    only (flightsw/app.py):

    - ``lines``: the left/right line command on CAN, every frame;
    - ``tlm``: position, attitude, status and wind telemetry and one task's timing books, 5 Hz;
    - ``integ``: the integrity counters (PARAFOIL_INTEGRITY), 1 Hz;
    - ``hbeat``: the heartbeat, 1 Hz (and at most that often in wall time: lockstep runs faster);
    - ``rerun``: the internal status to the rerun recording, 5 Hz."""
    return (
        TaskSpec("pnav", divider=1, budget_ms=2.0),
        TaskSpec("pmng", divider=1, budget_ms=0.5),
        TaskSpec("pgui", divider=config.guidance_divider, budget_ms=config.guidance_budget_ms, beside=True),
        TaskSpec("pcon", divider=1, budget_ms=1.0),
        TaskSpec("lines", divider=1, budget_ms=0.5, io=True),
        TaskSpec("tlm", divider=5, budget_ms=2.0, io=True),
        TaskSpec("integ", divider=25, budget_ms=1.0, io=True),
        TaskSpec("hbeat", divider=25, budget_ms=0.5, io=True),
        TaskSpec("rerun", divider=5, budget_ms=5.0, io=True),
    )


@dataclass
class FrameInputs:
    """Newest checked data available at the start of a frame."""

    t_s: float
    gps: GpsSample | None = None
    imu: ImuSample | None = None
    radalt: RadaltSample | None = None
    landing_point: LandingPoint | None = None
    wind_table: WindTable = NO_TABLE
    fence: Fence = NO_FENCE
    """The uplinked no-fly zones (geodetic)."""


@dataclass(slots=True)  # built every frame: not frozen (a frozen record costs ~6x to build); read, never written
class FrameOutputs:
    nav: NavState
    submode: Submode
    guidance: GuidanceOutput
    control: ControlOutput
    faulted: bool = False
    """A core faulted in this frame: ``control`` holds the last good (or neutral) lines."""


def _finite(*values: float) -> bool:
    return all(map(math.isfinite, values))


def check_nav(nav: NavState) -> None:
    """CoreFault unless a valid navigation state is finite everywhere the chain reads it."""
    if nav.valid and not _finite(*nav.pos_ned_m, *nav.v_ned_mps, *nav.euler_rad, *nav.omega_body_rad_s,
                                 nav.height_agl_m, *nav.wind_ne_mps, nav.air_heading_rad, *nav.wind_table_ne_mps):
        raise CoreFault("PNAV returned a non-finite navigation state")


def check_guidance(out: GuidanceOutput) -> None:
    """CoreFault unless the guidance output PCON tracks is finite (NaN heading means pursuit)."""
    ok = _finite(out.hdr_ff_rad_s, out.t_plan_s, *out.wind_ne_mps)
    ok = ok and (_finite(*out.target_ne_m) if out.target_ne_m is not None else _finite(out.hdg_cmd_rad))
    if not ok:
        raise CoreFault("PGUI returned a non-finite guidance output")


def check_control(out: ControlOutput) -> None:
    lines = (out.lines.left, out.lines.right)
    if not (_finite(out.hdr_cmd_rad_s, *lines) and 0.0 <= lines[0] <= 1.0 and 0.0 <= lines[1] <= 1.0):
        raise CoreFault("PCON returned non-finite or out-of-range lines")


@dataclass(frozen=True, slots=True)
class _FrameTask:
    run: Callable[[], None]
    recover: Callable[[BaseException], None]


@dataclass(frozen=True, slots=True)
class _BesideTask:
    start: Callable[[], Callable[[], Any]]
    adopt: Callable[[Any], None]
    recover: Callable[[BaseException], None]


class Pgnc:
    """The four cores behind one executive. ``runner`` runs PGUI's cycles (default inline);
    ``wait_for_guidance`` is the lockstep rule (take up every cycle at its slot)."""

    def __init__(self, config: GncConfig | None = None, runner: Runner | None = None,
                 wait_for_guidance: bool = True) -> None:
        self.config = config if config is not None else GncConfig()
        self.nav = FilterNav(self.config) if self.config.nav_filter else PassThroughNav(self.config)
        self.modes = SubmodeManager(self.config)
        self.guidance = SimpleGuidance(self.config)
        self.control = HeadingControl(self.config)
        self.terminal = TerminalGuidance(self.config) if self.config.terminal_guidance else None
        self.final = FinalCorrections(self.config)
        self.terminal_status = NO_STATUS
        self._zones_key: tuple[Fence, LandingPoint | None, float] = (NO_FENCE, None, self.config.nfz_margin_m)
        self._zones: tuple = ()
        """The guidance's zones of the fence at the landing point, made when either changes."""
        self._in = FrameInputs(0.0)
        self._nav_state = INVALID
        self._guidance_out = IDLE
        self._control_out = NEUTRAL_OUTPUT
        self._last_good_control = NEUTRAL_OUTPUT
        self._last_good_t_s: float | None = None
        self._faults_before = 0
        self._guidance_config = self.config
        """The configuration of the guidance cycle in the worker (taken at its start)."""
        self._pending: GncConfig | None = None
        """A new configuration for the frame cores, taken at the next frame's start."""
        self._pending_guidance: GncConfig | None = None
        """... and for the guidance cores, at the next cycle's start."""
        self.executive = Executive(task_table(self.config), {
            "pnav": _FrameTask(self._run_nav, self._recover_nav),
            "pmng": _FrameTask(self._run_modes, self._recover_modes),
            "pgui": _BesideTask(self._start_guidance, self._adopt_guidance, self._recover_guidance),
            "pcon": _FrameTask(self._run_control, self._recover_control),
        }, frame_budget_ms=1e3 * self.config.frame_period_s, runner=runner or InlineRunner(),
            wait_for_beside=wait_for_guidance)

    def reconfigure(self, config: GncConfig) -> None:
        """Fly ``config`` from now on (a parameter set, flightsw/parameters.py): the frame cores
        from the next frame, the guidance cores from the next guidance cycle (one running in
        the worker finishes on the configuration it started with). The cores read their
        configuration when they use it, so every live parameter holds at once; those that
        shape what the cores are (``parameters.AT_START``) are not changed here."""
        self._pending = self._pending_guidance = config

    def _take_pending(self) -> None:
        config, self._pending = self._pending, None
        self.config = config
        for core in (self.nav, self.modes, self.control):
            core.config = config

    def _approach(self) -> float:
        lp = self._in.landing_point
        return lp.approach_heading_rad if lp is not None else 0.0

    # -- PNAV
    def _run_nav(self) -> None:
        i = self._in
        self._nav_state = INVALID  # what the rest of the frame sees if PNAV faults
        nav = self.nav.update(NavInput(i.t_s, i.gps, i.imu, i.radalt, i.landing_point, i.wind_table,
                                       self._control_out.command.delta_s))
        check_nav(nav)
        self._nav_state = nav

    def _recover_nav(self, error: BaseException) -> None:
        self.nav.reset()

    # -- PMNG
    def _run_modes(self) -> None:
        g = self._guidance_out
        self.modes.update(ModeInput(self._nav_state, self._approach(), g.energy_excess_m, g.dist_to_aim_m,
                                    self.terminal_status.optimal_available, g.loiter_excess_m, g.reach_margin_m,
                                    g.orbit_clear))

    def _recover_modes(self, error: BaseException) -> None:
        self.modes.reset_confirmations()  # the submode itself is kept: a fault never restarts the flight

    # -- PGUI (beside the frame)
    def no_fly_zones(self) -> tuple:
        """The fence's zones in the landing point's NED frame, grown by the margin (none without
        a landing point); remade only when the fence, the landing point or the margin changes."""
        key = (self._in.fence, self._in.landing_point, self._guidance_config.nfz_margin_m)
        old = self._zones_key
        if key[0] is not old[0] or key[1] is not old[1] or key[2] != old[2]:
            self._zones_key = key
            self._zones = (guidance_zones(key[0], key[1], key[2]) if key[1] is not None and key[0].polygons else ())
        return self._zones

    def _start_guidance(self) -> Callable[[], tuple[GuidanceOutput, TerminalStatus]]:
        if self._pending_guidance is not None:  # no cycle is running: the guidance cores take it now
            config, self._pending_guidance = self._pending_guidance, None
            self._guidance_config = self.guidance.config = self.final.config = config
            if self.terminal is not None:
                self.terminal.reconfigure(config)
        lp = self._in.landing_point
        inp = GuidanceInput(self._nav_state, self.modes.submode, self._approach(), self._in.wind_table,
                            lp.alt_m if lp is not None else 0.0, self.no_fly_zones())
        return lambda: self._guidance_cycle(inp)

    def _guidance_cycle(self, inp: GuidanceInput) -> tuple[GuidanceOutput, TerminalStatus]:
        """One PGUI cycle; runs in the worker and touches only the guidance cores."""
        mode, nav, config = inp.submode, inp.nav, self._guidance_config
        if mode == Submode.FINAL and config.final_law:
            return self.final.update(inp), self.terminal.status if self.terminal is not None else NO_STATUS
        if self.terminal is not None and mode in TERMINAL_MODES:
            return self.terminal.update(inp)
        out = self.guidance.update(inp)
        if self.terminal is None:
            return out, NO_STATUS
        if mode in (Submode.HOMING, Submode.ENEMNG) and nav.valid and nav.height_agl_m <= config.h_terguid_m:
            if energy_held(config, out.energy_excess_m, out.orbit_clear):
                return out, self.terminal.not_searching()  # PMNG would not take a plan yet: save the search
            return out, self.terminal.search_only(inp)
        return out, self.terminal.status

    def _adopt_guidance(self, result: tuple[GuidanceOutput, TerminalStatus]) -> None:
        out, status = result
        check_guidance(out)
        self._guidance_out, self.terminal_status = out, status

    def _recover_guidance(self, error: BaseException) -> None:
        if self.terminal is not None:
            self.terminal.reset()  # the next cycle searches afresh; the output in force stays until then

    # -- PCON
    def _run_control(self) -> None:
        out = self.control.update(ControlInput(self._nav_state, self.modes.submode, self._guidance_out))
        check_control(out)
        self._control_out = out

    def _recover_control(self, error: BaseException) -> None:
        self.control.reset()  # a tracker that faulted starts afresh
        self._control_out = NEUTRAL_OUTPUT

    # -- the frame
    def step(self, frame_index: int, inputs: FrameInputs) -> tuple[FrameOutputs, float]:
        """Run one frame; returns the outputs and the cores' execution time (ms)."""
        self._in = inputs
        if self._pending is not None:
            self._take_pending()
        elapsed_ms = self.executive.run_frame(frame_index)
        faults = self.executive.faults
        faulted, self._faults_before = faults != self._faults_before, faults
        if not faulted:
            self._last_good_control, self._last_good_t_s = self._control_out, inputs.t_s
            control = self._control_out
        elif self._last_good_t_s is not None and inputs.t_s - self._last_good_t_s <= self.config.fault_hold_s:
            control = self._last_good_control
        else:
            control = NEUTRAL_OUTPUT
        return FrameOutputs(self._nav_state, self.modes.submode, self._guidance_out, control, faulted), elapsed_ms

    def close(self) -> None:
        """Stop the guidance worker (after its running cycle ends)."""
        self.executive.drain()
        self.executive.runner.close()
