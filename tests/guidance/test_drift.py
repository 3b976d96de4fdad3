"""The one wind-drift function (flightsw/guidance/wind_frame.py) against hand integrals, and its
three callers: TERGUID's solver, the simple approach and the Point-to-Target backup.

The drift over the descent from height h is int_0^h (W(h') + b) dh' / V, V = h / T the mean sink
over the fall time T, and T = int_0^h dh' / sink(h') with the still-air sink scaling as
1/sqrt(sigma) through the ISA atmosphere (links/atmosphere.py). The hand values below integrate
sigma on a fine grid (not the function's 16-layer midpoint rule) and the tables by trapezoids.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from flightsw.config import GncConfig
from flightsw.guidance.interface import GuidanceInput, bias_correlation_m, planning_air_data
from flightsw.guidance.simple import SimpleGuidance
from flightsw.guidance.solver import solve
from flightsw.guidance.terminal import TerminalGuidance
from flightsw.guidance.wind_frame import descent_drift_ne_m, drift_ne_m, fall_time_s
from flightsw.modes.submode import Submode
from links.atmosphere import density_ratio
from links.messages import NavState
from links.wind_table import NO_TABLE, WindTable

SINK_MPS = 4.4
LP_ALT_M = 150.0


def isa_fall_time_s(height_m: float, sink_mps: float = SINK_MPS, landing_alt_m: float = LP_ALT_M) -> float:
    """int_0^h sqrt(sigma(h_LP + h')) dh' / sink, trapezoids on 20001 points."""
    h = np.linspace(0.0, height_m, 20001)
    f = np.sqrt([density_ratio(landing_alt_m + x) for x in h]) / sink_mps
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(h)))


def test_fall_time_integrates_the_sink_through_the_atmosphere():
    for h in (10.0, 400.0, 1500.0, 3000.0):
        assert fall_time_s(h, SINK_MPS, LP_ALT_M) == pytest.approx(isa_fall_time_s(h), rel=1e-5)
    # the sea-level-sink shortcut h / sink overestimates the time: by 4.4 % from 1500 m above a
    # landing point at 150 m (sigma 0.85 at 1650 m: the sink is 8.4 % faster up there, 0.7 % at
    # the ground), less from lower down
    shortcut = 1500.0 / SINK_MPS
    assert shortcut / fall_time_s(1500.0, SINK_MPS, LP_ALT_M) == pytest.approx(1.0445, abs=5e-4)
    low_shortcut = 300.0 / SINK_MPS
    assert shortcut / fall_time_s(1500.0, SINK_MPS, LP_ALT_M) > low_shortcut / fall_time_s(300.0, SINK_MPS, LP_ALT_M)
    # higher landing point, thinner air all the way down: shorter still; nothing to fall, no time
    assert fall_time_s(1500.0, SINK_MPS, 2000.0) < fall_time_s(1500.0, SINK_MPS, LP_ALT_M)
    assert fall_time_s(0.0, SINK_MPS) == 0.0 and fall_time_s(-5.0, SINK_MPS) == 0.0


def test_constant_wind_drifts_wind_times_the_isa_fall_time():
    table = WindTable.from_columns([0.0], [3.0], [-2.0])
    t = isa_fall_time_s(1500.0)
    assert descent_drift_ne_m(table, 1500.0, SINK_MPS, LP_ALT_M) == pytest.approx((3.0 * t, -2.0 * t), rel=1e-5)
    # not the sea-level shortcut 3 m/s * 1500 m / 4.4 m/s (1023 m): 44 m less
    assert descent_drift_ne_m(table, 1500.0, SINK_MPS, LP_ALT_M)[0] < 3.0 * 1500.0 / SINK_MPS - 40.0
    # a knowledge error b is a constant wind on top: b * T more
    biased = descent_drift_ne_m(table, 1500.0, SINK_MPS, LP_ALT_M, (0.5, 1.0))
    assert biased == pytest.approx((3.5 * t, -1.0 * t), rel=1e-5)


def test_two_layer_table_is_the_trapezoid_over_the_mean_isa_sink():
    # 2 m/s north, 1 m/s west at the ground; 6 m/s north, 3 m/s east at 1000 m; held above
    table = WindTable.from_columns([0.0, 1000.0], [2.0, 6.0], [-1.0, 3.0])
    for h, integral in ((1000.0, (0.5 * (2.0 + 6.0) * 1000.0, 0.5 * (-1.0 + 3.0) * 1000.0)),
                        (1500.0, (4000.0 + 6.0 * 500.0, 1000.0 + 3.0 * 500.0)),
                        (400.0, (0.5 * (2.0 + 3.6) * 400.0, 0.5 * (-1.0 + 0.6) * 400.0))):
        mean_sink = h / isa_fall_time_s(h)
        expected = (integral[0] / mean_sink, integral[1] / mean_sink)
        assert descent_drift_ne_m(table, h, SINK_MPS, LP_ALT_M) == pytest.approx(expected, rel=1e-5)
        # the same number the solver's call gives at that mean sink (one drift function)
        assert tuple(drift_ne_m(table, h, mean_sink)) == pytest.approx(expected, rel=1e-5)


def test_the_mean_sink_is_within_a_percent_of_the_layer_by_layer_isa_integral():
    # a wind that grows with height meets the faster sink of thin air: the mean-sink drift
    # int W dh * T / h against int W(h) sqrt(sigma(h)) dh / sink (the time spent in each layer)
    table = WindTable.from_columns([0.0, 300.0, 1000.0, 3000.0], [-5.0, -7.0, -8.0, -9.0], [0.0, 1.0, 3.0, 4.0])
    h = np.linspace(0.0, 1500.0, 20001)
    dt = np.sqrt([density_ratio(LP_ALT_M + x) for x in h]) / SINK_MPS
    winds = (np.interp(h, table.altitude_m, table.north_mps), np.interp(h, table.altitude_m, table.east_mps))
    layered = [float(np.sum(0.5 * ((w * dt)[1:] + (w * dt)[:-1]) * np.diff(h))) for w in winds]
    drift = descent_drift_ne_m(table, 1500.0, SINK_MPS, LP_ALT_M)
    assert abs(drift[0] - layered[0]) < 0.01 * abs(layered[0])
    assert abs(drift[1] - layered[1]) < 0.02 * abs(layered[1])


def test_heights_below_and_above_the_table_hold_its_end_layers():
    table = WindTable.from_columns([200.0, 800.0], [2.0, 8.0], [1.0, -1.0])
    # entirely below the first layer: its wind all the way
    t = isa_fall_time_s(150.0)
    assert descent_drift_ne_m(table, 150.0, SINK_MPS, LP_ALT_M) == pytest.approx((2.0 * t, 1.0 * t), rel=1e-5)
    # above the last: first layer's wind below 200 m, linear to 800 m, last layer's wind above
    h = 2000.0
    integral = (2.0 * 200.0 + 0.5 * (2.0 + 8.0) * 600.0 + 8.0 * 1200.0, 1.0 * 200.0 + 0.0 + -1.0 * 1200.0)
    mean_sink = h / isa_fall_time_s(h)
    assert descent_drift_ne_m(table, h, SINK_MPS, LP_ALT_M) == pytest.approx(
        (integral[0] / mean_sink, integral[1] / mean_sink), rel=1e-5)
    # a layer below the landing point's ground counts from the ground up (wind interpolated at 0 m)
    low = WindTable.from_columns([-100.0, 100.0], [0.0, 4.0], [0.0, 0.0])
    mean_sink = 300.0 / isa_fall_time_s(300.0)
    assert descent_drift_ne_m(low, 300.0, SINK_MPS, LP_ALT_M)[0] == pytest.approx(
        (0.5 * (2.0 + 4.0) * 100.0 + 4.0 * 200.0) / mean_sink, rel=1e-5)
    # at or below the ground nothing is left to drift; no table and no error: no drift
    assert descent_drift_ne_m(table, 0.0, SINK_MPS, LP_ALT_M) == (0.0, 0.0)
    assert descent_drift_ne_m(table, -3.0, SINK_MPS, LP_ALT_M) == (0.0, 0.0)
    assert descent_drift_ne_m(NO_TABLE, 900.0, SINK_MPS, LP_ALT_M) == (0.0, 0.0)


# --- its callers: the simple approach and the Point-to-Target backup aim at the landing
# point's air position, -drift; TERGUID's plan carries the drift its solver moved the start by

WINDY = WindTable.from_columns([0.0, 300.0, 1000.0, 3000.0], [-4.5, -6.5, -7.5, -8.5], [0.0, 0.5, 2.5, 3.5])


def _bias(inp: GuidanceInput) -> tuple[float, float]:
    nav = inp.nav
    return (nav.wind_ne_mps[0] - nav.wind_table_ne_mps[0], nav.wind_ne_mps[1] - nav.wind_table_ne_mps[1])


def _input(h_m: float, submode: Submode, estimate_ne_mps=None) -> GuidanceInput:
    table_wind = WINDY.wind_ne_mps(h_m)
    estimate = table_wind if estimate_ne_mps is None else estimate_ne_mps
    nav = NavState(100.0, True, (-900.0, 250.0, -h_m), (15.0, 0.0, 4.4), (0.0, 0.0, 0.3), (0.0, 0.0, 0.0), h_m,
                   "radalt", estimate, 0.3, table_wind)
    return GuidanceInput(nav, submode, 0.0, WINDY, LP_ALT_M)


@pytest.mark.parametrize("estimate", [None, (-6.0, 1.5)])
def test_simple_approach_aims_at_minus_the_drift(estimate):
    config = GncConfig()
    inp = _input(700.0, Submode.HOMING, estimate)
    bias = _bias(inp)
    drift = descent_drift_ne_m(WINDY, 700.0, config.sink_mps, LP_ALT_M, bias, bias_correlation_m(config))
    out = SimpleGuidance(config).update(inp)
    assert out.aim_ne_m == pytest.approx((-drift[0], -drift[1]), abs=1e-9)
    assert out.drift_ne_m == drift  # what telemetry reports (PARAFOIL_WIND)


def test_point_to_target_aims_at_minus_the_drift():
    config = GncConfig()
    terminal = TerminalGuidance(config)
    terminal.backup_active = True
    inp = _input(500.0, Submode.TERGUID, (-5.5, 1.0))
    bias = _bias(inp)
    drift = descent_drift_ne_m(WINDY, 500.0, config.sink_mps, LP_ALT_M, bias, bias_correlation_m(config))
    out = terminal._follow(inp)
    assert out.target_ne_m == pytest.approx((-drift[0], -drift[1]), abs=1e-9)
    assert out.aim_ne_m == out.target_ne_m and out.drift_ne_m == drift


def test_terguid_solves_with_the_same_drift_at_its_maneuver_time():
    config = GncConfig()
    terminal = TerminalGuidance(config)
    inp = _input(1200.0, Submode.TERGUID, (-8.0, 2.0))
    problem, _ = terminal._problem(inp)
    assert problem.wind is WINDY  # the uplinked table itself, the knowledge error beside it
    table_wind = inp.nav.wind_table_ne_mps
    assert problem.wind_bias_ne_mps == pytest.approx((-8.0 - table_wind[0], 2.0 - table_wind[1]))
    # T_m: the ISA time to the ground less the margin kept in hand above the final-corrections height
    t_ground = fall_time_s(1200.0, config.sink_mps, LP_ALT_M)
    t_final = fall_time_s(config.h_final_m, config.sink_mps, LP_ALT_M)
    # the gusty air's slack (the navigation's roughness unknown here): a fraction of the time from
    # h_final_m kept on top, and below h_final_m a fraction of the time to the ground (continuous there)
    low = config.terminal_time_margin_low
    assert low > 0.0
    assert problem.maneuver_time_s == pytest.approx(t_ground - config.terminal_time_margin * (t_ground - t_final)
                                                    - low * t_final)
    none = TerminalGuidance(replace(config, terminal_time_margin_low=0.0))
    assert none._problem(inp)[0].maneuver_time_s == pytest.approx(problem.maneuver_time_s + low * t_final)
    below = _input(300.0, Submode.TERGUID, (-8.0, 2.0))
    t_300 = fall_time_s(300.0, config.sink_mps, LP_ALT_M)
    assert none._problem(below)[0].maneuver_time_s == pytest.approx(t_300)
    assert terminal._problem(below)[0].maneuver_time_s == pytest.approx((1.0 - low) * t_300)
    # terminal_time_margin_low_still: where the air is vertically still, that fraction instead (the
    # default, negative: the same slack there, flown off by terguid_brakes)
    still = replace(below, nav=replace(below.nav, sink_rough_mps=0.5 * config.sink_still_air_rms_mps))
    gusty = replace(below, nav=replace(below.nav, sink_rough_mps=2.0 * config.sink_still_air_rms_mps))
    assert config.terminal_time_margin_low_still < 0.0
    assert terminal._problem(still)[0].maneuver_time_s == pytest.approx((1.0 - low) * t_300)
    none_still = TerminalGuidance(replace(config, terminal_time_margin_low_still=0.0))
    assert none_still._problem(still)[0].maneuver_time_s == pytest.approx(t_300)
    assert none_still._problem(gusty)[0].maneuver_time_s == pytest.approx((1.0 - low) * t_300)
    # terminal_time_margin_calm_mps: the still-air exception only in a wind lighter than that
    calm_only = TerminalGuidance(replace(config, terminal_time_margin_low_still=0.0, terminal_time_margin_calm_mps=2.0))
    light = replace(still, nav=replace(still.nav, wind_ne_mps=(1.0, -1.0)))
    strong = replace(still, nav=replace(still.nav, wind_ne_mps=(-8.0, 2.0)))
    assert calm_only._problem(light)[0].maneuver_time_s == pytest.approx(t_300)
    assert calm_only._problem(strong)[0].maneuver_time_s == pytest.approx((1.0 - low) * t_300)
    assert problem.wind_bias_correlation_m == bias_correlation_m(config)  # the error fades below the vehicle
    plan = solve(problem, terminal.params)
    assert plan.status in ("optimal", "suboptimal")
    drift = drift_ne_m(WINDY, 1200.0, problem.sink_rate_mps, problem.wind_bias_ne_mps, problem.wind_bias_correlation_m)
    assert plan.drift_ne_m == pytest.approx(tuple(drift), rel=1e-12)
    # with the thesis' constant error: the same as the table shifted by the error (what the
    # guidance built every cycle before)
    problem = replace(problem, wind_bias_correlation_m=math.inf)
    plan = solve(problem, terminal.params)
    b = problem.wind_bias_ne_mps
    shifted = WindTable.from_columns(WINDY.altitude_m, WINDY.north_mps + b[0], WINDY.east_mps + b[1])
    again = solve(replace(problem, wind=shifted, wind_bias_ne_mps=(0.0, 0.0)), terminal.params)
    assert again.drift_ne_m == pytest.approx(plan.drift_ne_m, rel=1e-9)
    assert np.allclose(again.north_m, plan.north_m, atol=1e-6) and np.allclose(again.east_m, plan.east_m, atol=1e-6)


def test_the_final_approach_fix_is_placed_for_the_final_glide_at_its_trim_and_estimated_sink():
    """With ``terguid_final_leg`` the plan ends at the final approach fix, ``h_final V / sink``
    before the landing point along the approach (air frame): V the airspeed at
    ``fc_delta_s_trim`` (slower than the planning airspeed by ``fc_airspeed_per_delta_s_mps``
    per unit of deflection), the sink the planning sink: a faster estimate moves the fix in, a
    slower one (under the floor) leaves it where the configured sink puts it, unless the air is
    still (``sink_still_air_rms_mps``)."""
    base = GncConfig(terguid_final_leg=1, final_corrections=1, final_law=1)
    chi = 0.0  # the approach heading of _input
    slow_sink = base.sink_mps - 0.7  # a slow canopy: the planning floor keeps the configured sink

    def fix(config, sink_sl_mps=float("nan"), rough_mps=float("nan")):
        inp = _input(1200.0, Submode.TERGUID)
        inp = replace(inp, nav=replace(inp.nav, sink_sl_mps=sink_sl_mps, sink_rough_mps=rough_mps))
        problem, leg_s = TerminalGuidance(config)._problem(inp)
        planning_sink = planning_air_data(config, inp.nav)[1]
        assert leg_s == pytest.approx(fall_time_s(config.h_final_m, planning_sink, LP_ALT_M))
        assert problem.target.heading_rad == chi and problem.target.east_m == pytest.approx(0.0)
        return problem.target.north_m

    unbraked = fix(base)
    assert unbraked == pytest.approx(-base.h_final_m * base.airspeed_mps / base.sink_mps)
    trimmed = replace(base, fc_delta_s_trim=0.25)
    v_trim = base.airspeed_mps - 0.25 * base.fc_airspeed_per_delta_s_mps
    assert fix(trimmed) == pytest.approx(-base.h_final_m * v_trim / base.sink_mps)
    assert fix(trimmed, slow_sink) == pytest.approx(-base.h_final_m * v_trim / base.sink_mps)
    fast_sink = base.sink_mps + 0.7
    assert fix(trimmed, fast_sink) == pytest.approx(-base.h_final_m * v_trim / fast_sink)
    # where the air is still (sink_still_air_rms_mps), the slow canopy's own glide
    still = replace(trimmed, sink_still_air_rms_mps=0.35)
    assert fix(still, slow_sink, rough_mps=0.2) == pytest.approx(-base.h_final_m * v_trim / slow_sink)
    assert fix(still, slow_sink, rough_mps=0.6) == pytest.approx(-base.h_final_m * v_trim / base.sink_mps)
    # below h_ThrsT2FC the plan ends at the landing point itself
    low = _input(300.0, Submode.TERGUID)
    problem, leg_s = TerminalGuidance(trimmed)._problem(low)
    assert leg_s == 0.0 and (problem.target.north_m, problem.target.east_m) == (0.0, 0.0)
