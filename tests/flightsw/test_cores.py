"""Pure cores of the flight software: config, executive, submode manager, terminal guidance."""

import dataclasses
import math

import pytest

from flightsw.config import ConfigError, GncConfig
from flightsw.executive import RealTimeClock
from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.interface import GuidanceInput
from flightsw.guidance.terminal import TerminalGuidance
from flightsw.modes.submode import ModeInput, Submode, SubmodeManager
from flightsw.nav.passthrough import quat_to_euler
from links.messages import NavState
from links.wind_table import NO_TABLE


def nav(h_m, heading_deg=0.0, north_m=-800.0, east_m=300.0, t_s=0.0):
    return NavState(t_s, True, (north_m, east_m, -h_m), (16.0, 0.0, 4.4), (0.0, 0.0, math.radians(heading_deg)),
                    (0.0, 0.0, 0.0), h_m, "radalt", (0.0, 0.0), math.radians(heading_deg))


def test_config_rejects_unknown_mistyped_and_out_of_range_keys():
    with pytest.raises(ConfigError, match="unknown key.*h_terguid"):
        GncConfig.from_mapping({"h_terguid": 1500.0})
    with pytest.raises(ConfigError, match="gnc.opt_sol_cycles: expected an integer"):
        GncConfig.from_mapping({"opt_sol_cycles": 15.5})
    with pytest.raises(ConfigError, match="gnc.sink_mps: must be positive"):
        GncConfig.from_mapping({"sink_mps": -1.0})
    assert GncConfig.from_mapping({"h_final_m": 300}).h_final_m == 300.0


def test_realtime_clock_advances_deadlines_by_the_period_not_from_now():
    now = [100.0]
    clock = RealTimeClock(0.04, now=lambda: now[0], sleep=lambda s: now.__setitem__(0, now[0] + s))
    assert clock.wait_next() == (0, 0.0)
    now[0] += 0.1  # a frame that ran 100 ms: the next two deadlines are already past
    index, lateness = clock.wait_next()
    assert index == 1 and lateness == pytest.approx(0.06)
    assert clock.wait_next()[0] == 2 and clock.next_deadline == pytest.approx(100.12)


def test_quaternion_to_euler_round_trip():
    from simulator.sensors.models import euler_to_quat

    angles = (0.1, -0.2, 2.5)
    assert quat_to_euler(euler_to_quat(*angles)) == pytest.approx(angles)


THESIS_ENTRY = GncConfig(terguid_excess_max_m=0.0)
"""TERGUID on an optimal plan below h_ThrsE2T alone (eq. 228), without the energy hold."""


def test_submode_transitions_follow_the_thesis_thresholds():
    c = THESIS_ENTRY
    m = SubmodeManager(c)

    def step(h, optimal=False, heading_deg=0.0):
        # each condition held for the frames a transition needs
        for _ in range(c.transition_confirm_frames):
            mode = m.update(ModeInput(nav(h, heading_deg), 0.0, 5000.0, 100.0, optimal))
        return mode

    assert step(1600) == Submode.HOMING
    assert step(1600, optimal=True) == Submode.HOMING  # above h_ThrsE2T = 1500 m: no TERGUID
    assert step(1490, optimal=True) == Submode.TERGUID
    assert step(401, heading_deg=8.0) == Submode.TERGUID  # above h_ThrsT2FC = 400 m
    assert step(399, heading_deg=8.0) == Submode.FINAL
    assert step(9) == Submode.FLARE
    assert step(0.4) == Submode.LANDED


@pytest.mark.parametrize("once, after_gate", [(1, Submode.TERGUID), (0, Submode.FINAL)])
def test_the_terguid_exit_gate_at_400_m(once, after_gate):
    """Heading 15 deg off the approach where the height comes below h_ThrsT2FC: no Final
    Corrections. Decided once (the default, section 6.2), TERGUID flies on to the flare even
    when the heading comes within 10 deg lower down; checked on every frame, FINAL then starts."""
    c = dataclasses.replace(THESIS_ENTRY, final_gate_once=once)
    m = SubmodeManager(c)

    def step(h, heading_deg=0.0, optimal=True):
        for _ in range(c.transition_confirm_frames):
            mode = m.update(ModeInput(nav(h, heading_deg), 0.0, 5000.0, 100.0, optimal))
        return mode

    assert step(1600) == Submode.HOMING
    assert step(1490) == Submode.TERGUID
    assert step(399, heading_deg=15.0) == Submode.TERGUID
    assert step(300, heading_deg=15.0) == Submode.TERGUID
    assert step(250, heading_deg=5.0) == after_gate
    assert step(9) == Submode.FLARE
    forced = SubmodeManager(c)
    for h in (1000, 1000, 1000, 790, 790):
        assert forced.update(ModeInput(nav(h), 0.0, 5000.0, 100.0, False)) != Submode.TERGUID
    assert forced.update(ModeInput(nav(790), 0.0, 5000.0, 100.0, False)) == Submode.TERGUID  # h_LimE2T


def test_terguid_waits_for_the_energy_excess_when_asked_and_is_forced_at_h_lim_e2t():
    """With ``terguid_excess_max_m`` (on by default, 1500 m) an optimal plan below h_ThrsE2T is
    not enough: ENEMNG goes on until the simple law's energy excess is within the limit;
    h_LimE2T still forces TERGUID."""
    assert GncConfig().terguid_excess_max_m == 1500.0
    default = SubmodeManager(GncConfig())
    default.submode = Submode.ENEMNG
    for _ in range(default.config.transition_confirm_frames):
        held = default.update(ModeInput(nav(1400), 0.0, 2500.0, 0.0, True))
    assert held == Submode.ENEMNG
    c = GncConfig(terguid_excess_max_m=800.0)

    def fly(steps):
        m = SubmodeManager(c)
        m.submode = Submode.ENEMNG
        for h, excess in steps:
            for _ in range(c.transition_confirm_frames):
                mode = m.update(ModeInput(nav(h), 0.0, excess, 0.0, True))
        return mode

    assert fly([(1400, 2500.0), (1000, 801.0)]) == Submode.ENEMNG
    assert fly([(1400, 2500.0), (1000, 799.0)]) == Submode.TERGUID
    assert fly([(1400, 2500.0), (799, 2500.0)]) == Submode.TERGUID  # forced below h_LimE2T
    off = SubmodeManager(THESIS_ENTRY)  # 0: the thesis' condition alone
    off.submode = Submode.ENEMNG
    for _ in range(c.transition_confirm_frames):
        mode = off.update(ModeInput(nav(1400), 0.0, 2500.0, 0.0, True))
    assert mode == Submode.TERGUID


def test_one_low_height_sample_never_latches_the_flare():
    c = GncConfig()
    m = SubmodeManager(c)
    m.submode = Submode.TERGUID
    heights = [275.0, 0.3, 275.0, 274.0] + [0.3] * (c.transition_confirm_frames - 1) + [273.0]
    assert [m.update(ModeInput(nav(h), 0.0, 0.0, 0.0, True)) for h in heights] == [Submode.TERGUID] * len(heights)
    for _ in range(c.transition_confirm_frames):
        mode = m.update(ModeInput(nav(8.0), 0.0, 0.0, 0.0, True))
    assert mode == Submode.FLARE  # a confirmed low height does


def _inp(h, t_s):
    return GuidanceInput(nav(h, heading_deg=30.0, t_s=t_s), Submode.TERGUID, 0.0, NO_TABLE)


def test_an_enemng_cycle_without_a_search_offers_no_plan_and_keeps_the_books():
    tg = TerminalGuidance(GncConfig())
    found = tg.search_only(_inp(1200.0, 0.0))
    assert found.optimal_available and found.searches == 1
    held = tg.not_searching()
    assert not held.optimal_available and held.searches == 1 and held.plan_status == found.plan_status


def test_terguid_recomputes_only_on_active_cycles():
    tg = TerminalGuidance(GncConfig())
    solved = []
    for k in range(31):
        _, status = tg.update(_inp(1400.0 - 1.7 * k, 0.4 * k))
        solved.append(status.solve_ms > 0.0)
        assert status.plan_status == "optimal"
    assert [k for k, s in enumerate(solved) if s] == [0, 15, 30]  # PguiCycCounter == 1 every 15 cycles


def test_terguid_counts_lost_solutions_and_falls_back_to_point_to_target():
    c = GncConfig()
    strict = GuidanceParams(psidot_lim1_deg_s=0.01, psidot_lim2_deg_s=0.02, use_fallback=False)
    tg = TerminalGuidance(c, strict)
    for k in range(c.backup_trg_thrs):
        out, status = tg.update(_inp(1400.0, 0.4 * k))
        assert status.solve_ms > 0.0  # searched on every cycle while the solution is lost
    assert status.sol_lost_counter == c.backup_trg_thrs and status.backup_active
    assert out.target_ne_m == pytest.approx((0.0, 0.0))  # straight at the landing point (no wind)


def _nav_input(t_s, v_ne, yaw_rad, yaw_rate, table=NO_TABLE):
    from flightsw.nav.passthrough import NavInput
    from links.messages import GpsSample, ImuSample, LandingPoint, RadaltSample
    from simulator.sensors.models import euler_to_quat

    lp = LandingPoint(43.6, 1.37, 150.0, 0.0)
    gps = GpsSample(t_s, 43.59, 1.37, 150.0 + 1000.0, (v_ne[0], v_ne[1], 4.5), 3)
    imu = ImuSample(t_s, (0.0, 0.0, -9.8), (0.0, 0.0, yaw_rate), euler_to_quat(0.0, 0.0, yaw_rad), 900.0)
    return NavInput(t_s, gps, imu, RadaltSample(t_s, 1000.0, True), lp, table)


def test_wind_estimate_converges_in_straight_flight_and_holds_in_turns():
    from flightsw.nav.passthrough import PassThroughNav
    from links.atmosphere import density_ratio

    c = GncConfig()
    nav_core = PassThroughNav(c)
    airspeed = c.airspeed_mps / math.sqrt(density_ratio(1150.0))
    yaw, wind = math.radians(30.0), (3.0, -2.0)
    v = (airspeed * math.cos(yaw) + wind[0], airspeed * math.sin(yaw) + wind[1])
    for k in range(25 * 150):
        state = nav_core.update(_nav_input(k * 0.04, v, yaw, 0.0))
    assert state.wind_ne_mps == pytest.approx(wind, abs=0.05)
    assert state.wind_table_ne_mps == (0.0, 0.0)
    # in a hard turn the sideslip would bias it: the estimate is held
    turning = nav_core.update(_nav_input(200.0, (0.0, 0.0), yaw, math.radians(6.0)))
    assert turning.wind_ne_mps == pytest.approx(state.wind_ne_mps)


@pytest.mark.parametrize("switch", [0, 1])
def test_the_wind_estimate_takes_the_airspeed_the_brakes_leave_when_asked(switch):
    """A canopy braking at 0.4 in still air flies ``fc_airspeed_per_delta_s_mps * 0.4`` slower
    than ``airspeed_mps``: with ``nav_brake_airspeed`` the estimate reads no wind, without it
    that airspeed as a headwind along the yaw."""
    from flightsw.nav.passthrough import PassThroughNav
    from links.atmosphere import density_ratio

    c = GncConfig(nav_brake_airspeed=switch)
    nav_core = PassThroughNav(c)
    delta_s = 0.4
    lost_mps = c.fc_airspeed_per_delta_s_mps * delta_s
    scale = 1.0 / math.sqrt(density_ratio(1150.0))
    yaw = math.radians(-60.0)
    airspeed = (c.airspeed_mps - lost_mps) * scale
    v = (airspeed * math.cos(yaw), airspeed * math.sin(yaw))
    for k in range(25 * 150):
        state = nav_core.update(dataclasses.replace(_nav_input(k * 0.04, v, yaw, 0.0), delta_s=delta_s))
    headwind = (0.0, 0.0) if switch else (-lost_mps * scale * math.cos(yaw), -lost_mps * scale * math.sin(yaw))
    assert state.wind_ne_mps == pytest.approx(headwind, abs=0.05)
    assert math.hypot(*headwind) > 1.0 or switch  # the error the switch removes is not small
    # beyond fc_delta_s_max (the flare's full pull) the brakes' model holds at its end
    assert nav_core._airspeed_sl_mps(1.0) == pytest.approx(
        c.airspeed_mps - switch * c.fc_airspeed_per_delta_s_mps * c.fc_delta_s_max)


def test_time_to_ground_scales_with_density_and_keeps_the_glide_ratio():
    c = GncConfig()
    t_s, airspeed = TerminalGuidance(c).descent(1500.0, 150.0)
    assert t_s < 1500.0 / c.sink_mps  # thinner air up high: faster sink
    assert airspeed * t_s == pytest.approx(1500.0 * c.airspeed_mps / c.sink_mps)  # the air path does not change
    t_sea, v_sea = TerminalGuidance(c).descent(1.0, -1.0)
    assert v_sea == pytest.approx(c.airspeed_mps, rel=1e-3)


def _scripted(config, statuses):
    """A TerminalGuidance whose searches return a real optimal plan relabelled with ``statuses`` in turn."""
    import dataclasses

    tg = TerminalGuidance(config)
    plan = tg._search(_inp(1400.0, 0.0))
    assert plan.status == "optimal"
    script = iter(statuses)
    searched = []

    def search(inp):
        searched.append(inp.nav.t_s)
        return dataclasses.replace(plan, status=next(script))

    tg._search = search
    return tg, searched


def test_a_suboptimal_plan_is_accepted_only_after_suboptimal_trg_thrs_failed_searches():
    c = GncConfig(suboptimal_trg_thrs=5)
    tg, searched = _scripted(c, ["optimal"] + ["suboptimal"] * 5 + ["optimal"] * 40)
    statuses = [tg.update(_inp(1400.0, 0.4 * k))[1] for k in range(21)]
    assert statuses[0].plan_status == "optimal"
    # cycle 15 is active: sub-optimal, the optimal plan stays in force and the search goes on every cycle
    assert [s.sol_lost_counter for s in statuses[15:19]] == [1, 2, 3, 4]
    assert all(s.plan_status == "optimal" for s in statuses[15:19])
    assert statuses[19].plan_status == "suboptimal" and statuses[19].sol_lost_counter == 0  # the 5th: accepted
    assert len(searched) == 6
    # the books the ground sees (PARAFOIL_GUIDANCE): cumulative, the threshold that decided
    assert (statuses[18].suboptimal_accepted, statuses[19].suboptimal_accepted, statuses[19].suboptimal_after) == (0, 1, 5)
    assert statuses[20].searches == 6 and statuses[20].backup_entries == 0
    # with the default (1) the first sub-optimal plan is taken at once
    tg1, _ = _scripted(GncConfig(), ["optimal", "suboptimal"])
    assert [tg1.update(_inp(1400.0, 0.4 * k))[1].plan_status for k in range(16)][-1] == "suboptimal"


def test_the_backup_recovers_when_a_plan_reappears():
    c = GncConfig()
    tg, searched = _scripted(c, ["optimal"] + ["unacceptable"] * c.backup_trg_thrs + ["optimal"] * 20)
    statuses = [tg.update(_inp(1400.0, 0.4 * k))[1] for k in range(15 + c.backup_trg_thrs + 1)]
    assert statuses[14 + c.backup_trg_thrs].backup_active  # BackupTrgThrs failed searches in a row
    assert not statuses[15 + c.backup_trg_thrs].backup_active  # the search went on in backup and found one
    assert statuses[15 + c.backup_trg_thrs].plan_status == "optimal"
    books = statuses[15 + c.backup_trg_thrs]
    assert (books.backup_entries, books.backup_recoveries, books.searches) == (1, 1, 2 + c.backup_trg_thrs)
    assert statuses[14 + c.backup_trg_thrs].backup_recoveries == 0
    tg.reset()  # a fault drops the plan, not the flight's books
    assert tg.update(_inp(1400.0, 100.0))[1].backup_entries == 1
