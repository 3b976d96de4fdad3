"""Benchmark of the trackers' per-frame cost (issue 10: LQR <= 0.2 ms, MPC <= 5 ms at p99).

The inputs: 60 s of a terminal-like plan (an S-turn whose heading rate swings +-6 deg/s, then a
30 deg step, crossing north) flown in closed loop by the LQR on the discretised first-order
model; each frame's ``TrackerInput`` is stored and replayed through a fresh PID, LQR and MPC, for
the file's fitted vehicle (T = 0.08 s) and a big canopy (T = 3 s). Only ``update`` is timed
(``perf_counter_ns``); the construction (discretisation, gains, the QP set-up) is printed apart.

Run on demand (a few seconds):
``python -m pytest tests/benchmarks/test_bench_trackers.py -m benchmark -s``

Each replay runs ``REPEATS`` times; a frame's figure is its fastest repeat (the machine is
shared: the minimum is the cost, the rest is other load), the median repeat's p99 is printed
beside it. Asserted (machine-independent): every output finite and in range, and p99 within a
40 ms frame; the goals are printed, not asserted (a benchmark is not a timed test). The MPC's
fallbacks (time limit or failed QP) are counted and printed.
"""

from __future__ import annotations

import gc
import math
import time

import numpy as np
import pytest

from tests.flightsw.control.closed_loop import nav_of
from flightsw.control.factory import TRACKERS, make_tracker
from flightsw.control.heading import shipped_heading_model
from flightsw.control.linear_model import HeadingModel
from flightsw.control.params import TrackerParams
from flightsw.control.tracker import TrackerInput
from links.timebase import FRAME_PERIOD_S

REPEATS = 5
DURATION_S = 60.0
GOAL_P99_MS = {"pid": None, "lqr": 0.2, "mpc": 5.0}
FRAME_BUDGET_MS = FRAME_PERIOD_S * 1e3


def _plan_heading_rad(t_s: np.ndarray) -> np.ndarray:
    """An S-turn (rate +-6 deg/s over 20 s periods) from 150 deg, then from 40 s a 30 deg step."""
    rate_amp = math.radians(6.0)
    w = 2 * math.pi / 20.0
    s_turn = math.radians(150.0) + rate_amp / w * (1.0 - np.cos(w * np.minimum(t_s, 40.0)))
    return np.where(t_s < 40.0, s_turn, s_turn + math.radians(30.0))


PLANTS = {
    "first-order T 0.08 s": lambda p: HeadingModel.first_order(p.k_psi_deg_s, 0.08),
    "first-order T 3 s": lambda p: HeadingModel.first_order(p.k_psi_deg_s, 3.0),
    "fitted Space-Rider-class (flies)": lambda p: shipped_heading_model(),
}
"""The models the trackers are built on and fly against here (the last is the in-flight default)."""


def _inputs(params: TrackerParams, model: HeadingModel) -> list[TrackerInput]:
    plant = model.discretise(params.dt_s)
    flyer = make_tracker("lqr", params, model)
    h = params.horizon_steps
    names = model.state_names
    x = np.zeros(len(names))
    x[names.index("psi")] = math.radians(145.0)
    frames = []
    for k in range(int(round(DURATION_S / params.dt_s))):
        t = k * params.dt_s
        grid = t + params.dt_s * np.arange(h + 2)
        hdg_all = _plan_heading_rad(grid)
        hdg = np.remainder(hdg_all[:-1] + math.pi, 2 * math.pi) - math.pi
        hdr = np.diff(hdg_all) / params.dt_s  # finite differences (eq. 189)
        inp = TrackerInput(t, nav_of(x, names, t), hdg, hdr)
        frames.append(inp)
        x = plant.ad @ x + plant.bd * flyer.update(inp).delta_a
    return frames


def _replay(tracker, frames) -> np.ndarray:
    tracker.reset()
    ms = np.empty(len(frames))
    clock = time.perf_counter_ns
    for i, inp in enumerate(frames):
        t0 = clock()
        out = tracker.update(inp)
        ms[i] = (clock() - t0) * 1e-6
        assert math.isfinite(out.delta_a) and abs(out.delta_a) <= 1.0 and math.isfinite(out.hdr_cmd_rad_s)
    return ms


@pytest.mark.benchmark
@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_bench_tracker_frame_cost(plant):
    params = TrackerParams()
    model = PLANTS[plant](params)
    frames = _inputs(params, model)
    print(f"\ntracker per-frame cost, {plant}, {len(frames)} frames, best of {REPEATS} "
          f"(H_p {params.horizon_steps}, MPC time limit {params.mpc_time_limit_s * 1e3:.1f} ms)")
    for name in TRACKERS:
        t0 = time.perf_counter()
        tracker = make_tracker(name, params, model)
        build_ms = (time.perf_counter() - t0) * 1e3
        _replay(tracker, frames[:50])  # warm-up
        gc.collect()
        gc.disable()
        try:
            runs = np.array([_replay(tracker, frames) for _ in range(REPEATS)])
        finally:
            gc.enable()
        best = runs.min(axis=0)
        median_p99 = float(np.median(np.percentile(runs, 99, axis=1)))
        p50, p99 = np.percentile(best, [50, 99])
        goal = GOAL_P99_MS[name]
        goal_text = f"goal p99 <= {goal} ms: {'met' if p99 <= goal else 'MISSED'}" if goal else "no goal"
        fallbacks = getattr(tracker, "fallbacks", None)
        print(f"  {name:4} p50 {p50:7.4f}  p99 {p99:7.4f}  max {best.max():7.4f} ms  (median-repeat p99 "
              f"{median_p99:7.4f})  build {build_ms:6.1f} ms  {goal_text}"
              + (f"  fallbacks {fallbacks} in {REPEATS * len(frames) + 50} frames" if fallbacks is not None else ""))
        assert p99 < FRAME_BUDGET_MS
