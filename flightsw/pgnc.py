"""The PGNC chain (PNAV -> PMNG -> PGUI -> PCON) and its task table; pure, no I/O.

The onboard process (flightsw/app.py) feeds each frame's newest samples and uplinked data
in and takes the line command out; the Monte Carlo campaign can fly the same object
in-process. TASK_TABLE is the one place where rates and budgets are declared.
"""

from __future__ import annotations

from dataclasses import dataclass

from flightsw.config import GncConfig
from flightsw.control.heading import NEUTRAL_OUTPUT, ControlInput, ControlOutput, HeadingControl
from flightsw.executive import Executive, TaskSpec
from flightsw.guidance.interface import IDLE, GuidanceInput, GuidanceOutput
from flightsw.guidance.simple import SimpleGuidance
from flightsw.guidance.terminal import NO_STATUS, TerminalGuidance
from flightsw.modes.submode import ModeInput, Submode, SubmodeManager
from flightsw.nav.passthrough import NavInput, PassThroughNav
from links.messages import INVALID, NavState
from links.messages import GpsSample, ImuSample, LandingPoint, RadaltSample
from links.wind_table import NO_TABLE, WindTable


TERMINAL_MODES = (Submode.TERGUID, Submode.FINAL, Submode.FLARE)
"""Submodes flown on the direct-method plan when terminal guidance is on: the final
corrections and the flare keep re-planning to the landing point instead of jumping to
another law near the ground."""


def task_table(config: GncConfig) -> tuple[TaskSpec, ...]:
    """Rates and budgets of the PGNC tasks, in execution order (budget in ms)."""
    return (
        TaskSpec("pnav", divider=1, budget_ms=2.0),
        TaskSpec("pmng", divider=1, budget_ms=0.5),
        TaskSpec("pgui", divider=config.guidance_divider, budget_ms=20.0),
        TaskSpec("pcon", divider=1, budget_ms=1.0),
    )


@dataclass
class FrameInputs:
    """Newest data available at the start of a frame."""

    t_s: float
    gps: GpsSample | None = None
    imu: ImuSample | None = None
    radalt: RadaltSample | None = None
    landing_point: LandingPoint | None = None
    wind_table: WindTable = NO_TABLE


@dataclass(frozen=True, slots=True)
class FrameOutputs:
    nav: NavState
    submode: Submode
    guidance: GuidanceOutput
    control: ControlOutput


class Pgnc:
    def __init__(self, config: GncConfig | None = None) -> None:
        self.config = config if config is not None else GncConfig()
        self.nav = PassThroughNav(self.config)
        self.modes = SubmodeManager(self.config)
        self.guidance = SimpleGuidance(self.config)
        self.control = HeadingControl(self.config)
        self.terminal = TerminalGuidance(self.config) if self.config.terminal_guidance else None
        self.terminal_status = NO_STATUS
        self._in = FrameInputs(0.0)
        self._nav_state = INVALID
        self._guidance_out = IDLE
        self._control_out = NEUTRAL_OUTPUT
        self.executive = Executive(task_table(self.config), {
            "pnav": self._run_nav, "pmng": self._run_modes, "pgui": self._run_guidance, "pcon": self._run_control,
        }, frame_budget_ms=1e3 * self.config.frame_period_s)

    def _approach(self) -> float:
        lp = self._in.landing_point
        return lp.approach_heading_rad if lp is not None else 0.0

    def _run_nav(self) -> None:
        i = self._in
        self._nav_state = self.nav.update(NavInput(i.t_s, i.gps, i.imu, i.radalt, i.landing_point, i.wind_table))

    def _run_modes(self) -> None:
        g = self._guidance_out
        self.modes.update(ModeInput(self._nav_state, self._approach(), g.energy_excess_m, g.dist_to_aim_m,
                                    self.terminal_status.optimal_available))

    def _run_guidance(self) -> None:
        lp = self._in.landing_point
        inp = GuidanceInput(self._nav_state, self.modes.submode, self._approach(), self._in.wind_table,
                            lp.alt_m if lp is not None else 0.0)
        mode, nav = inp.submode, inp.nav
        if self.terminal is not None and mode in TERMINAL_MODES:
            self._guidance_out, self.terminal_status = self.terminal.update(inp)
            return
        self._guidance_out = self.guidance.update(inp)
        if (self.terminal is not None and mode in (Submode.HOMING, Submode.ENEMNG) and nav.valid
                and nav.height_agl_m <= self.config.h_terguid_m):
            self.terminal_status = self.terminal.search_only(inp)

    def _run_control(self) -> None:
        self._control_out = self.control.update(ControlInput(self._nav_state, self.modes.submode, self._guidance_out))

    def step(self, frame_index: int, inputs: FrameInputs) -> tuple[FrameOutputs, float]:
        """Run one frame; returns the outputs and the cores' execution time (ms)."""
        self._in = inputs
        elapsed_ms = self.executive.run_frame(frame_index)
        return FrameOutputs(self._nav_state, self.modes.submode, self._guidance_out, self._control_out), elapsed_ms
