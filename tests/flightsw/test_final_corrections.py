"""The Final Corrections law (flightsw/guidance/final.py), on the pure core."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from flightsw.config import GncConfig
from flightsw.guidance.final import FinalCorrections
from flightsw.guidance.interface import GuidanceInput
from flightsw.modes.submode import Submode
from links.messages import NavState
from links.wind_table import NO_TABLE, WindTable

APPROACH_DEG = 30.0


def _inp(along_m, right_m, h_m=300.0, wind_ne=(0.0, 0.0)):
    """The vehicle ``along_m`` along the approach line from the landing point (negative: before
    it) and ``right_m`` to its right, heading along the approach."""
    a = math.radians(APPROACH_DEG)
    n = along_m * math.cos(a) - right_m * math.sin(a)
    e = along_m * math.sin(a) + right_m * math.cos(a)
    nav = NavState(0.0, True, (n, e, -h_m), (14.0 * math.cos(a), 14.0 * math.sin(a), 4.4), (0.0, 0.0, a),
                   (0.0, 0.0, 0.0), h_m, "radalt", wind_ne, a)
    return GuidanceInput(nav, Submode.FINAL, a, NO_TABLE, 150.0)


def _relative_deg(out) -> float:
    return math.degrees(out.hdg_cmd_rad) - APPROACH_DEG


def test_on_the_line_in_still_air_it_flies_the_approach_and_brakes_only_for_an_overshoot():
    c = GncConfig()
    law = FinalCorrections(c)
    glide_m = 300.0 * c.airspeed_mps / c.sink_mps  # about 1130 m ahead at this height
    short = law.update(_inp(-glide_m - 300.0, 0.0))
    long = law.update(_inp(-glide_m + 60.0, 0.0))  # the brakes take out about 115 m from 300 m
    very_long = law.update(_inp(-100.0, 0.0))
    assert _relative_deg(short) == pytest.approx(0.0, abs=1e-9)
    assert short.delta_s_cmd == c.delta_s_terminal  # an undershoot is not flown out with brakes
    assert c.delta_s_terminal < long.delta_s_cmd < c.fc_delta_s_max
    assert very_long.delta_s_cmd == c.fc_delta_s_max


def test_a_lateral_offset_is_steered_out_towards_the_line_within_the_intercept_angle():
    c = GncConfig()
    law = FinalCorrections(c)
    right = law.update(_inp(-1000.0, 60.0))
    far_left = law.update(_inp(-1000.0, -2000.0))
    assert -c.fc_intercept_max_deg < _relative_deg(right) < 0.0  # to the left, back to the line
    assert _relative_deg(far_left) == pytest.approx(c.fc_intercept_max_deg, abs=1e-6)


def test_it_crabs_into_a_crosswind_on_the_line():
    law = FinalCorrections(GncConfig())
    a = math.radians(APPROACH_DEG)
    from_right = (-4.0 * -math.sin(a), -4.0 * math.cos(a))  # 4 m/s towards the left of the approach
    out = law.update(_inp(-1000.0, 0.0, wind_ne=from_right))
    assert _relative_deg(out) == pytest.approx(math.degrees(math.asin(4.0 / 16.9)), abs=1.5)  # into the wind, right


def _braked(**changes) -> GncConfig:
    """A terminal phase flown at delta_s_terminal 0.25: the planning airspeed is that trim's."""
    return GncConfig(delta_s_terminal=0.25, airspeed_mps=15.4, **changes)


def test_an_undershoot_lets_the_brakes_off_below_the_terminal_deflection():
    c = _braked()
    law = FinalCorrections(c)
    glide_m = 300.0 * c.airspeed_mps / c.sink_mps  # the touchdown straight ahead at the terminal trim
    on_target = law.update(_inp(-glide_m, 0.0))
    short = law.update(_inp(-glide_m - 30.0, 0.0))  # 60 m takes the whole 0.25 off from 300 m
    very_short = law.update(_inp(-glide_m - 600.0, 0.0))
    long = law.update(_inp(-glide_m + 30.0, 0.0))
    # the terminal trim itself when the glide ends on the landing point (the prediction is the
    # ISA fall time, a little shorter than h / sink: a hair below it)
    assert on_target.delta_s_cmd == pytest.approx(c.delta_s_terminal, abs=0.02)
    assert 0.0 < short.delta_s_cmd < on_target.delta_s_cmd < long.delta_s_cmd < c.fc_delta_s_max
    assert very_short.delta_s_cmd == 0.0  # all off: the longest glide there is


def _with_sink(inp: GuidanceInput, sink_sl_mps: float) -> GuidanceInput:
    return replace(inp, nav=replace(inp.nav, sink_sl_mps=sink_sl_mps))


def test_the_brakes_judge_the_glide_by_the_estimated_sink_as_it_is():
    """The planning floor (the configured sink unless the estimate is faster) would take a slow
    canopy's long glide for a short one and leave the brakes off: Final Corrections predict
    with the estimate."""
    c = GncConfig(nav_air_data=1, sink_plan_floor=1)
    law = FinalCorrections(c)
    inp = _inp(-1100.0, 0.0)  # at 300 m, about on target at the configured sink
    configured = law.update(inp)
    slow = law.update(_with_sink(inp, c.sink_mps - 0.8))   # glides 22 % further: overshoots
    fast = law.update(_with_sink(inp, c.sink_mps + 0.8))   # glides 15 % shorter: undershoots
    assert fast.delta_s_cmd == 0.0 < configured.delta_s_cmd < slow.delta_s_cmd


def test_the_touchdown_prediction_takes_the_wind_table_below_the_vehicle():
    """A tailwind of 2 m/s at the vehicle that the table says dies out towards the ground
    carries the canopy less far than 2 m/s all the way down: fewer brakes."""
    a = math.radians(APPROACH_DEG)
    tail = (2.0 * math.cos(a), 2.0 * math.sin(a))
    table = WindTable.from_columns([0.0, 300.0], [0.0, tail[0]], [0.0, tail[1]])
    law = FinalCorrections(GncConfig(wind_bias_correlation_m=0.0))  # the error held to the ground
    inp = _inp(-1170.0, 0.0, wind_ne=tail)  # 90 m long with 2 m/s to the ground, 20 m with the table
    constant = law.update(inp)   # no table: the estimate at the vehicle held to the ground
    dying = law.update(replace(inp, wind_table=table, landing_alt_m=inp.landing_alt_m,
                               nav=replace(inp.nav, wind_table_ne_mps=tail)))
    assert 0.0 < dying.delta_s_cmd < constant.delta_s_cmd
    # the drift reported is the one the prediction used: half the tailwind on average
    assert math.hypot(*dying.drift_ne_m) == pytest.approx(0.5 * math.hypot(*constant.drift_ne_m), rel=0.02)


def _backup(c: GncConfig):
    from flightsw.guidance.terminal import TerminalGuidance
    terminal = TerminalGuidance(c)
    terminal.backup_active = True
    return terminal


def test_the_backup_brakes_for_its_overshoot_below_h_final_only_when_asked():
    """``backup_brakes``: TERGUID's Point-to-Target judges its straight glide at the aim point as
    Final Corrections do (still air here: the aim point is the landing point)."""
    c = GncConfig(backup_brakes=1)
    glide_m = 300.0 * c.airspeed_mps / c.sink_mps
    backup = _backup(c)
    follow = lambda along_m, h_m=300.0: backup._follow(replace(_inp(along_m, 0.0, h_m), submode=Submode.TERGUID))
    short, long, very_long = follow(-glide_m - 300.0), follow(-glide_m + 60.0), follow(-100.0)
    assert short.law == "backup" and short.delta_s_cmd == 0.0
    assert c.delta_s_terminal < long.delta_s_cmd < c.fc_delta_s_max
    assert very_long.delta_s_cmd == c.fc_delta_s_max
    # the same overshoot as Final Corrections predict for the same place
    assert long.delta_s_cmd == pytest.approx(FinalCorrections(c).update(_inp(-glide_m + 60.0, 0.0)).delta_s_cmd, abs=1e-9)
    assert math.isnan(follow(-100.0, h_m=c.h_final_m + 50.0).delta_s_cmd)   # above h_final_m: the submode's
    off = _backup(GncConfig())._follow(replace(_inp(-100.0, 0.0), submode=Submode.TERGUID))
    assert math.isnan(off.delta_s_cmd)                                      # off by default


def test_pcon_flies_the_backups_brakes_in_terguid():
    from flightsw.control.heading import ControlInput, HeadingControl
    c = GncConfig(backup_brakes=1)
    inp = replace(_inp(-100.0, 0.0), submode=Submode.TERGUID)
    braked = _backup(c)._follow(inp)
    assert HeadingControl(c).update(ControlInput(inp.nav, Submode.TERGUID, braked)).command.delta_s == c.fc_delta_s_max
    plain = _backup(GncConfig())._follow(inp)
    assert HeadingControl(c).update(ControlInput(inp.nav, Submode.TERGUID, plain)).command.delta_s == c.delta_s_terminal


def test_the_backup_flies_the_final_corrections_law_below_h_final_when_asked():
    c = GncConfig(backup_final_law=1)
    inp = replace(_inp(-900.0, 120.0), submode=Submode.TERGUID)
    out = _backup(c)._follow(inp)
    expected = FinalCorrections(c).update(inp)
    assert out.law == "final corrections" and out.target_ne_m is None
    assert (out.hdg_cmd_rad, out.delta_s_cmd) == (expected.hdg_cmd_rad, expected.delta_s_cmd)
    assert -c.fc_intercept_max_deg < _relative_deg(out) < 0.0  # back to the line from its right
    high = replace(_inp(-900.0, 120.0, h_m=c.h_final_m + 10.0), submode=Submode.TERGUID)
    assert _backup(c)._follow(high).law == "backup"              # above h_final_m: Point-to-Target
    assert _backup(GncConfig())._follow(inp).law == "backup"      # off by default


def _straight_plan(along_from_m: float, length_m: float, airspeed_mps: float = 16.0):
    """An optimal plan straight along the approach line from ``along_from_m`` (still air: the
    wind-fixed path is the ground path), sampled at 25 Hz."""
    import numpy as np

    from flightsw.guidance.plan import Plan
    a = math.radians(APPROACH_DEG)
    t = np.linspace(0.0, length_m / airspeed_mps, int(length_m / airspeed_mps * 25) + 1)
    along = along_from_m + airspeed_mps * t
    n, e = along * math.cos(a), along * math.sin(a)
    return Plan("optimal", "spo", float(t[-1]), float(t[-1]), 1.0, 0.0, t, n, e, n, e, np.full(t.size, a),
                np.zeros(t.size), (0.0, 0.0), {}, 0.0, 0.0)


def test_terguid_brakes_for_the_overshoot_beyond_its_plan_below_h_final():
    """``terguid_brakes``: the plan follower judges the glide the height leaves against the plan's
    air path still ahead; the same brakes as Final Corrections give for that overshoot."""
    from flightsw.guidance.final import overshoot_brakes
    from flightsw.guidance.terminal import TerminalGuidance
    from flightsw.guidance.wind_frame import descent_time_and_airspeed

    c = GncConfig(terguid_brakes=1)
    t_s, airspeed = descent_time_and_airspeed(300.0, c.airspeed_mps, c.sink_mps, 150.0)
    glide_m = airspeed * t_s

    def follow(plan_m, h_m=300.0, config=c):
        terminal = TerminalGuidance(config)
        terminal.plan = _straight_plan(-glide_m, plan_m)
        return terminal._follow(replace(_inp(-glide_m, 0.0, h_m), submode=Submode.TERGUID))

    assert _straight_plan(0.0, 800.0).airspeed_mps == pytest.approx(16.0, rel=1e-9)
    on_glide, short_plan, long_plan = follow(glide_m), follow(glide_m - 60.0), follow(glide_m + 200.0)
    assert on_glide.law == "plan" and on_glide.delta_s_cmd == pytest.approx(c.delta_s_terminal, abs=1e-3)
    assert short_plan.delta_s_cmd == pytest.approx(overshoot_brakes(c, 60.0, t_s), abs=1e-3)
    assert c.delta_s_terminal < short_plan.delta_s_cmd < c.fc_delta_s_max
    assert long_plan.delta_s_cmd == 0.0                                       # short of it: brakes off
    assert math.isnan(follow(glide_m - 60.0, h_m=c.h_final_m + 50.0).delta_s_cmd)  # above h_final_m: the submode's
    assert math.isnan(follow(glide_m - 60.0, config=GncConfig(terguid_brakes=0)).delta_s_cmd)  # off: the submode's
