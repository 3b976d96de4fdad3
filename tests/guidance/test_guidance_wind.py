"""Wind-fixed frame, eqs. (199)-(201): drift from the wind table over the remaining descent, with
the uplinked table type itself (links.wind_table.WindTable) and a constant knowledge error."""

import numpy as np
import pytest

from flightsw.guidance.params import GuidanceParams
from flightsw.guidance.problem import GuidanceProblem, StartState, TargetState
from flightsw.guidance.solver import solve
from flightsw.guidance.wind_frame import air_position_ne_m, drift_ne_m, ground_track_ne_m
from links.wind_table import NO_TABLE, WindTable, WindTableError


def test_constant_wind_drift_is_wind_times_descent_time():
    table = WindTable.from_columns([0.0], [3.0], [-2.0])
    assert drift_ne_m(table, 1500.0, 5.0) == pytest.approx([900.0, -600.0])
    assert air_position_ne_m([10.0, 20.0], table, 1500.0, 5.0) == pytest.approx([910.0, -580.0])


def test_piecewise_linear_table_is_integrated_exactly_and_held_outside():
    table = WindTable.from_columns([100.0, 600.0], [2.0, 7.0], [0.0, 5.0])
    # below 100 m the wind is held at 2/0, above 600 m at 7/5
    h = np.linspace(0.0, 1000.0, 200001)
    wn = np.interp(h, table.altitude_m, table.north_mps)
    we = np.interp(h, table.altitude_m, table.east_mps)
    trap = lambda w: float(np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(h)))
    assert drift_ne_m(table, 1000.0, 4.0) == pytest.approx([trap(wn) / 4.0, trap(we) / 4.0], rel=1e-9)
    assert drift_ne_m(table, 350.0, 4.0)[0] == pytest.approx((2.0 * 100 + 0.5 * (2.0 + 4.5) * 250) / 4.0)


def test_ground_track_velocity_is_air_velocity_plus_wind():
    table = WindTable.from_columns([0.0, 400.0, 1500.0], [1.0, 4.0, 8.0], [-1.0, 0.0, 3.0])
    problem = GuidanceProblem(StartState(-2500.0, 1500.0, 2.0, 0.0), TargetState(0.0, 0.0, 0.3), 15.0,
                              altitude_m=1500.0, sink_rate_mps=5.0, wind=table)
    plan = solve(problem, GuidanceParams())
    assert plan.status == "optimal"
    t = plan.t_s
    air_v = np.stack([np.gradient(plan.north_wf_m, t), np.gradient(plan.east_wf_m, t)], -1)
    ground_v = np.stack([np.gradient(plan.north_m, t), np.gradient(plan.east_m, t)], -1)
    h = 1500.0 - 5.0 * t
    wind = np.stack([np.interp(h, table.altitude_m, table.north_mps), np.interp(h, table.altitude_m, table.east_mps)], -1)
    assert np.max(np.abs(ground_v - air_v - wind)[5:-5]) < 0.05
    assert (plan.north_m[0], plan.east_m[0]) == pytest.approx((-2500.0, 1500.0), abs=1e-6)
    assert np.hypot(plan.north_m[-1], plan.east_m[-1]) < 0.05
    # ground track helper agrees with the plan's ground arrays
    g = ground_track_ne_m(t, np.stack([plan.north_wf_m, plan.east_wf_m], -1), table, 1500.0, 5.0)
    assert np.allclose(g[:, 0], plan.north_m) and np.allclose(g[:, 1], plan.east_m)


def test_wind_table_is_validated():
    with pytest.raises(WindTableError, match="duplicate altitude"):
        WindTable.from_columns([0.0, 0.0], [1.0, 2.0], [0.0, 0.0])
    with pytest.raises(WindTableError, match="same length"):
        WindTable.from_columns([0.0, 10.0], [1.0], [0.0])
    with pytest.raises(ValueError):
        GuidanceProblem(StartState(0, 0, 0), TargetState(0, 0, 0), 15.0, 300.0,
                        wind=WindTable.from_columns([0.0], [1.0], [0.0]))
    with pytest.raises(TypeError, match="links.wind_table.WindTable"):
        GuidanceProblem(StartState(0, 0, 0), TargetState(0, 0, 0), 15.0, altitude_m=300.0, sink_rate_mps=5.0,
                        wind=([0.0], [1.0], [0.0]))
    with pytest.raises(ValueError, match="needs a wind table"):
        GuidanceProblem(StartState(0, 0, 0), TargetState(0, 0, 0), 15.0, 300.0, wind_bias_ne_mps=(1.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        GuidanceProblem(StartState(0, 0, 0), TargetState(0, 0, 0), 15.0, altitude_m=300.0, sink_rate_mps=5.0,
                        wind=NO_TABLE, wind_bias_ne_mps=(float("nan"), 0.0))


def test_the_table_arrays_are_built_once_and_read_only():
    table = WindTable.from_columns([-50.0, 100.0, 600.0], [1.0, 2.0, 7.0], [0.0, 0.0, 5.0], version=4)
    assert table.version == 4 and len(table.layers) == 3
    np.testing.assert_array_equal(table.altitude_m, [-50.0, 100.0, 600.0])
    np.testing.assert_array_equal(table.knots_m, [0.0, 100.0, 600.0])  # 0 and the layers above it
    # the integral at the knots: 0 at the ground; trapezoids of the interpolated wind above it
    w0 = 1.0 + 50.0 / 150.0
    assert table.integral_ne_m2_s[1, 0] == pytest.approx(0.5 * (w0 + 2.0) * 100.0)
    assert table.integral_ne_m2_s[2, 1] == pytest.approx(0.5 * 5.0 * 500.0)
    for arr in (table.altitude_m, table.north_mps, table.east_mps, table.knots_m, table.integral_ne_m2_s):
        assert not arr.flags.writeable
    # the guidance reads the arrays of the table it is given: no copy per cycle
    problem = GuidanceProblem(StartState(0, 0, 0), TargetState(0, 0, 0), 15.0, altitude_m=300.0,
                              sink_rate_mps=5.0, wind=table)
    assert problem.wind is table
    # equal tables compare equal (the arrays are derived, not compared) and survive pickling read-only
    import pickle
    again = pickle.loads(pickle.dumps(table))
    assert again == table and not again.integral_ne_m2_s.flags.writeable
    np.testing.assert_array_equal(again.integral_ne_m2_s, table.integral_ne_m2_s)


def test_no_layers_is_no_wind_and_a_bias_is_a_constant_wind():
    assert drift_ne_m(NO_TABLE, 1500.0, 5.0) == pytest.approx([0.0, 0.0])
    assert drift_ne_m(NO_TABLE, 1500.0, 5.0, (1.0, -2.0)) == pytest.approx([300.0, -600.0])
    table = WindTable.from_columns([0.0, 400.0, 1500.0], [1.0, 4.0, 8.0], [-1.0, 0.0, 3.0])
    shifted = WindTable.from_columns([0.0, 400.0, 1500.0], [1.5, 4.5, 8.5], [-3.0, -2.0, 1.0])
    t = np.linspace(0.0, 300.0, 31)
    air = np.zeros((31, 2))
    for h in (0.0, 200.0, 1000.0, 2000.0):
        assert drift_ne_m(table, h, 5.0, (0.5, -2.0)) == pytest.approx(drift_ne_m(shifted, h, 5.0), abs=1e-9)
    assert ground_track_ne_m(t, air, table, 1500.0, 5.0, (0.5, -2.0)) == pytest.approx(
        ground_track_ne_m(t, air, shifted, 1500.0, 5.0), abs=1e-9)


def test_no_fly_zones_are_ground_fixed_when_there_is_wind():
    table = WindTable.from_columns([0.0], [4.0], [0.0])          # 4 m/s towards the north all the way down
    base = GuidanceProblem(StartState(-3500.0, 600.0, 0.0, 0.0), TargetState(0.0, 0.0, 0.0), 15.0,
                           altitude_m=1500.0, sink_rate_mps=5.0, wind=table)
    free = solve(base, GuidanceParams())
    # a zone on the free plan's ground track (not on its air track)
    k = len(free.t_s) // 3
    from flightsw.guidance.zones import crosses_any_zone
    from flightsw.guidance.problem import CircleZone
    zone = CircleZone(float(free.north_m[k]), float(free.east_m[k]), 120.0)
    assert crosses_any_zone(free.north_m, free.east_m, [zone])
    plan = solve(GuidanceProblem(base.start, base.target, 15.0, altitude_m=1500.0, sink_rate_mps=5.0, wind=table,
                                 no_fly_zones=(zone,)), GuidanceParams())
    assert plan.status == "optimal"
    assert not crosses_any_zone(plan.north_m, plan.east_m, [zone])


def test_a_knowledge_error_that_fades_below_the_vehicle():
    """``b exp(-(h_b - h) / L)`` integrated from the ground to the vehicle: ``b L (1 - exp(-h_b / L))``;
    the ground track starts where the air position came from; a huge L is the constant bias."""
    import math

    from links.wind_table import WindLayer, make_table

    calm = make_table(1, [WindLayer(0.0, 0.0, 0.0), WindLayer(3000.0, 0.0, 0.0)])
    b, lc, hb, sink = (2.0, -1.0), 500.0, 1500.0, 5.0
    expected = lc * (1.0 - math.exp(-hb / lc)) / sink
    assert drift_ne_m(calm, hb, sink, b, lc) == pytest.approx([b[0] * expected, b[1] * expected], rel=1e-12)
    assert drift_ne_m(calm, hb, sink, b, 1e9) == pytest.approx(drift_ne_m(calm, hb, sink, b), rel=1e-5)
    start = np.array([100.0, -50.0])
    air = air_position_ne_m(start, calm, hb, sink, b, lc)
    assert ground_track_ne_m(0.0, air, calm, hb, sink, b, lc) == pytest.approx(start, abs=1e-9)
    # at the ground the whole drift has been flown: the ground track is the air position minus nothing to come
    assert ground_track_ne_m(hb / sink, air, calm, hb, sink, b, lc) == pytest.approx(air, abs=1e-9)
