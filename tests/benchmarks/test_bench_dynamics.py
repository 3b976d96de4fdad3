"""Benchmark: simulated seconds per wall-clock second of each model alone, one trajectory.

Run on demand: ``python -m pytest tests/benchmarks/test_bench_dynamics.py -m benchmark -s``.
Prints figures; it asserts only that the models ran (a benchmark is not a timed test).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from links.deflection import SymAsym
from links.timebase import FRAME_PERIOD_S
from simulator.dynamics import StartState, make_model
from simulator.dynamics._jit import HAVE_NUMBA

SIM_SECONDS = 600.0
RHO = 1.225


@pytest.mark.benchmark
@pytest.mark.parametrize("dof", [3, 4, 6])
def test_bench_model_real_time_factor(dof):
    model = make_model("space_rider_class", dof=dof)
    wind = np.array([3.0, -2.0, 0.0])
    x = model.initial_state(StartState((0.0, 0.0, -3000.0), 0.0, 0.2), wind, RHO)
    x = model.step(x, FRAME_PERIOD_S, SymAsym(0.2, 0.0), wind, RHO)  # compile / warm up
    frames = int(SIM_SECONDS / FRAME_PERIOD_S)
    commands = [SymAsym(0.2, 0.5 * np.sin(0.01 * k)) for k in range(frames)]
    t0 = time.perf_counter()
    for command in commands:
        x = model.step(x, FRAME_PERIOD_S, command, wind, RHO)
    wall = time.perf_counter() - t0
    factor = SIM_SECONDS / wall
    print(f"\n{dof}DOF space_rider_class: {SIM_SECONDS:.0f} s simulated in {wall:.3f} s wall: "
          f"{factor:,.0f}x real time (numba: {HAVE_NUMBA})")
    assert np.all(np.isfinite(x))
