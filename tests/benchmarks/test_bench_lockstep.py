"""Lockstep speed of the default flight: simulated seconds per wall second, through the three
processes on loopback (`parafoil-gcs launch`) and in-process (the campaign's flight). Prints;
run with ``python -m pytest tests/benchmarks/test_bench_lockstep.py -m benchmark -s``.
Goal (onboard-integrity issue): at least 50 through the processes."""

import json
import time

import pytest

from links.scenario import load
from simulator.campaign.inprocess import InProcessFlight
from tests.e2e.helpers import gcs, run

GOAL = 50.0
RUNS = 3


@pytest.mark.benchmark
def test_lockstep_default_flight_speed(tmp_path):
    rates, walls, touchdowns = [], [], []
    for k in range(RUNS):
        path = tmp_path / f"s{k}.json"
        result = run(gcs("launch", "--quiet", "--summary", str(path)), tmp_path)
        assert result.returncode == 0, result.stderr
        s = json.loads(path.read_text())
        rates.append(s["sim_s_per_wall_s"])
        walls.append((s["wall_time_s"], s["flight_wall_s"]))
        touchdowns.append(s["touchdown"])
    assert all(td == touchdowns[0] for td in touchdowns)  # lockstep: the same flight every time
    start = time.perf_counter()
    result = InProcessFlight(load("default")).run()
    in_process = result.touchdown["t_s"] / (time.perf_counter() - start)
    assert result.touchdown == touchdowns[0]  # the in-process link carries what the wire carries
    print(f"\nlockstep default flight, {touchdowns[0]['t_s']} s simulated, {RUNS} launches: sim s per wall s "
          f"{', '.join(f'{r:.1f}' for r in rates)} (goal {GOAL:.0f}); wall incl. start-up / flight: "
          f"{', '.join(f'{a:.2f}/{b:.2f} s' for a, b in walls)}; in-process {in_process:.1f}")
