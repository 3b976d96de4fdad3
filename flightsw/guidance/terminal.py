"""PGUI in TERGUID: the direct-method plan in the guidance slot (thesis sections 6.1 and 6.3).

Every PGUI cycle (2.5 Hz) in ENEMNG the generator searches for an optimal plan (the ENEMNG
exit condition of section 6.2); in TERGUID the plan is recomputed only on "active" cycles:
every ``opt_sol_cycles`` PGUI cycles (PguiCycCounter, 15 cycles = 6 s), and on every cycle
while the last search failed (SolLostCounter). A not-acceptable result keeps the plan in
force; after ``backup_trg_thrs`` failed cycles in a row the Point-to-Target backup is flown.
Between active cycles ("idle" cycles) the plan in force is followed: PCON pursues the plan's
wind-fixed path a look-ahead ahead of the plan time, expressed in the current air frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsw.config import GncConfig
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.plan import Plan
from flightsw.guidance.problem import GuidanceProblem, StartState, TargetState, WindTable
from flightsw.guidance.simple import GuidanceInput, GuidanceOutput, wind_drift_ne_m
from flightsw.guidance.solver import solve
from links.messages import NavState
from links.wind_table import WindTable as UplinkedTable

ACCEPTED = ("optimal", "suboptimal")
PATH_SAMPLES = 24


@dataclass(frozen=True, slots=True)
class TerminalStatus:
    """What the terminal guidance did on its last cycle (for PMNG and telemetry)."""

    optimal_available: bool
    """The last search returned an optimal plan (ENEMNG exit condition, section 6.2)."""
    plan_status: str
    """Status of the plan in force: optimal, suboptimal, backup, or none."""
    plan_method: str
    pgui_cycle_counter: int
    sol_lost_counter: int
    backup_active: bool
    solve_ms: float


NO_STATUS = TerminalStatus(False, "none", "none", 0, 0, False, 0.0)


def _wind_for_solver(table: UplinkedTable) -> WindTable | None:
    if not table.layers:
        return None
    return WindTable(np.array([l.altitude_m for l in table.layers]), np.array([l.wind_north_mps for l in table.layers]),
                     np.array([l.wind_east_mps for l in table.layers]))


class TerminalGuidance:
    """The direct-method generator with the TERGUID active/idle logic; holds the plan in force."""

    def __init__(self, config: GncConfig, params: GuidanceParams | None = None) -> None:
        self.config = config
        self.params = params if params is not None else GuidanceParams()
        self.plan: Plan | None = None
        self.plan_t0_s = 0.0
        self.pgui_cycle_counter = 0
        self.sol_lost_counter = 0
        self.backup_active = False
        self.status = NO_STATUS
        self._wind_cache: tuple[int, WindTable | None] = (-1, None)

    def _problem(self, nav: NavState, approach_rad: float, table: UplinkedTable) -> GuidanceProblem:
        if self._wind_cache[0] != table.version:
            self._wind_cache = (table.version, _wind_for_solver(table))
        return GuidanceProblem(
            StartState(nav.pos_ned_m[0], nav.pos_ned_m[1], nav.air_heading_rad, nav.omega_body_rad_s[2]),
            TargetState(0.0, 0.0, approach_rad), self.config.airspeed_mps,
            altitude_m=max(nav.height_agl_m, 1.0), sink_rate_mps=self.config.sink_mps, wind=self._wind_cache[1])

    def _search(self, inp: GuidanceInput) -> Plan:
        return solve(self._problem(inp.nav, inp.approach_heading_rad, inp.wind_table), self.params, self.plan)

    def search_only(self, inp: GuidanceInput) -> TerminalStatus:
        """ENEMNG: look for an optimal plan (adopted as the first TERGUID plan if found)."""
        plan = self._search(inp)
        if plan.status == "optimal":
            self.plan, self.plan_t0_s = plan, inp.nav.t_s
        self.status = TerminalStatus(plan.status == "optimal", self.plan.status if self.plan else "none",
                                     plan.method, 0, 0, False, plan.solve_ms)
        return self.status

    def update(self, inp: GuidanceInput) -> tuple[GuidanceOutput, TerminalStatus]:
        """One PGUI cycle in TERGUID (section 6.3)."""
        c = self.config
        self.pgui_cycle_counter = self.pgui_cycle_counter % c.opt_sol_cycles + 1
        active = self.plan is None or self.pgui_cycle_counter == 1 or self.sol_lost_counter > 0
        solve_ms = 0.0
        found = False
        if active:
            plan = self._search(inp)
            solve_ms = plan.solve_ms
            if plan.status in ACCEPTED or (plan.status == "backup" and self.plan is None):
                self.plan, self.plan_t0_s = plan, inp.nav.t_s
                self.sol_lost_counter = 0
                self.backup_active = plan.status == "backup"
                found = plan.status == "optimal"
            else:
                self.sol_lost_counter += 1
                if self.sol_lost_counter >= c.backup_trg_thrs:
                    self.backup_active = True
        self.status = TerminalStatus(found, self.plan.status if self.plan else "none",
                                     self.plan.method if self.plan else "none", self.pgui_cycle_counter,
                                     self.sol_lost_counter, self.backup_active, solve_ms)
        return self._follow(inp), self.status

    def _follow(self, inp: GuidanceInput) -> GuidanceOutput:
        c, nav = self.config, inp.nav
        n, e = nav.pos_ned_m[0], nav.pos_ned_m[1]
        if self.backup_active or self.plan is None:
            # Point-to-Target (6.1.2): straight at the landing point's air position
            drift_n, drift_e = wind_drift_ne_m(inp.wind_table, max(nav.height_agl_m, 0.0), c.sink_mps)
            return GuidanceOutput(float("nan"), 0.0, (-drift_n, -drift_e), nav.t_s, nav.wind_ne_mps, 0.0,
                                  math.hypot(n, e), (-drift_n, -drift_e), ((n, e), (-drift_n, -drift_e)))
        plan = self.plan
        tau = min(max(nav.t_s - self.plan_t0_s, 0.0), plan.path_time_s)
        lookahead = tau + c.lookahead_s
        wf_now = plan.position_wf_at(tau)
        ground_now = np.array([np.interp(tau, plan.t_s, plan.north_m), np.interp(tau, plan.t_s, plan.east_m)])
        offset = wf_now - ground_now  # wind-fixed minus ground position along the plan at this time
        if lookahead <= plan.path_time_s:
            target_wf = plan.position_wf_at(lookahead)
        else:  # past the end: on along the final heading
            end = plan.position_wf_at(plan.path_time_s)
            beyond = (lookahead - plan.path_time_s) * c.airspeed_mps
            target_wf = end + beyond * np.array([math.cos(inp.approach_heading_rad), math.sin(inp.approach_heading_rad)])
        target = target_wf - offset  # the same point in the air frame of this instant
        idx = np.linspace(0, len(plan.t_s) - 1, PATH_SAMPLES).astype(int)
        path = tuple((float(a), float(b)) for a, b in zip(plan.north_m[idx], plan.east_m[idx]))
        return GuidanceOutput(float("nan"), 0.0, (float(target[0]), float(target[1])), nav.t_s, nav.wind_ne_mps,
                              0.0, math.hypot(n, e), (float(plan.north_m[-1]), float(plan.east_m[-1])), path)
