"""The solver: must-hold behaviour of issue 4 (straight-in, 180 deg, unphysical, no-fly zones,
wind drift, classes against an independent check, determinism, stability, backup)."""

import dataclasses
import math

import numpy as np
import pytest

from groundstation.guidance_tool import scenarios
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.problem import (CircleZone, GuidanceProblem, PolygonZone, StartState, TargetState,
                                       WindTable)
from flightsw.guidance.solver import solve, wind_margin_mps
from flightsw.guidance.wind_frame import drift_ne_m
from links.angles import wrap_pi

P = GuidanceParams()
DEG = math.pi / 180.0


# --- independent checks of a returned plan, from the definitions only: they read
# nothing but the plan's sampled path (t, north, east in the wind-fixed frame) and the problem
def path_metrics(plan, step_s: float = 1.0) -> dict:
    rows = plan.path_samples(step_s, "wf")
    t, n, e = rows[:, 0], rows[:, 1], rows[:, 2]
    dn, de = np.diff(n), np.diff(e)
    chord_heading = np.arctan2(de, dn)
    rates = wrap_pi(np.diff(chord_heading)) / (0.5 * (np.diff(t)[1:] + np.diff(t)[:-1]))
    return {
        "t": t, "north": n, "east": e,
        "start": (n[0], e[0]), "end": (n[-1], e[-1]),
        "heading_first": chord_heading[0], "heading_last": chord_heading[-1],
        "path_time": t[-1], "length": float(np.hypot(dn, de).sum()),
        "max_rate_deg_s": float(np.max(np.abs(rates))) / DEG if rates.size else 0.0,
    }


def independent_class(plan, problem, air_start, tr_max=0.01, lim1=7.0, lim2=10.0, heading_tol_deg=20.0):
    """Return (class, metrics, margin_ok). ``margin_ok`` is False when a figure sits so close to a
    threshold that sampling differences could legitimately flip the class."""
    m = path_metrics(plan)
    t_m = problem.maneuver_time
    tr = abs(m["path_time"] - t_m) / t_m
    err_i = abs(wrap_pi(m["heading_first"] - problem.start.heading_rad)) / DEG
    err_f = abs(wrap_pi(m["heading_last"] - problem.target.heading_rad)) / DEG
    rate = m["max_rate_deg_s"]
    if tr >= tr_max or rate >= lim2 or err_i > heading_tol_deg or err_f > heading_tol_deg:
        cls = "unacceptable"
    elif rate >= lim1:
        cls = "suboptimal"
    else:
        cls = "optimal"
    margin_ok = (abs(rate - lim1) > 0.3 and abs(rate - lim2) > 0.3 and abs(tr - tr_max) > 2e-4
                 and abs(err_i - heading_tol_deg) > 2 and abs(err_f - heading_tol_deg) > 2)
    return cls, m, margin_ok


@pytest.mark.parametrize("mode", ["spo", "tpo", "auto"])
@pytest.mark.parametrize("heading_deg", [0.0, 37.0, -120.0])
def test_straight_in_gives_a_straight_plan(mode, heading_deg):
    v, t_m = 15.0, 300.0
    h = heading_deg * DEG
    start = StartState(-v * t_m * math.cos(h), -v * t_m * math.sin(h), h, 0.0)
    plan = solve(GuidanceProblem(start, TargetState(0.0, 0.0, h), v, t_m, mode=mode), P)
    assert plan.status == "optimal" and not plan.fallback_used
    assert plan.max_hdr_deg_s < 0.05
    assert np.max(np.abs(plan.hdr_rad_s)) / DEG < 0.05
    # every sample lies on the approach line
    cross = -plan.north_wf_m * math.sin(h) + plan.east_wf_m * math.cos(h)
    assert np.max(np.abs(cross)) < 1e-6
    assert plan.path_time_s == pytest.approx(t_m, rel=1e-5)


def _geometry_180(rng):
    v, t_m = rng.uniform(12, 18), rng.uniform(250, 350)
    hf = rng.normal(0, 0.3)
    hi = hf + math.pi + rng.normal(0, 5 * DEG)
    # start beside the approach line, flying opposite to the landing heading (Fig. 4-8)
    along, side = rng.uniform(-1500, 1500), rng.uniform(300, 2000) * rng.choice([-1, 1])
    n = along * math.cos(hf) - side * math.sin(hf)
    e = along * math.sin(hf) + side * math.cos(hf)
    return GuidanceProblem(StartState(n, e, hi, 0.0), TargetState(0.0, 0.0, hf), v, t_m)


def test_180_degree_geometry_is_always_optimal_when_physically_possible():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(80):
        problem = _geometry_180(rng)
        if not scenarios.physical_limit(problem):
            continue
        checked += 1
        plan = solve(problem, P)
        assert plan.status == "optimal", problem
    assert checked >= 60


def test_180_degree_geometry_of_the_thesis_is_optimal_without_the_fallback():
    # the thesis' own claim (4.4.3) for its family: start behind and beside, downwind leg
    rng = np.random.default_rng(8)
    p = P.replace(use_fallback=False)
    for _ in range(30):
        v, t_m = rng.uniform(13, 17), rng.uniform(280, 320)
        along, side = rng.uniform(-800, 200), rng.uniform(500, 1000)
        problem = GuidanceProblem(StartState(along, side, math.pi + rng.normal(0, 3 * DEG), 0.0),
                                  TargetState(0.0, 0.0, 0.0), v, t_m, mode="auto")
        assert solve(problem, p).status == "optimal"


def _independent_agreement(problem, plan):
    air = np.array([problem.start.north_m, problem.start.east_m]) + np.array(plan.drift_ne_m)
    cls, m, margin_ok = independent_class(plan, problem, air)
    assert m["start"] == pytest.approx(tuple(air), abs=1e-6)
    if plan.status == "backup":
        assert m["end"] == pytest.approx((problem.target.north_m, problem.target.east_m), abs=1e-6)
        return
    assert m["end"] == pytest.approx((problem.target.north_m, problem.target.east_m), abs=1e-3)
    assert plan.path_time_s == pytest.approx(m["path_time"])
    # flown at the airspeed: the sampled length matches the path time
    assert m["length"] / problem.airspeed_mps == pytest.approx(m["path_time"], rel=2e-3)
    if margin_ok:
        assert cls == plan.status, (cls, plan.status, m["max_rate_deg_s"], plan.max_hdr_deg_s)
    return cls


@pytest.mark.parametrize("mode", ["spo", "tpo", "auto"])
def test_every_class_agrees_with_an_independent_check_of_the_path(mode):
    rng = np.random.default_rng(11)
    seen = set()
    for _ in range(60):
        problem = scenarios.random_problem(rng, mode)
        plan = solve(problem, P)
        _independent_agreement(problem, plan)
        seen.add(plan.status)
        if plan.status != "unacceptable" and plan.status != "backup":
            # never an unphysical plan: it leaves along the start heading, arrives along the target's
            m = path_metrics(plan)
            assert abs(wrap_pi(m["heading_first"] - problem.start.heading_rad)) < 5 * DEG
            assert abs(wrap_pi(m["heading_last"] - problem.target.heading_rad)) < 5 * DEG
    if mode == "spo":
        assert {"optimal", "suboptimal", "unacceptable"} <= seen  # the check saw every class
    if mode == "auto":
        assert seen == {"optimal"}


def test_unphysical_plans_never_come_out():
    # geometries of Fig. 4-5 (target behind the start, opposite headings, little excess time)
    rng = np.random.default_rng(12)
    for _ in range(40):
        v, t_m = 15.0, rng.uniform(100, 300)
        problem = GuidanceProblem(StartState(rng.uniform(100, 1500), rng.normal(0, 300), rng.normal(0, 0.3), 0.0),
                                  TargetState(0.0, 0.0, math.pi + rng.normal(0, 0.3)), v, t_m,
                                  mode=str(rng.choice(["spo", "tpo", "auto"])))
        plan = solve(problem, P)
        if plan.status in ("optimal", "suboptimal"):
            assert abs(wrap_pi(plan.hdg_rad[0] - problem.start.heading_rad)) < 1 * DEG
            assert abs(wrap_pi(plan.hdg_rad[-1] - problem.target.heading_rad)) < 2 * DEG
            m = path_metrics(plan)
            assert abs(wrap_pi(m["heading_first"] - problem.start.heading_rad)) < 5 * DEG


@pytest.mark.parametrize("zone", [CircleZone(-1100.0, 895.0, 150.0),
                                  PolygonZone(((-1300, 750), (-1300, 1050), (-1000, 1050), (-1000, 750))),
                                  CircleZone(-2280.0, 550.0, 200.0)])
def test_a_no_fly_zone_on_the_direct_route_is_avoided(zone):
    base = GuidanceProblem(StartState(-500.0, 900.0, math.pi, 0.0), TargetState(0.0, 0.0, 0.0), 15.0, 300.0)
    free = solve(base, P)
    from flightsw.guidance.zones import crosses_any_zone
    assert crosses_any_zone(free.north_wf_m, free.east_wf_m, [zone])  # the zone is on the route
    plan = solve(dataclasses.replace(base, no_fly_zones=(zone,)), P)
    assert plan.status == "optimal"
    assert not crosses_any_zone(plan.north_wf_m, plan.east_wf_m, [zone])


def test_wind_from_behind_shifts_the_air_start_downwind():
    # vehicle flying north, wind blowing towards the north (from behind): drift is northwards
    table = WindTable.from_columns([0.0, 500.0, 1500.0], [2.0, 4.0, 6.0], [0.0, 0.0, 0.0])
    drift = drift_ne_m(table, 1500.0, 5.0)
    assert drift[0] == pytest.approx((0.5 * (2 + 4) * 500 + 0.5 * (4 + 6) * 1000) / 5.0)
    assert drift[1] == pytest.approx(0.0)
    problem = GuidanceProblem(StartState(-3000.0, 200.0, 0.0, 0.0), TargetState(0.0, 0.0, 0.0), 15.0,
                              altitude_m=1500.0, sink_rate_mps=5.0, wind=table)
    plan = solve(problem, P)
    assert plan.drift_ne_m[0] > 0.0
    assert plan.north_wf_m[0] == pytest.approx(-3000.0 + drift[0])
    # the ground track starts at the vehicle and ends on the landing point
    assert (plan.north_m[0], plan.east_m[0]) == pytest.approx((-3000.0, 200.0), abs=1e-6)
    assert (plan.north_m[-1], plan.east_m[-1]) == pytest.approx((0.0, 0.0), abs=0.05)
    assert plan.maneuver_time_s == pytest.approx(300.0)


def test_same_input_same_output_and_previous_plan_keeps_the_branch():
    rng = np.random.default_rng(3)
    problem = scenarios.random_problem(rng, "tpo")
    a, b = solve(problem, P), solve(problem, P)
    assert a.params == b.params and np.array_equal(a.north_wf_m, b.north_wf_m) and a.status == b.status
    # a slightly moved start, re-planned with the previous plan, stays close to it
    moved = dataclasses.replace(problem, start=dataclasses.replace(problem.start, north_m=problem.start.north_m + 5.0))
    again = solve(moved, P, previous=a)
    t = np.linspace(0, min(a.path_time_s, again.path_time_s), 50)
    assert np.sqrt(np.mean(np.sum((again.position_wf_at(t) - a.position_wf_at(t)) ** 2, -1))) < 100.0


def test_previous_plan_breaks_ties_between_near_equal_candidates():
    # a symmetric problem has a left and a right loop of equal cost; the previous plan decides
    problem = GuidanceProblem(StartState(-1500.0, 0.0, 0.0, 0.0), TargetState(0.0, 0.0, 0.0), 15.0, 300.0, mode="tpo")
    first = solve(problem, P)
    mirrored = dataclasses.replace(first, east_wf_m=-first.east_wf_m)
    k = len(first.t_s) // 3
    assert abs(first.east_wf_m[k]) > 50.0  # the plan leaves the symmetry line
    side_a = np.sign(solve(problem, P, previous=first).east_wf_m[k])
    side_b = np.sign(solve(problem, P, previous=mirrored).east_wf_m[k])
    assert side_a == np.sign(first.east_wf_m[k]) and side_b == -side_a


def test_backup_point_to_target_when_the_precheck_fails():
    problem = GuidanceProblem(StartState(-6000.0, 0.0, 1.0, 0.0), TargetState(0.0, 0.0, 0.0), 15.0, 300.0)
    plan = solve(problem, P)
    assert plan.status == "backup" and plan.method == "point_to_target"
    assert plan.flags["t_vertical_s"] < plan.flags["t_horizontal_s"]
    assert np.allclose(plan.east_wf_m, 0.0) and plan.north_wf_m[-1] == pytest.approx(0.0)
    assert np.allclose(plan.hdg_rad, 0.0)  # the bearing to the target, not the current heading
    # margin: a feasible-looking problem is sent to backup when the margin asks for more time
    tight = GuidanceProblem(StartState(-4400.0, 0.0, 0.0, 0.0), TargetState(0.0, 0.0, 0.0), 15.0, 300.0)
    assert solve(tight, P).status != "backup"
    assert solve(tight, P.replace(precheck_margin_s=20.0)).status == "backup"


def test_fallback_is_flagged_and_can_be_disabled():
    rng = np.random.default_rng(21)
    used = 0
    for _ in range(40):
        problem = scenarios.random_problem(rng, "auto")
        plan = solve(problem, P)
        if plan.fallback_used:
            used += 1
            assert plan.method == "dubins" and plan.status == "optimal"
            assert plan.max_hdr_deg_s <= P.fallback_turn_rate_deg_s + 1e-6
            assert solve(problem, P.replace(use_fallback=False)).fallback_used is False
    assert used >= 1


@pytest.mark.parametrize("heading_i_deg", [0.0, 172.0])
def test_the_fallback_by_wind_margin_keeps_slack_where_the_first_path_has_none(heading_i_deg):
    """2.4 km beside and behind the target with 5.1 km of air path (windy seed 1, shot 46's first
    TERGUID problem, rounded): the first lengthened path flies the excess as a long final from
    far downwind (no margin); by wind margin the excess is flown where the target stays in reach
    against a steadily stronger headwind, the same length, still optimal."""
    guard_s, v = 60.0, 17.0
    problem = GuidanceProblem(StartState(-1077.0, 2158.0, heading_i_deg * DEG, 0.0),
                              TargetState(0.0, 0.0, -math.pi / 2), v, 300.0)
    plans = {"first": solve(problem, P), "margin": solve(problem, P.replace(fallback_margin_guard_s=guard_s))}
    margin = {}
    for name, plan in plans.items():
        assert plan.method == "dubins" and plan.status == "optimal", name
        assert plan.path_time_s == pytest.approx(300.0, rel=1e-3)
        margin[name] = wind_margin_mps(plan.t_s, plan.north_wf_m, plan.east_wf_m, plan.path_time_s, (0.0, 0.0), v, guard_s)
        assert margin[name] >= -1e-6
    assert margin["first"] < 0.05
    assert margin["margin"] > 1.0


def test_a_margin_floor_gives_a_path_of_at_least_the_floor_and_not_always_the_most():
    """With a floor, the fallback flies the first candidate of at least the floor's margin (the
    first valid path when it has it; the first family's never has: a straight final from far
    downwind), and the one of most margin only when none reaches the floor."""
    guard_s, v = 60.0, 17.0
    floor = P.replace(fallback_margin_guard_s=guard_s, fallback_margin_floor_mps=1.0)
    most = P.replace(fallback_margin_guard_s=guard_s)

    def margin(plan, airspeed_mps=v):  # about the target's air position: the path's end (wind-fixed frame)
        target = (plan.north_wf_m[-1], plan.east_wf_m[-1])
        return wind_margin_mps(plan.t_s, plan.north_wf_m, plan.east_wf_m, plan.path_time_s, target, airspeed_mps,
                               guard_s)

    shot_46 = GuidanceProblem(StartState(-1077.0, 2158.0, 0.0, 0.0), TargetState(0.0, 0.0, -math.pi / 2), v, 300.0)
    assert margin(solve(shot_46, P)) < 0.05 and margin(solve(shot_46, floor)) >= 1.0
    rng, compared, other = np.random.default_rng(4), 0, 0
    for _ in range(60):
        problem = scenarios.random_problem(rng, "auto")
        first = solve(problem, P)
        if not first.fallback_used:
            continue
        chosen, best, v_i = solve(problem, floor), solve(problem, most), problem.airspeed_mps
        assert chosen.fallback_used and chosen.status == "optimal"
        assert margin(first, v_i) < 1.0  # the first family's long final
        assert margin(chosen, v_i) >= min(1.0, margin(best, v_i)) - 1e-6
        compared += 1
        other += not np.array_equal(chosen.north_wf_m, best.north_wf_m)
    assert compared >= 5 and other >= 1


def test_wind_margin_of_a_straight_line_is_zero_and_of_a_detour_is_positive():
    t = np.linspace(0.0, 100.0, 101)
    straight = wind_margin_mps(t, 1000.0 - 10.0 * t, 0.0 * t, 100.0, (0.0, 0.0), 10.0, 10.0)
    assert straight == pytest.approx(0.0, abs=1e-9)
    # the first half held in place 500 m out, then straight in: the margin is least at the last
    # sample more than the guard from the end (t = 39 s, 61 s to go), and 0 on the straight part
    held = np.where(t < 50.0, 500.0, 500.0 - 10.0 * (t - 50.0))
    assert wind_margin_mps(t, held, 0.0 * t, 100.0, (0.0, 0.0), 10.0, 60.0) == pytest.approx((10.0 * 61.0 - 500.0) / 61.0)
    assert wind_margin_mps(t, held, 0.0 * t, 100.0, (0.0, 0.0), 10.0, 20.0) == pytest.approx(0.0, abs=1e-9)
    assert wind_margin_mps(t, held, 0.0 * t, 100.0, (0.0, 0.0), 10.0, 100.0) == 0.0  # nothing that far from the end


def test_plan_sequences_are_at_the_control_rate():
    problem = GuidanceProblem(StartState(-500.0, 900.0, math.pi, 0.0), TargetState(0.0, 0.0, 0.0), 15.0, 300.0)
    plan = solve(problem, P)
    dt = np.diff(plan.t_s)
    assert np.allclose(dt[:-1], 1.0 / 25.0) and 0 < dt[-1] <= 1.0 / 25.0 + 1e-12
    assert plan.hdg_rad.shape == plan.hdr_rad_s.shape == plan.t_s.shape
    assert plan.node_t_s.shape == (P.nodes,)
    assert plan.solve_ms > 0.0


def _replan_jumps(problem, cycles=5, every_s=6.0):
    """Fly the plan for ``every_s`` (15 PGUI cycles), re-plan from there with the plan in force,
    and measure how far the new plan is from the remainder of the old one (RMS, m)."""
    plan = solve(problem, P)
    jumps = []
    for _ in range(cycles):
        k = int(round(every_s * P.control_rate_hz))
        start = StartState(plan.north_wf_m[k], plan.east_wf_m[k], plan.hdg_rad[k], plan.hdr_rad_s[k])
        nxt = solve(dataclasses.replace(problem, start=start, maneuver_time_s=plan.maneuver_time_s - plan.t_s[k]),
                    P, previous=plan)
        t = np.linspace(0.0, min(nxt.path_time_s, plan.path_time_s - plan.t_s[k]), 100)
        jumps.append(float(np.sqrt(np.mean(np.sum((nxt.position_wf_at(t) - plan.position_wf_at(t + plan.t_s[k])) ** 2, -1)))))
        assert nxt.status == "optimal"
        plan = nxt
    return jumps, plan


def test_replanning_along_the_plan_does_not_branch():
    rng = np.random.default_rng(0)
    worst = []
    for _ in range(20):
        jumps, _ = _replan_jumps(scenarios.random_problem(rng, "auto"))
        worst.append(max(jumps))
    # most re-plans stay on the branch (tens of metres over a 4 km path); a rare switch of stage
    # (the family losing optimality) is allowed
    assert np.median(worst) < 40.0
    assert np.mean(np.array(worst) < 100.0) >= 0.85


def test_replanning_a_fallback_plan_reproduces_it():
    rng = np.random.default_rng(21)
    for _ in range(40):
        problem = scenarios.random_problem(rng, "auto")
        if solve(problem, P).fallback_used:
            jumps, last = _replan_jumps(problem, cycles=3)
            assert last.method == "dubins"
            assert max(jumps) < 1.0
            return
    raise AssertionError("no fallback problem in the sample")


def test_tpo_finds_an_optimal_member_whenever_the_exhaustive_scan_has_one():
    rng = np.random.default_rng(31)
    found = 0
    for _ in range(40):
        problem = scenarios.random_problem(rng, "tpo")
        if scenarios.family_reference(problem, P, tau_points=256, psidot_f_points=21) == 0:
            found += 1
            assert solve(problem, P).status == "optimal", problem
    assert found >= 25


def test_root_enumeration_beats_the_thesis_local_search():
    rng = np.random.default_rng(32)
    ours = theirs = 0
    for _ in range(40):
        problem = scenarios.random_problem(rng, "tpo")
        ours += solve(problem, P).status == "optimal"
        theirs += scenarios.thesis_local_search(problem, P, two_parameter=True) == 0
    assert ours >= theirs + 5
