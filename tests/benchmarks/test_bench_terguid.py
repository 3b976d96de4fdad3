"""Benchmark of TERGUID's active cycles on the inputs the flight software really sees.

The inputs are the ``GuidanceInput`` of every active terminal-guidance cycle (ENEMNG's search,
TERGUID's re-plans, including the Point-to-Target cycles near the ground) of in-process
flights of the shipped ``default`` and ``windy`` scenarios over several seeds, stored in
``tests/data/terguid_inputs.json.gz`` (regenerate: ``python tests/benchmarks/terguid_inputs.py``).
They are replayed in flight order through a fresh ``TerminalGuidance``, so every search sees
the plan in force it saw in flight, and the whole active cycle (``update`` or
``search_only``: the problem, both solves, the plan following) is timed.

Run on demand (about half a minute on the 2-core machine):
``python -m pytest tests/benchmarks/test_bench_terguid.py -m benchmark -s``

Each flight is replayed ``REPEATS`` times; the figure of a cycle is its fastest repeat (the
machine is shared: the minimum is the cost of the cycle, the rest is other load), and the
median repeat's percentiles are printed beside it. Asserted (machine-independent): every plan
is finite and well formed, every adopted plan is acceptable or the backup, and a replay gives
the same plans bit for bit. The goal (p99 <= 20 ms) is printed; the assertion on time is only
that p99 stays within a 40 ms frame.
"""

from __future__ import annotations

import gc
from collections import Counter

import numpy as np
import pytest

from flightsw.guidance.plan import STATUSES
from terguid_inputs import load, replay

REPEATS = 3
GOAL_P99_MS = 20.0


def _figures(ms: np.ndarray) -> str:
    return f"p50 {np.percentile(ms, 50):6.2f}  p99 {np.percentile(ms, 99):6.2f}  max {ms.max():6.2f} ms"


def _same(a, b) -> bool:
    arrays = ("t_s", "north_wf_m", "east_wf_m", "north_m", "east_m", "hdg_rad", "hdr_rad_s")
    return (a.status == b.status and a.method == b.method and a.params == b.params
            and a.path_time_s == b.path_time_s and all(np.array_equal(getattr(a, n), getattr(b, n)) for n in arrays))


def _check_plan(plan) -> None:
    assert plan.status in STATUSES
    assert plan.t_s.size >= 2 and np.all(np.diff(plan.t_s) > 0.0)
    for name in ("north_wf_m", "east_wf_m", "north_m", "east_m", "hdg_rad", "hdr_rad_s"):
        arr = getattr(plan, name)
        assert arr.shape == plan.t_s.shape and np.all(np.isfinite(arr)), name
    assert np.isfinite(plan.path_time_s) and abs(plan.t_s[-1] - plan.path_time_s) < 1e-9


@pytest.mark.benchmark
def test_bench_terguid_active_cycles():
    flights = load()
    replay(flights[0])  # warm-up: first calls, caches
    best: list[np.ndarray] = []
    runs: list[list[np.ndarray]] = [[] for _ in range(REPEATS)]
    planned: list[bool] = []
    statuses: Counter = Counter()
    print()
    for flight in flights:
        cycles = []
        for r in range(REPEATS):
            gc.collect()
            cycles.append(replay(flight))
            runs[r].append(np.array([c.wall_ms for c in cycles[-1]]))
        first, again = cycles[0], cycles[1]
        assert len(first) == len(flight.records) > 0
        for a, b in zip(first, again):
            _check_plan(a.plan)
            assert a.in_force in ("optimal", "suboptimal", "backup", "none" if a.kind == "search_only" else "-")
            assert _same(a.plan, b.plan), f"{flight.scenario} seed {flight.seed}: replay differs"
        statuses.update(f"{c.plan.status}/{c.plan.method}" for c in first)
        planned += [c.plan.status != "backup" for c in first]
        ms = np.min([[c.wall_ms for c in run] for run in cycles], axis=0)
        best.append(ms)
        print(f"{flight.scenario:8s} seed {flight.seed}: {len(ms):4d} active cycles  {_figures(ms)}")
    ms = np.concatenate(best)
    planning = np.array(planned)
    p99_each = [np.percentile(np.concatenate(r), 99) for r in runs]
    print(f"all       {len(ms)} active cycles (fastest of {REPEATS}):  {_figures(ms)}   (goal p99 <= {GOAL_P99_MS:.0f} ms)")
    print(f"planning  {planning.sum()} cycles (not the backup):       {_figures(ms[planning])}")
    print(f"p99 of each repeat: {', '.join(f'{v:.2f}' for v in p99_each)} ms")
    print("plans: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    assert np.percentile(ms, 99) < 40.0
