"""Benchmark of the terminal guidance generator (issue 4): Table 7 beside the thesis, latency,
and the two references for which problems have a plan at all.

Run on demand (about two minutes on the 2-core machine, one core):
``python -m pytest tests/benchmarks/test_bench_guidance.py -m benchmark -s``
or the same figures from the tool: ``parafoil-guidance mc --cases 1000 --seed 0 --reference``.

Prints figures. It asserts the goal that does not depend on the machine (auto is optimal for at
least 99 % of the problems inside the physical limit) and that no solve took a whole 40 ms
frame at p99; the latency goal (p99 <= 3 ms) is printed, not asserted (a benchmark is not a
timed test). Auto's optimal share is printed with the part the curvature-bounded fallback
(beyond the thesis) flew, and the family alone (auto with ``use_fallback = false``, and TPO)
is checked against the exhaustive scan of the thesis' family: it cannot beat the scan (beyond
the scan's own grid) and must not fall far behind it.
"""

from __future__ import annotations

import dataclasses
import io

import pytest

from flightsw.guidance.params import GuidanceParams
from groundstation.guidance_tool.cli import run_mc

CASES = 1000
SEED = 0


@pytest.mark.benchmark
def test_bench_guidance_table7_latency_and_references():
    out = io.StringIO()
    summary = run_mc(CASES, SEED, GuidanceParams(), reference=True, out=out)
    print()
    print(out.getvalue())
    auto = summary["modes"]["auto"]
    print(f"auto p99 {auto['p99_ms']:.2f} ms (goal <= 3 ms), max {auto['max_ms']:.2f} ms (frame 40 ms)")
    assert summary["cases"] == CASES >= 1000
    assert auto["optimal_inside_physical_limit"] >= 99.0
    assert auto["p99_ms"] < 40.0
    # the exhaustive scan bounds what the thesis' family can do: TPO must not beat it by much
    # (it uses a coarser grid) nor fall far behind it (the root enumeration finds what exists)
    fam = summary["family_reference"]["optimal"]
    family_only = run_mc(CASES, SEED, dataclasses.replace(GuidanceParams(), use_fallback=False),
                         reference=False, out=io.StringIO())["modes"]["auto"]
    print(f"auto optimal {auto['optimal']:.1f} %: the Dubins fallback flew {auto['fallback']:.1f} % of the problems; "
          f"the family alone (use_fallback = false) {family_only['optimal']:.1f} %, TPO "
          f"{summary['modes']['tpo']['optimal']:.1f} %, exhaustive scan of the family {fam:.1f} %")
    assert family_only["fallback"] == 0.0
    for family in (family_only["optimal"], summary["modes"]["tpo"]["optimal"]):
        assert fam - 2.0 <= family <= fam + 1.0
