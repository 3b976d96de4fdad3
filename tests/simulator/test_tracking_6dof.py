"""Closed loop on the 6DOF Space-Rider-class vehicle, no wind, one generated terminal plan
(issue 10): each tracker (PID, LQR, MPC) flies the plan through PCON with perfect navigation and
the winch model, the vehicle's place on the plan re-found every guidance cycle (10 frames), no
re-planning. Prints the cross-track error to the plan's ground track (p50 / p95 / max), the
heading error at the plan's end and the distance from its end point
(``python -m pytest tests/simulator/test_tracking_6dof.py -s`` prints them).

Issue 10: LQR and MPC beat PID here. The gains (flightsw/control/params.py) were tuned on another
plan (:data:`TUNING_START`: another start, heading and height), not on this one, which is the
report. A tracker "beats" another when both its cross-track p95 and max are smaller."""

from __future__ import annotations

import math

import numpy as np

from flightsw.config import GncConfig
from flightsw.control.heading import ControlInput, HeadingControl
from flightsw.guidance.interface import GuidanceOutput
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.problem import GuidanceProblem, StartState as GuidanceStart, TargetState
from flightsw.guidance.solver import solve
from flightsw.modes.submode import Submode
from links.deflection import to_sym_asym
from links.messages import NavState
from links.timebase import FRAME_PERIOD_S
from simulator.actuators.winch import WinchPair
from simulator.dynamics import make_model
from simulator.dynamics.protocol import StartState

RHO_KGPM3 = 1.225
START_NE_M, START_H_M, START_HDG_DEG = (-700.0, 400.0), 900.0, 40.0
TUNING_START = ((600.0, -500.0), 800.0, 200.0)
"""(north, east) m, height m, heading deg of the plan the trackers' gains were tuned on."""
GUIDANCE_DIVIDER = 10
PROGRESS_BACK_FRAMES, PROGRESS_AHEAD_FRAMES = 250, 500


def fly(plan, code: int) -> dict:
    """One tracker (``GncConfig.tracker`` code) flying ``plan`` to its end on the 6DOF model."""
    model = make_model("space_rider_class")
    pcon = HeadingControl(GncConfig(tracker=code))
    hdg0 = math.radians(START_HDG_DEG)
    x = model.initial_state(StartState((START_NE_M[0], START_NE_M[1], -START_H_M), hdg0, 0.0), np.zeros(3), RHO_KGPM3)
    winches = WinchPair()
    tau_s, t_cycle_s, cross_m, k = 0.0, 0.0, [], 0
    while k * FRAME_PERIOD_S <= plan.path_time_s:
        t_s = k * FRAME_PERIOD_S
        truth = model.truth(x, to_sym_asym(winches.position), np.zeros(3), RHO_KGPM3)
        n, e = float(truth.pos_ned_m[0]), float(truth.pos_ned_m[1])
        v = truth.v_ned_mps
        air_hdg = math.atan2(v[1], v[0])  # still air: the air heading is the track
        nav = NavState(t_s, True, tuple(map(float, truth.pos_ned_m)), tuple(map(float, v)),
                       tuple(map(float, truth.euler_rad)), tuple(map(float, truth.omega_body_rad_s)),
                       -float(truth.pos_ned_m[2]), "radalt", (0.0, 0.0), air_hdg)
        if k % GUIDANCE_DIVIDER == 0:  # the guidance cycle re-finds the place on the plan by progress
            last = int(round(tau_s / FRAME_PERIOD_S))
            lo, hi = max(0, last - PROGRESS_BACK_FRAMES), min(plan.t_s.size, last + PROGRESS_AHEAD_FRAMES)
            d2 = (plan.north_m[lo:hi] - n) ** 2 + (plan.east_m[lo:hi] - e) ** 2
            tau_s, t_cycle_s = float(plan.t_s[lo + int(np.argmin(d2))]), t_s
        cross_m.append(float(np.sqrt(np.min((plan.north_m - n) ** 2 + (plan.east_m - e) ** 2))))
        g = GuidanceOutput(float("nan"), 0.0, (0.0, 0.0), t_cycle_s, (0.0, 0.0), 0.0, 0.0, (0.0, 0.0), (),
                           (0.0, 0.0), plan, tau_s)
        out = pcon.update(ControlInput(nav, Submode.TERGUID, g))
        x = model.step(x, FRAME_PERIOD_S, to_sym_asym(winches.step(out.lines, FRAME_PERIOD_S)), np.zeros(3), RHO_KGPM3)
        k += 1
    cross = np.array(cross_m)
    return {"cross_p50_m": float(np.percentile(cross, 50)), "cross_p95_m": float(np.percentile(cross, 95)),
            "cross_max_m": float(cross.max()),
            "final_heading_err_deg": math.degrees(math.remainder(air_hdg - plan.hdg_rad[-1], 2 * math.pi)),
            "end_miss_m": math.hypot(n - plan.north_m[-1], e - plan.east_m[-1])}


def test_lqr_and_mpc_track_a_generated_plan_on_the_6dof_better_than_the_pid():
    problem = GuidanceProblem(GuidanceStart(*START_NE_M, math.radians(START_HDG_DEG), 0.0), TargetState(0.0, 0.0, 0.0),
                              GncConfig().airspeed_mps, altitude_m=START_H_M, sink_rate_mps=GncConfig().sink_mps)
    plan = solve(problem, GuidanceParams())
    assert plan.status == "optimal"
    print(f"\nplan: {plan.method}, {plan.path_time_s:.0f} s, max heading rate {plan.max_hdr_deg_s:.1f} deg/s")
    figures = {}
    for code, name in ((1, "PID"), (2, "LQR"), (3, "MPC")):
        r = figures[name] = fly(plan, code)
        print(f"{name}: cross-track p50 {r['cross_p50_m']:.1f} / p95 {r['cross_p95_m']:.1f} / max {r['cross_max_m']:.1f} m, "
              f"heading error at the end {r['final_heading_err_deg']:+.1f} deg, {r['end_miss_m']:.1f} m from the plan's end")
        assert all(math.isfinite(v) for v in r.values())
        assert r["cross_max_m"] < 50.0 and abs(r["final_heading_err_deg"]) < 10.0
    for name in ("LQR", "MPC"):
        assert figures[name]["cross_p95_m"] < figures["PID"]["cross_p95_m"]
        assert figures[name]["cross_max_m"] < figures["PID"]["cross_max_m"]
