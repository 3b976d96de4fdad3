"""TERGUID's active cycles on inputs the flight software really saw (captured from in-process
default and windy flights, tests/data/terguid_inputs.json.gz; the timed version of this
replay is tests/benchmarks/test_bench_terguid.py).

Each flight's active cycles are replayed in flight order through a fresh TerminalGuidance, so
every search sees the plan in force it saw in flight: the plans must be well formed, the
plan in force acceptable (or the backup), and a second replay must give the same plans bit
for bit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from flightsw.guidance.plan import STATUSES

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from terguid_inputs import load, replay  # noqa: E402

ARRAYS = ("t_s", "north_wf_m", "east_wf_m", "north_m", "east_m", "hdg_rad", "hdr_rad_s")


@pytest.fixture(scope="module")
def flights():
    return load()


def test_the_fixture_holds_default_and_windy_flights(flights):
    assert {f.scenario for f in flights} == {"default", "windy"}
    assert all(len(f.records) > 20 for f in flights)
    kinds = {kind for f in flights for kind, _ in f.records}
    assert kinds == {"search_only", "update"}


@pytest.mark.parametrize("index", [0, 3])
def test_replayed_plans_are_well_formed_and_deterministic(flights, index):
    flight = flights[index]
    first, again = replay(flight), replay(flight)
    planned = 0
    for a, b in zip(first, again):
        plan = a.plan
        assert plan.status in STATUSES
        assert plan.t_s.size >= 2 and np.all(np.diff(plan.t_s) > 0.0)
        assert all(np.all(np.isfinite(getattr(plan, n))) for n in ARRAYS)
        assert a.in_force in ("optimal", "suboptimal", "backup") or (a.kind == "search_only" and a.in_force == "none")
        if plan.status in ("optimal", "suboptimal"):
            planned += 1
            assert plan.max_hdr_deg_s < 10.0 and plan.time_ratio < 0.01
        assert (a.plan.status, a.plan.method, a.plan.params) == (b.plan.status, b.plan.method, b.plan.params)
        assert all(np.array_equal(getattr(a.plan, n), getattr(b.plan, n)) for n in ARRAYS)
    assert planned > 10
