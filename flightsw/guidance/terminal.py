"""PGUI in TERGUID: the direct-method plan in the guidance slot (thesis sections 6.1 and 6.3).

Every PGUI cycle (2.5 Hz) in ENEMNG the generator searches for an optimal plan (the ENEMNG
exit condition of section 6.2); in TERGUID the plan is recomputed only on "active" cycles:
every ``opt_sol_cycles`` PGUI cycles (PguiCycCounter, 15 cycles = 6 s), and on every cycle
while the last search failed (SolLostCounter). A not-acceptable result keeps the plan in
force, and so does a sub-optimal one until ``suboptimal_trg_thrs`` searches in a row have
failed (SuboptimalTrgThrs, 5 in the thesis; 1 accepts it at once); after ``backup_trg_thrs``
failed cycles in a row the Point-to-Target backup is flown, and the search goes on every
cycle: the first accepted plan ends the backup (recovery).
Between active cycles ("idle" cycles) the plan in force is followed: PCON pursues the plan's
wind-fixed path a look-ahead ahead of the vehicle's place on it, in the current air frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from flightsw.config import GncConfig
from flightsw.guidance.final import FinalCorrections, overshoot_brakes
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.plan import Plan
from flightsw.guidance.problem import GuidanceProblem, StartState, TargetState
from flightsw.guidance.interface import (GuidanceInput, GuidanceOutput, bias_correlation_m, planning_air_data,
                                        still_air, wind_bias_ne_mps)
from flightsw.guidance.solver import solve
from flightsw.guidance.wind_frame import descent_drift_ne_m, descent_time_and_airspeed, fall_time_s

ACCEPTED = ("optimal", "suboptimal")
TURN_SINK_MIN_CHANGE_S = 1.0
"""Below this shortening of T_m by the plan's turns, the first plan is kept (s)."""
PROGRESS_BACK_S = 5.0
PROGRESS_AHEAD_S = 20.0
"""Window (s of plan time) searched around the last progress for the vehicle's place on the plan."""
PATH_SAMPLES = 64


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
    searches: int = 0
    """Plan searches since start (ENEMNG's and TERGUID's active cycles); the counts below are
    cumulative too, the flight's books (telemetry sees every event whatever it drops)."""
    suboptimal_accepted: int = 0
    """Sub-optimal plans put in force (SuboptimalTrgThrs reached)."""
    suboptimal_after: int = 0
    """Failed searches in a row, the accepting one included, before the last sub-optimal plan
    was put in force (SuboptimalTrgThrs when the threshold decided it; 0: none yet)."""
    backup_entries: int = 0
    """Times the Point-to-Target backup was entered (BackupTrgThrs failed searches, or no plan
    at a forced TERGUID entry)."""
    backup_recoveries: int = 0
    """Times a plan was found again in the backup and put in force (the recovery of 6.3)."""


NO_STATUS = TerminalStatus(False, "none", "none", 0, 0, False, 0.0)


class TerminalGuidance:
    """The direct-method generator with the TERGUID active/idle logic; holds the plan in force."""

    def __init__(self, config: GncConfig, params: GuidanceParams | None = None) -> None:
        self.config = config
        # the thesis' strategy alone (SPO then TPO) unless the configuration allows the fallback
        self.params = params if params is not None else GuidanceParams(
            use_fallback=bool(config.guidance_fallback), fallback_margin_guard_s=config.fallback_margin_guard_s,
            fallback_margin_floor_mps=config.fallback_margin_floor_mps, fallback_loiter_radii=config.fallback_loiter_radii)
        self.plan: Plan | None = None
        self.plan_t0_s = 0.0
        self._tau_s = 0.0
        self.pgui_cycle_counter = 0
        self.sol_lost_counter = 0
        self.backup_active = False
        self.status = NO_STATUS
        self._books = dict(searches=0, suboptimal_accepted=0, suboptimal_after=0, backup_entries=0,
                           backup_recoveries=0)
        """The cumulative counts of TerminalStatus (kept through :meth:`reset`: they are the flight's)."""
        self._final_times_s: dict[tuple[float, float], float] = {}
        self._final_leg_dropped = False
        """With ``terguid_final_leg``: the final approach fix was once out of reach (the pre-check
        of eq. 227 failed on it), so the plans end at the landing point from then on."""

    def reset(self) -> None:
        """Drop the plan in force and the counters (after a fault): the next cycle searches afresh."""
        self.plan, self.plan_t0_s, self._tau_s = None, 0.0, 0.0
        self.pgui_cycle_counter = self.sol_lost_counter = 0
        self.backup_active = False
        self._final_leg_dropped = False
        self.status = NO_STATUS

    def reconfigure(self, config: GncConfig) -> None:
        """Plan with ``config`` from the next cycle on (live parameters; flightsw/pgnc.py)."""
        self.config = config
        self._final_times_s.clear()  # computed with the old h_final_m

    def descent(self, height_m: float, landing_alt_m: float, airspeed_mps: float | None = None,
                sink_mps: float | None = None) -> tuple[float, float]:
        """Time to the ground (s) and mean horizontal airspeed (m/s) over the remaining descent,
        for the sea-level airspeed and sink given (default: the configured ones).

        Airspeed and sink scale with 1/sqrt(sigma) (same lift in thinner air), so the glide
        ratio and the air path, V * T, do not depend on density but the time does: the
        configured sea-level values would overestimate T, and with it the wind drift, by 4.4 %
        from 1500 m above a landing point at 150 m (the sink up there is 8 % faster;
        wind_frame.fall_time_s)."""
        c = self.config
        return descent_time_and_airspeed(height_m, c.airspeed_mps if airspeed_mps is None else airspeed_mps,
                                         c.sink_mps if sink_mps is None else sink_mps, landing_alt_m)

    def _final_time_s(self, landing_alt_m: float, sink_mps: float) -> float:
        """Time (s) to the ground from the final-corrections height ``h_final_m``: :meth:`descent`
        of a height that is the same on every cycle, so it is computed once per landing altitude
        (m above mean sea level) and sea-level sink (m/s)."""
        key = (landing_alt_m, sink_mps)
        t_s = self._final_times_s.get(key)
        if t_s is None:
            if len(self._final_times_s) > 64:  # an estimated sink changes every cycle
                self._final_times_s.clear()
            t_s = self._final_times_s[key] = fall_time_s(self.config.h_final_m, sink_mps, landing_alt_m)
        return t_s

    def _problem(self, inp: GuidanceInput, final_leg: bool = True) -> tuple[GuidanceProblem, float]:
        """This cycle's guidance problem and the time of the straight final leg after it (s).

        The plan ends at the landing point's air position on the approach heading; with
        ``terguid_final_leg`` (and Final Corrections on), above h_ThrsT2FC it ends instead at the
        final approach fix: the point of the approach line whose straight glide from h_ThrsT2FC
        reaches the landing point's air position, ``h_final V / sink`` before it in the air frame
        of touchdown (the frame the solver plans in, eqs. 199-201), in the time left above
        h_ThrsT2FC. The vehicle then comes to the gate of section 6.2 on the approach heading.
        ``V`` is the airspeed at ``fc_delta_s_trim``, the deflection Final Corrections are to
        hold there, ``sink`` the planning sink with its floor, or the estimate as it is where the
        air is still (``sink_still_air_rms_mps``; in gusty air the estimate placed the fix
        further out for a slow canopy and cost the windy tuning seeds, README).
        Once the fix is out of reach (``final_leg`` False, or the latch of :meth:`_search`) the
        plan ends at the landing point."""
        nav = inp.nav
        bias = wind_bias_ne_mps(nav)
        # the uplinked table as it is (shared, never copied): the knowledge error rides beside it
        wind = inp.wind_table if inp.wind_table.layers or bias != (0.0, 0.0) else None
        h = max(nav.height_agl_m, 1.0)
        v_sl, sink_sl = planning_air_data(self.config, nav)
        t_ground, airspeed = self.descent(h, inp.landing_alt_m, v_sl, sink_sl)
        # slack in hand above the final-corrections height, none left by the time FINAL starts
        # (with terminal_time_margin_low, a fraction of the time to the ground kept below it too)
        c, chi = self.config, inp.approach_heading_rad
        t_final = t_ground if h <= c.h_final_m else self._final_time_s(inp.landing_alt_m, sink_sl)
        t_m = (t_ground - c.terminal_time_margin * (t_ground - t_final)
               - self._slack_low(nav) * min(t_ground, t_final))
        leg_s, target = 0.0, TargetState(0.0, 0.0, chi)
        if final_leg and c.terguid_final_leg and c.final_corrections and h > c.h_final_m:
            leg_s = t_final
            v_leg = c.braked_airspeed_mps(v_sl, c.fc_delta_s_trim)
            # the straight glide's air path (density-free); in still air at the sink as it is
            leg_sink = planning_air_data(c, nav, floor=False)[1] if still_air(c, nav) else sink_sl
            leg_m = c.h_final_m * v_leg / leg_sink
            target = TargetState(-leg_m * math.cos(chi), -leg_m * math.sin(chi), chi)
        return GuidanceProblem(
            StartState(nav.pos_ned_m[0], nav.pos_ned_m[1], nav.air_heading_rad, nav.omega_body_rad_s[2]),
            target, airspeed, maneuver_time_s=t_m - leg_s,
            altitude_m=h, sink_rate_mps=h / t_m, wind=wind, wind_bias_ne_mps=bias,
            wind_bias_correlation_m=bias_correlation_m(self.config), no_fly_zones=inp.no_fly_zones), leg_s

    def _slack_low(self, nav) -> float:
        """The fraction of the time to the ground kept in hand below h_final_m (-):
        ``terminal_time_margin_low``, or ``terminal_time_margin_low_still`` (when not negative)
        where the air is vertically still and, with ``terminal_time_margin_calm_mps``, the wind
        at the vehicle lighter than that."""
        c = self.config
        calm = c.terminal_time_margin_calm_mps <= 0.0 or math.hypot(*nav.wind_ne_mps) < c.terminal_time_margin_calm_mps
        if c.terminal_time_margin_low_still >= 0.0 and still_air(c, nav) and calm:
            return c.terminal_time_margin_low_still
        return c.terminal_time_margin_low

    def _search(self, inp: GuidanceInput) -> Plan:
        """Solve, then once more with the time the plan's own turns leave (eq. 50).

        Turning sinks ``sink_per_hdr_m * |hdr|`` faster than straight flight, so a plan with
        much turning reaches the ground before T_m; the second solve uses the time that the
        first plan's mean |hdr| gives. Plans that barely turn are kept as they are.

        With ``terguid_final_leg``, a pre-check (227) that fails on the final approach fix is
        tried again on the landing point, and the plans end there for the rest of the flight
        (until a :meth:`reset`): a vehicle short of the fix's energy makes for the target
        rather than for a point it cannot reach."""
        problem, leg_s = self._problem(inp, final_leg=not self._final_leg_dropped)
        plan = solve(problem, self.params, self.plan)
        if plan.status == "backup" and leg_s:  # the final approach fix is out of reach: the landing point
            self._final_leg_dropped = True
            problem, leg_s = self._problem(inp, final_leg=False)
            plan = solve(problem, self.params, self.plan)
        if plan.status == "backup" or plan.hdr_rad_s.size == 0:
            return plan
        extra_sink = self.config.sink_per_hdr_m * float(np.mean(np.abs(plan.hdr_rad_s)))
        maneuver_m = problem.altitude_m - (self.config.h_final_m if leg_s else 0.0)  # height the plan itself spends
        sink = maneuver_m / problem.maneuver_time_s
        t_turning = problem.maneuver_time_s * sink / (sink + extra_sink)
        if problem.maneuver_time_s - t_turning < TURN_SINK_MIN_CHANGE_S:
            return plan
        second = solve(replace(problem, maneuver_time_s=t_turning,
                               sink_rate_mps=problem.altitude_m / (t_turning + leg_s)), self.params, self.plan)
        return second if second.status in ACCEPTED or plan.status not in ACCEPTED else plan

    def search_only(self, inp: GuidanceInput) -> TerminalStatus:
        """ENEMNG: look for an optimal plan (adopted as the first TERGUID plan if found)."""
        plan = self._search(inp)
        self._books["searches"] += 1
        if plan.status == "optimal":
            self.plan, self.plan_t0_s, self._tau_s = plan, inp.nav.t_s, 0.0
        self.status = TerminalStatus(plan.status == "optimal", self.plan.status if self.plan else "none",
                                     plan.method, 0, 0, False, plan.solve_ms, **self._books)
        return self.status

    def not_searching(self) -> TerminalStatus:
        """ENEMNG with more energy than TERGUID may start with: no search this cycle, so no
        optimal plan on offer (the books unchanged)."""
        self.status = replace(self.status, optimal_available=False)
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
            books = self._books
            books["searches"] += 1
            solve_ms = plan.solve_ms
            # SuboptimalTrgThrs: a sub-optimal plan counts as a failed search until this one
            # would be the threshold's failure in a row
            suboptimal_ok = plan.status == "suboptimal" and self.sol_lost_counter + 1 >= c.suboptimal_trg_thrs
            if plan.status == "optimal" or suboptimal_ok or (plan.status == "backup" and self.plan is None):
                was_backup = self.backup_active
                if suboptimal_ok:
                    books["suboptimal_accepted"] += 1
                    books["suboptimal_after"] = self.sol_lost_counter + 1
                self.plan, self.plan_t0_s, self._tau_s = plan, inp.nav.t_s, 0.0
                self.sol_lost_counter = 0
                self.backup_active = plan.status == "backup"
                books["backup_entries"] += self.backup_active and not was_backup
                books["backup_recoveries"] += was_backup and not self.backup_active
                found = plan.status == "optimal"
            else:
                self.sol_lost_counter += 1
                if self.sol_lost_counter >= c.backup_trg_thrs and not self.backup_active:
                    self.backup_active = True
                    books["backup_entries"] += 1
        self.status = TerminalStatus(found, self.plan.status if self.plan else "none",
                                     self.plan.method if self.plan else "none", self.pgui_cycle_counter,
                                     self.sol_lost_counter, self.backup_active, solve_ms, **self._books)
        return self._follow(inp), self.status

    def _glide_brakes(self, inp: GuidanceInput, switch: int, ahead_m: float) -> float:
        """Final Corrections' brakes for a glide that has ``ahead_m`` of air path still to fly
        (NaN, the submode's deflection, when ``switch`` is off or above h_final_m): the overshoot
        is the air path the height leaves (the estimated sink as it is) less ``ahead_m``."""
        c, nav = self.config, inp.nav
        if not switch or nav.height_agl_m > c.h_final_m:
            return float("nan")
        v_sl, sink_sl = planning_air_data(c, nav, floor=False)
        t_s, airspeed = descent_time_and_airspeed(max(nav.height_agl_m, 1.0), v_sl, sink_sl, inp.landing_alt_m)
        return overshoot_brakes(c, airspeed * t_s - ahead_m, t_s)

    def _backup_brakes(self, inp: GuidanceInput, aim_ne_m: tuple[float, float]) -> float:
        """The backup's brakes (``GncConfig.backup_brakes``): the glide ahead is the straight
        distance to the aim point."""
        n, e = inp.nav.pos_ned_m[0], inp.nav.pos_ned_m[1]
        return self._glide_brakes(inp, self.config.backup_brakes, math.hypot(aim_ne_m[0] - n, aim_ne_m[1] - e))

    def _plan_brakes(self, inp: GuidanceInput, plan: Plan, tau_s: float) -> float:
        """The plan follower's brakes (``GncConfig.terguid_brakes``): the glide ahead is the plan's
        air path from ``tau_s`` (plan time of the vehicle's place) to its end; beyond it, the
        overshoot."""
        return self._glide_brakes(inp, self.config.terguid_brakes, plan.airspeed_mps * max(plan.path_time_s - tau_s, 0.0))

    def _progress_s(self, plan: Plan, pos_ne_m: np.ndarray) -> float:
        """Plan time of the vehicle's place along the plan: the nearest ground-track sample in a
        window around the last one. Progress, not the clock, indexes the plan, so a vehicle
        that flies faster or slower than the planning airspeed (thin air up high) still
        pursues the path ahead of it instead of a point that runs ahead or lags behind."""
        dt = plan.t_s[1] - plan.t_s[0] if plan.t_s.size > 1 else 1.0
        last = int(round(self._tau_s / dt))
        lo = max(0, last - int(PROGRESS_BACK_S / dt))
        hi = min(plan.t_s.size, last + int(PROGRESS_AHEAD_S / dt) + 1)
        d2 = (plan.north_m[lo:hi] - pos_ne_m[0]) ** 2 + (plan.east_m[lo:hi] - pos_ne_m[1]) ** 2
        self._tau_s = float(plan.t_s[lo + int(np.argmin(d2))])
        return self._tau_s

    def _follow(self, inp: GuidanceInput) -> GuidanceOutput:
        c, nav = self.config, inp.nav
        if self.backup_active and c.backup_final_law and nav.height_agl_m <= c.h_final_m:
            return FinalCorrections(c).update(inp)  # onto the approach line (GncConfig.backup_final_law)
        n, e = nav.pos_ned_m[0], nav.pos_ned_m[1]
        v_sl, sink_sl = planning_air_data(c, nav)
        drift = descent_drift_ne_m(inp.wind_table, max(nav.height_agl_m, 0.0), sink_sl, inp.landing_alt_m,
                                   wind_bias_ne_mps(nav), bias_correlation_m(c))
        if self.backup_active or self.plan is None:
            # Point-to-Target (6.1.2): straight at the landing point's air position
            aim = (-drift[0], -drift[1])
            return GuidanceOutput(float("nan"), 0.0, aim, nav.t_s, nav.wind_ne_mps, 0.0, math.hypot(n, e), aim,
                                  ((n, e), aim), drift, law="backup", delta_s_cmd=self._backup_brakes(inp, aim))
        plan = self.plan
        tau = self._progress_s(plan, np.array([n, e]))
        lookahead = tau + c.lookahead_s
        wf_now = plan.position_wf_at(tau)
        ground_now = np.array([np.interp(tau, plan.t_s, plan.north_m), np.interp(tau, plan.t_s, plan.east_m)])
        offset = wf_now - ground_now  # wind-fixed minus ground position along the plan at this point
        if lookahead <= plan.path_time_s:
            target_wf = plan.position_wf_at(lookahead)
        else:  # past the end: on along the final heading
            end = plan.position_wf_at(plan.path_time_s)
            beyond = (lookahead - plan.path_time_s) * v_sl
            target_wf = end + beyond * np.array([math.cos(inp.approach_heading_rad), math.sin(inp.approach_heading_rad)])
        target = target_wf - offset  # the same point in the air frame of this instant
        idx = np.linspace(0, len(plan.t_s) - 1, PATH_SAMPLES).astype(int)
        path = tuple((float(a), float(b)) for a, b in zip(plan.north_m[idx], plan.east_m[idx]))
        return GuidanceOutput(float("nan"), 0.0, (float(target[0]), float(target[1])), nav.t_s, nav.wind_ne_mps,
                              0.0, math.hypot(n, e), (float(plan.north_m[-1]), float(plan.east_m[-1])), path, drift,
                              plan, tau, law="plan", delta_s_cmd=self._plan_brakes(inp, plan, tau))
