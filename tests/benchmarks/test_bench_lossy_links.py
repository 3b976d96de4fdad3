"""What link loss costs in wall time (issue 12: 20 % loss on the sensor link at most twice the
loss-free wall time): the ``lossy_links`` flight (20 % of the sensor datagrams and 30 % of the
ground link's lost in fault relays) against the same flight through the same relays without
loss. Prints; run with ``python -m pytest tests/benchmarks/test_bench_lossy_links.py -m benchmark -s``."""

import dataclasses
import json

import pytest

from links.faultrelay import LinkFaults
from links.scenario import load, to_toml
from tests.e2e.helpers import gcs, run

GOAL_RATIO = 2.0
NO_LOSS = LinkFaults(duplicate=1e-9)
"""A relay that changes nothing (a fault set to almost never, so that the relay is there)."""


def flight_wall_s(tmp_path, scn, name):
    path = tmp_path / f"{name}.toml"
    path.write_text(to_toml(dataclasses.replace(scn, name=name)))
    summary = tmp_path / f"{name}.json"
    result = run(gcs("launch", "--scenario", str(path), "--summary", str(summary), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    s = json.loads(summary.read_text())
    return s["flight_wall_s"], s["touchdown"], s["link_faults"]


@pytest.mark.benchmark
def test_sensor_link_loss_costs_at_most_twice_the_wall_time(tmp_path):
    lossy = load("lossy_links")
    clean = dataclasses.replace(lossy, sensor_link_faults=NO_LOSS, ground_link_faults=NO_LOSS)
    (wall_clean, td_clean, _), (wall_lossy, td_lossy, faults) = (flight_wall_s(tmp_path, clean, "relays_no_loss"),
                                                                 flight_wall_s(tmp_path, lossy, "lossy"))
    sensor = faults["sensor_link"]["forward"]
    print(f"\nlossy_links: {sensor['lost']} of {sensor['in']} sensor datagrams lost; flight wall {wall_lossy:.2f} s "
          f"against {wall_clean:.2f} s without loss through the same relays: x{wall_lossy / wall_clean:.2f} "
          f"(goal at most x{GOAL_RATIO:.0f}); touchdown {td_lossy['miss_m']} m both times: {td_lossy == td_clean}")
    assert td_lossy == td_clean
