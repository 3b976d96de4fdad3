"""The whole flight from parafoil deployment over the HIL stack (lockstep, three processes):
4000 m up and 6 km out, wind to 12 m/s with the table up to 5 m/s off. It lands within 150 m
heading within 20 deg of the approach, flies the submodes of thesis 2.1 in their order, and its
wind estimate is within 1.5 m/s of the truth's mean wind all through the loiter's second half
(read back from the real rerun recording)."""

import json

import numpy as np
import pytest
from rerun.chunk import RrdReader

from links import scenario as scenario_mod
from links.angles import angle_diff_rad
from tests.e2e.helpers import gcs, project_processes, run

SEQUENCE = ["DEPLOY", "WPACQ", "LOITER", "HOMING", "ENEMNG", "TERGUID", "FINAL", "FLARE"]


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("deployment")
    result = run(gcs("launch", "--scenario", "deployment", "--summary", str(tmp / "summary.json"),
                     "--rrd", str(tmp / "flight.rrd"), "--quiet", "--timeout", "1500"), tmp)
    assert result.returncode == 0, result.stderr
    assert project_processes() == []
    return tmp, json.loads((tmp / "summary.json").read_text())


def test_it_lands_within_150_m_on_the_approach_heading(flight):
    _, summary = flight
    td = summary["touchdown"]
    approach_deg = scenario_mod.load("deployment").landing_point.approach_heading_deg
    assert td["miss_m"] < 150.0
    assert abs(np.degrees(angle_diff_rad(np.radians(td["heading_deg"]), np.radians(approach_deg)))) < 20.0


def test_its_submodes_are_those_of_the_thesis_in_order(flight):
    _, summary = flight
    modes = [m["submode"] for m in summary["submodes"]]
    assert modes[:len(SEQUENCE)] == SEQUENCE, modes
    heights = {m["submode"]: m["height_m"] for m in summary["submodes"]}
    assert heights["TERGUID"] <= 1500.0 and heights["FINAL"] <= 400.0 and heights["FLARE"] <= 10.0


def _series(rrd, entities):
    """{entity: (sim time s, values)} of Scalars entities in a recording."""
    out = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        entity = str(chunk.entity_path)
        if entity not in entities:
            continue
        batch = chunk.to_record_batch()
        column = [c for c in batch.schema.names if c.startswith("Scalars")][0]
        t = batch.column("sim_time").cast("int64").to_numpy() * 1e-9
        v = np.array([x[0] for x in batch.column(column).to_pylist()])
        prev = out.get(entity, (np.empty(0), np.empty(0)))
        out[entity] = (np.concatenate([prev[0], t]), np.concatenate([prev[1], v]))
    return {k: (t[np.argsort(t)], v[np.argsort(t)]) for k, (t, v) in out.items()}


def test_the_wind_estimate_converges_in_the_loiter(flight):
    tmp, summary = flight
    scn = scenario_mod.load("deployment")
    modes = summary["submodes"]
    start = next(m["t_s"] for m in modes if m["submode"] == "LOITER")
    end = next(m["t_s"] for m in modes if m["submode"] == "HOMING")
    series = _series(tmp / "flight.rrd", {"/fsw/nav/wind_north_mps", "/fsw/nav/wind_east_mps", "/truth/altitude_m"})
    t, north = series["/fsw/nav/wind_north_mps"]
    _, east = series["/fsw/nav/wind_east_mps"]
    t_alt, alt = series["/truth/altitude_m"]
    second_half = (t >= 0.5 * (start + end)) & (t <= end)
    assert second_half.sum() > 100  # 5 Hz over a loiter of minutes
    h = np.interp(t[second_half], t_alt, alt)
    # the truth's mean wind at the vehicle's height (the profile; the gusts are not observable)
    true_n = np.interp(h, scn.truth_altitude_m, scn.truth_north_mps)
    true_e = np.interp(h, scn.truth_altitude_m, scn.truth_east_mps)
    error = np.hypot(north[second_half] - true_n, east[second_half] - true_e)
    assert error.max() < 1.5, (error.max(), error.mean())
