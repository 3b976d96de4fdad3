"""GPS dropouts over the HIL stack: the gps_dropout scenario's simulator sends no fix for 5 s,
twice; the navigation's position (the flight software's recording) stays within a bound of the
truth (the simulator's) through each dropout, and the flight goes on to land."""

import json

import numpy as np

from links import scenario as scenario_mod
from tests.e2e.helpers import gcs, project_processes, run

BOUND_M = 15.0
"""Largest navigation position error allowed through a 5 s dropout (m): a fix is 5 m off at most
and dead reckoning on the last velocity adds the wind's change and the turns of 5 s."""


def _positions(rrd, entity):
    from rerun.chunk import RrdReader

    times, points = [], []
    for chunk in RrdReader(rrd).stream().to_chunks():
        if str(chunk.entity_path) != entity:
            continue
        batch = chunk.to_record_batch()
        times.append(batch.column("sim_time").cast("int64").to_numpy() * 1e-9)
        points += [p[0] for p in batch.column("Points3D:positions").to_pylist()]
    t = np.concatenate(times)
    order = np.argsort(t)
    return t[order], np.array(points)[order]


def test_the_navigation_dead_reckons_through_gps_dropouts(tmp_path):
    result = run(gcs("launch", "--scenario", "gps_dropout", "--summary", str(tmp_path / "summary.json"),
                     "--rrd", str(tmp_path / "flight.rrd"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    assert project_processes() == []
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["landed"] and summary["touchdown"]["miss_m"] < 150.0
    assert summary["integrity"]["core_faults"] == 0
    t_nav, nav = _positions(tmp_path / "flight.rrd", "/fsw/nav/position")
    t_true, true = _positions(tmp_path / "flight.rrd", "/truth/position")
    for start, length in scenario_mod.load("gps_dropout").gps_dropouts:
        inside = (t_nav >= start) & (t_nav <= start + length)
        assert inside.sum() >= 20  # 5 Hz through the 5 s
        truth_n = np.interp(t_nav[inside], t_true, true[:, 0])
        truth_e = np.interp(t_nav[inside], t_true, true[:, 1])
        error = np.hypot(nav[inside, 0] - truth_n, nav[inside, 1] - truth_e)
        assert error.max() < BOUND_M, (start, error.max())
