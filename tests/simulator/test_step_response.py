"""Heading-rate step response (simulator/step_response.py): the helpers on known curves, the models on a vehicle, the CLI."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest

from links.timebase import FRAME_PERIOD_S
from simulator.dynamics import make_model
from simulator.step_response import CSV_FIELDS, first_order_fit_s, heading_rate_step, rise_time_s, settling_time_s
from simulator.trim import fit_reduced_models

SHORT_S = 20.0
"""Recorded time of the vehicle tests (s): every shipped vehicle has settled its heading rate by then."""
SMALL_STEP = 0.05
"""A deflection small enough for the linear models to hold (the 6DOF is nonlinear in delta_a)."""
NINE_STATE_AGREEMENT = 1e-3
"""9-state linear vs 6DOF heading rate after a small step, relative to the steady turn rate."""
REDUCED_AGREEMENT = 0.2
"""Reduced (phi, psi, p, r) vs 6DOF, relative to the steady turn rate, where it holds: it drops the
sideslip (v), so it only approximates the 6DOF (snowflake about 8.5 %, heavy 3 %)."""
REDUCED_MISS_SPACE_RIDER = 0.5
"""Space-Rider-class: with its strip-theory yaw damping the sideslip carries most of the yaw
damping, and the reduced model, without v, overshoots the heading rate by more than this (it
reaches 10.6 deg/s for a 6.8 deg/s turn); the 9-state model holds."""


def test_rise_time_and_fit_recover_a_known_first_order_lag():
    rng = np.random.default_rng(20261217)
    t = FRAME_PERIOD_S * np.arange(1, 1501)
    tau, gain = 2.7, 6.0
    clean = gain * (1.0 - np.exp(-t / tau))
    assert rise_time_s(t, clean, gain) == pytest.approx(tau, abs=FRAME_PERIOD_S)
    noisy = clean + rng.normal(0.0, 0.05, t.size)
    assert first_order_fit_s(t, noisy, gain) == pytest.approx(tau, rel=0.02)
    assert math.isnan(rise_time_s(t, clean, 0.0))
    assert math.isnan(rise_time_s(t, 0.1 * clean, gain))  # never reaches 63 %
    assert settling_time_s(t, clean, gain, 0.05) == pytest.approx(-tau * math.log(0.05), abs=FRAME_PERIOD_S)
    assert math.isnan(settling_time_s(t, 0.5 * clean, gain))  # never settles on the value


def test_fit_is_global_when_the_cost_has_two_minima():
    """A rise, a dip and a slow recovery (the roll-yaw coupled response) gives a cost with local
    minima near T = 0.6 s and 2.6 s; a bounded search over the whole interval lands on the worse
    one (2.6 s), the grid then refinement on the better one."""
    t = FRAME_PERIOD_S * np.arange(1, 1501)
    y = 1.0 - np.exp(-t / 0.5) - 0.6 * np.exp(-((t - 5.0) / 2.0) ** 2)
    tau = first_order_fit_s(t, y, 1.0)
    grid = np.geomspace(FRAME_PERIOD_S, t[-1], 2000)
    costs = [np.sum((y - (1.0 - np.exp(-t / g))) ** 2) for g in grid]
    assert tau == pytest.approx(grid[int(np.argmin(costs))], rel=0.01)


def test_full_step_time_constant_is_the_reduced_fit_of_the_vehicle_file():
    """The 63 % rise of the 6DOF curve is the definition of ``fit_reduced_models``' t_psi."""
    model = make_model("heavy")
    resp = heading_rate_step(model, 1.0, SHORT_S)
    fit = fit_reduced_models(model)
    assert resp.t63_6dof_s == pytest.approx(fit.t_psi_s, abs=FRAME_PERIOD_S)
    assert resp.steady_hdr_6dof_deg_s == pytest.approx(math.degrees(fit.k_psi_rad_s), rel=1e-6)
    assert resp.hdr_6dof_deg_s[-1] == pytest.approx(resp.steady_hdr_6dof_deg_s, rel=0.02)


@pytest.mark.parametrize("vehicle", ["snowflake", "heavy", "space_rider_class"])
def test_small_step_linear_models_follow_the_6dof(vehicle):
    resp = heading_rate_step(make_model(vehicle), SMALL_STEP, SHORT_S)
    scale = abs(resp.steady_hdr_6dof_deg_s)
    nine = np.max(np.abs(resp.hdr_nine_deg_s - resp.hdr_6dof_deg_s)) / scale
    reduced = np.max(np.abs(resp.hdr_reduced_deg_s - resp.hdr_6dof_deg_s)) / scale
    print(f"\n{vehicle}: max heading-rate difference / steady rate: 9-state {nine:.2e}, reduced {reduced:.3f}")
    assert nine < NINE_STATE_AGREEMENT
    if vehicle == "space_rider_class":
        assert reduced > REDUCED_MISS_SPACE_RIDER
    else:
        assert reduced < REDUCED_AGREEMENT
    assert np.all(np.isfinite(resp.reduced_poles_1_s))


BIG_CANOPY_MIN_RISE_S = 0.5
"""A 3000 kg system under a 27 m canopy does not reach 63 % of its turn rate faster than this (s):
its yaw inertia (with the enclosed air) over the strip-theory yaw damping makes it about 0.7 s."""
BIG_CANOPY_MIN_SETTLE_S = 5.0
"""...and its turn is not established (within 5 %) before the bank has built up (s)."""
TURN_RATE_RANGE_DEG_S = (5.0, 10.0)
"""The thesis' maximum turn rate of the Space Rider class (REFERENCES.md)."""


def test_space_rider_class_turns_its_heading_rate_in_about_a_second():
    resp = heading_rate_step(make_model("space_rider_class"), 1.0, SHORT_S)
    print(f"\nspace_rider_class: 63 % rise {resp.t63_6dof_s:.2f} s, settled {resp.t_settle_6dof_s:.2f} s, "
          f"LSQ first order {resp.t_first_order_fit_s:.2f} s")
    assert resp.t63_6dof_s > BIG_CANOPY_MIN_RISE_S and resp.t_first_order_fit_s > BIG_CANOPY_MIN_RISE_S
    assert resp.t_settle_6dof_s > BIG_CANOPY_MIN_SETTLE_S
    assert TURN_RATE_RANGE_DEG_S[0] <= resp.steady_hdr_6dof_deg_s <= TURN_RATE_RANGE_DEG_S[1]


def test_bad_step_is_refused():
    with pytest.raises(ValueError):
        heading_rate_step(make_model("snowflake"), 0.0)
    with pytest.raises(ValueError):
        heading_rate_step(make_model("snowflake"), 1.5)


def test_step_response_command_writes_the_plot_and_the_table(tmp_path):
    png, table = tmp_path / "step.png", tmp_path / "step.csv"
    out = subprocess.run([sys.executable, "-m", "simulator.app", "step-response", "--vehicle", "snowflake",
                          "--duration", "5", "--out-png", str(png), "--out-csv", str(table)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "63 % rise 6DOF" in out.stdout and "first-order LSQ T" in out.stdout
    assert png.stat().st_size > 0
    rows = list(csv.reader(table.open()))
    assert tuple(rows[0]) == CSV_FIELDS
    assert len(rows) - 1 == round(5.0 / FRAME_PERIOD_S)
    bad = subprocess.run([sys.executable, "-m", "simulator.app", "step-response", "--vehicle", "nope"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "nope" in bad.stderr
