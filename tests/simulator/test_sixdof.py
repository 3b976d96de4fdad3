"""Must-hold behaviour of the 6DOF model (issue 3) and checks of its physics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from links.deflection import SymAsym
from links.timebase import FRAME_PERIOD_S
from simulator.dynamics import StartState, make_model
from simulator.dynamics.sixdof import SixDofModel
from simulator.trim import format_trim_table, trim_table, turn_trim
from simulator.vehicles.loader import load_vehicle

RHO = 1.225
CALM = np.zeros(3)
VEHICLES = ("space_rider_class", "snowflake", "heavy")


def _fly(model, x, seconds, command, wind=CALM, rho=RHO):
    for _ in range(int(round(seconds / FRAME_PERIOD_S))):
        x = model.step(x, FRAME_PERIOD_S, command, wind, rho)
    return x


def _air_angles(model, x, command, wind=CALM):
    truth = model.truth(x, command, wind, RHO)
    v_air = truth.v_ned_mps - wind
    fpa = -math.asin(v_air[2] / np.linalg.norm(v_air))
    return truth.airspeed_mps, fpa, truth.euler_rad[2]


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("delta_s", [0.0, 0.5])
def test_trimmed_glide_holds_for_60_s(name, delta_s):
    model = make_model(name)
    command = SymAsym(delta_s, 0.0)
    x0 = model.initial_state(StartState((0.0, 0.0, -2000.0), 0.3, delta_s), CALM, RHO)
    v0, fpa0, psi0 = _air_angles(model, x0, command)
    x = x0
    worst = [0.0, 0.0, 0.0]
    for _ in range(int(60.0 / FRAME_PERIOD_S)):
        x = model.step(x, FRAME_PERIOD_S, command, CALM, RHO)
        v, fpa, psi = _air_angles(model, x, command)
        worst = [max(worst[0], abs(v / v0 - 1.0)), max(worst[1], abs(fpa - fpa0)),
                 max(worst[2], abs(math.remainder(psi - psi0, 2 * math.pi)))]
    assert worst[0] < 0.01
    assert math.degrees(worst[1]) < 0.2
    assert math.degrees(worst[2]) < 0.5


@pytest.mark.parametrize("name", VEHICLES)
def test_more_symmetric_deflection_lowers_airspeed(name):
    model = make_model(name)
    speeds = [model.glide_trim(ds, RHO).airspeed_mps for ds in (0.0, 0.25, 0.5, 0.75, 1.0)]
    assert all(b < a for a, b in zip(speeds, speeds[1:]))
    flown = []
    for ds in (0.0, 1.0):
        x = model.initial_state(StartState((0.0, 0.0, -2000.0), 0.0, 0.0), CALM, RHO)
        x = _fly(model, x, 30.0, SymAsym(ds, 0.0))
        flown.append(model.truth(x, SymAsym(ds, 0.0), CALM, RHO).airspeed_mps)
    assert flown[1] < flown[0] - 0.3


@pytest.mark.parametrize("name", VEHICLES)
def test_positive_delta_a_gives_positive_heading_rate(name):
    model = make_model(name)
    for da in (0.25, 1.0):
        right = turn_trim(model, 0.0, da)
        left = turn_trim(model, 0.0, -da)
        assert right.heading_rate_rad_s > 0.0
        assert left.heading_rate_rad_s == pytest.approx(-right.heading_rate_rad_s, rel=1e-6)


def test_tail_wind_adds_wind_speed_to_ground_speed_in_steady_glide():
    model = make_model("space_rider_class")
    wind = np.array([0.0, 8.0, 0.0])  # blowing east; the vehicle heads east: a tail wind
    x = model.initial_state(StartState((0.0, 0.0, -2000.0), math.pi / 2, 0.0), wind, RHO)
    x = _fly(model, x, 30.0, SymAsym(0.0, 0.0), wind)
    truth = model.truth(x, SymAsym(0.0, 0.0), wind, RHO)
    glide = model.glide_trim(0.0, RHO)
    assert truth.v_ned_mps[1] == pytest.approx(glide.horizontal_airspeed_mps + 8.0, abs=0.01)
    assert truth.v_ned_mps[2] == pytest.approx(glide.sink_mps, abs=0.01)


def test_turn_in_wind_is_the_still_air_turn_drifting_with_the_wind():
    """Galilean invariance: in a uniform wind the air-relative motion is that of still air.

    This fails if the apparent-mass acceleration is taken over the ground (eq. 70 as printed)
    instead of relative to the air (sixdof.py docstring).
    """
    model = make_model("space_rider_class")
    wind = np.array([7.0, -4.0, 0.0])
    command = SymAsym(0.1, 0.8)
    start = StartState((0.0, 0.0, -2000.0), 0.0, 0.1)
    still = _fly(model, model.initial_state(start, CALM, RHO), 40.0, command)
    windy = _fly(model, model.initial_state(start, wind, RHO), 40.0, command, wind)
    np.testing.assert_allclose(windy[3:6], still[3:6], atol=1e-8)
    np.testing.assert_allclose(windy[9:12], still[9:12], atol=1e-8)
    np.testing.assert_allclose(windy[0:3] - still[0:3], 40.0 * wind, atol=1e-6)


def test_space_rider_trim_is_in_the_public_ranges_and_every_row_is_in_the_readme():
    """Every row of the trim table (delta_s 0, 0.25, 0.5, 0.75): the unbraked glide in the public
    ranges of ../shared/REFERENCES.md (V 15-17 m/s, sink 4-5 m/s, L/D 3.3-4, 5-10 deg/s at full
    deflection); braking slows the glide, flattens it and leaves less turn (max delta_a is
    1 - delta_s), sink stays 4-5 m/s; and the README's table is this table."""
    model = make_model("space_rider_class")
    rows = trim_table(model)
    print("\n" + format_trim_table(rows))
    assert [r.delta_s for r in rows] == [0.0, 0.25, 0.5, 0.75]
    glide = rows[0]
    assert 15.0 <= glide.airspeed_mps <= 17.0 and 3.3 <= glide.glide_ratio <= 4.0
    assert 5.0 <= math.degrees(glide.max_turn_rate_rad_s) <= 10.0
    for row in rows:
        assert 4.0 <= row.sink_mps <= 5.0 and row.airspeed_mps >= 14.0, row
    for faster, slower in zip(rows, rows[1:]):
        assert slower.airspeed_mps < faster.airspeed_mps
        assert slower.glide_ratio < faster.glide_ratio
        assert slower.max_turn_rate_rad_s < faster.max_turn_rate_rad_s
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for row in rows:
        line = (f"| {row.delta_s:.2f} | {row.airspeed_mps:.2f} | {row.sink_mps:.2f} | {row.glide_ratio:.2f} "
                f"| {math.degrees(row.max_turn_rate_rad_s):.2f} |")
        assert line in readme, f"README trim table lacks {line}"
    params = load_vehicle("space_rider_class")
    assert params.area_m2 == pytest.approx(270.0) and params.mass_kg == pytest.approx(3000.0)


def test_density_lowers_trim_airspeed_with_height():
    model = make_model("space_rider_class")
    v_low = model.glide_trim(0.0, 1.225).airspeed_mps
    v_high = model.glide_trim(0.0, 0.736).airspeed_mps  # ISA ~5 km
    assert v_high / v_low == pytest.approx(math.sqrt(1.225 / 0.736), rel=1e-9)


def test_specific_force_in_a_steady_turn_is_lift_and_centripetal():
    model = make_model("space_rider_class")
    turn = turn_trim(model, 0.0, 1.0)
    truth = model.truth(turn.state, SymAsym(0.0, 1.0), CALM, RHO)
    # steady turn: inertial acceleration is centripetal, V_h * psi' horizontal
    v_h = math.hypot(truth.v_ned_mps[0], truth.v_ned_mps[1])
    expected = math.hypot(9.80665, v_h * turn.heading_rate_rad_s)
    assert np.linalg.norm(truth.specific_force_body_mps2) == pytest.approx(expected, rel=1e-3)


def test_apparent_mass_slows_the_heave_response():
    """With apparent mass the same force accelerates the canopy less (eq. 80 mass matrix)."""
    params = load_vehicle("space_rider_class")
    model = SixDofModel(params)
    m = model.mass_matrix(RHO)
    assert m[2, 2] > params.mass_kg + 1000.0  # heave apparent mass C ~ 1900 kg at sea level
    assert np.allclose(m, m.T)  # the eq. (80) mass matrix is symmetric
    assert np.all(np.linalg.eigvalsh(m) > 0.0)


def test_euler_guard_keeps_the_derivative_finite_at_90_deg_pitch():
    model = make_model("snowflake")
    x = model.initial_state(StartState((0.0, 0.0, -100.0), 0.0, 0.0), CALM, RHO)
    x[4] = math.pi / 2
    assert np.all(np.isfinite(model.derivative(x, SymAsym(0.0, 0.0), CALM, RHO)))
