"""Fly the default scenario lockstep through `parafoil-gcs launch`: three processes, real
UDP MAVLink, the real python-can-remote hub, a real rerun recording read back."""

import json
import math
import socket
import sys
import time

import pytest
from rerun.chunk import RrdReader

from tests.e2e.helpers import free_port, gcs, project_processes, run, start, stop, wait_for_tcp

SUMMARY_KEYS = {
    "touchdown": {"north_m", "east_m", "miss_m", "heading_deg", "ground_speed_mps", "sink_mps", "t_s"},
    "frames": {"count", "overruns", "p50_ms", "p99_ms", "max_ms"},
    "wind_table": {"version", "layers"},
}


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lockstep")
    result = run(gcs("launch", "--summary", str(tmp / "summary.json"), "--rrd", str(tmp / "flight.rrd"),
                     "--plot", str(tmp / "flight.png"), "--tlog", str(tmp / "flight.tlog"), "--quiet"), tmp)
    return tmp, result


def test_default_flight_lands_within_100_m(flight):
    tmp, result = flight
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp / "summary.json").read_text())
    for section, keys in SUMMARY_KEYS.items():
        assert keys <= set(summary[section]), section
    td = summary["touchdown"]
    assert td["miss_m"] == pytest.approx(math.hypot(td["north_m"], td["east_m"]), abs=0.01)
    assert td["miss_m"] < 100.0
    assert summary["frames"]["count"] > 25 * 200  # a 1500 m descent takes minutes of simulated time
    assert summary["wind_table"] == {"version": 1, "layers": 2}
    assert summary["can"]["bad_crc"] == 0
    assert project_processes() == []
    png = (tmp / "flight.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 20_000  # the ground track and altitude plot


def test_recording_holds_truth_and_fsw_on_sim_time(flight):
    tmp, result = flight
    assert result.returncode == 0, result.stderr
    reader = RrdReader(tmp / "flight.rrd")
    summary = json.loads((tmp / "summary.json").read_text())
    assert summary["recording_id"] in {str(entry.recording_id) for entry in reader.recordings()}
    schema = reader.store().schema()
    entities = {col.entity_path for col in schema.component_columns()}
    timelines = {col.name for col in schema.index_columns()}
    assert any(e.startswith("/truth/") for e in entities), entities
    assert any(e.startswith("/fsw/") for e in entities), entities
    assert "sim_time" in timelines
    assert [b.application_id for b in reader.blueprints()] == ["parafoil_stack"]  # the default blueprint


def test_pymavlinks_mavlogdump_reads_the_tlog_of_the_flight(flight):
    """``launch --tlog``: both directions of the ground link. The stock mavlogdump.py reads the
    common messages; with the dialect (links.mavlink.logdump) the project's, up to the last
    status, which counts every frame of the flight."""
    tmp, result = flight
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp / "summary.json").read_text())
    stock = run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "HEARTBEAT,GLOBAL_POSITION_INT,"
                 "MISSION_ITEM_INT", str(tmp / "flight.tlog")], tmp)
    assert stock.returncode == 0, stock.stderr
    kinds = [line.split()[2] for line in stock.stdout.splitlines()]
    assert kinds.count("MISSION_ITEM_INT") == 1  # the landing point, sent
    assert kinds.count("GLOBAL_POSITION_INT") > 1000 and "HEARTBEAT" in kinds  # received
    ours = run([sys.executable, "-m", "links.mavlink.logdump", "--types", "PARAFOIL_STATUS", str(tmp / "flight.tlog")],
               tmp)
    assert ours.returncode == 0, ours.stderr
    assert f"frame_count : {summary['frames']['count']}," in ours.stdout.splitlines()[-1]


def test_the_in_process_flight_is_the_launched_flight(flight):
    """The campaign's in-process link carries what the wire carries: same samples (MAVLink
    bytes), same lines (CAN codec), same executive; so the same touchdown, bit for bit."""
    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    tmp, result = flight
    assert result.returncode == 0, result.stderr
    launched = json.loads((tmp / "summary.json").read_text())
    in_process = InProcessFlight(load("default")).run()
    assert in_process.touchdown == launched["touchdown"]
    assert in_process.frames == launched["frames"]["count"]


@pytest.mark.slow  # 21 s; in the default run, the launched default flight is its in-process flight, bit for bit
def test_a_turbulent_flight_replays_bit_for_bit_from_its_seed(tmp_path):
    """The launched windy flight of seed 11 (gusts, sensor noise) flown again from its seed, in
    process: the same touchdown, bit for bit; another seed, another flight."""
    import dataclasses

    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    summary = tmp_path / "summary.json"
    result = run(gcs("launch", "--scenario", "windy", "--seed", "11", "--summary", str(summary), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    launched = json.loads(summary.read_text())["touchdown"]
    windy = load("windy")
    assert launched == InProcessFlight(dataclasses.replace(windy, seed=11)).run().touchdown
    assert launched != InProcessFlight(dataclasses.replace(windy, seed=12)).run().touchdown
    assert launched["miss_m"] < 150.0  # light turbulence, 1 m/s wind-knowledge error


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a streamed file has no footer by design
def test_streaming_to_a_rerun_server_on_loopback(tmp_path):
    port = free_port(socket.SOCK_STREAM)
    server = start([sys.executable, "-m", "rerun", "--save", str(tmp_path / "stream.rrd"), "--bind", "127.0.0.1",
                    "--port", str(port)], tmp_path, "rerun.log")
    try:
        wait_for_tcp(port, 20.0, server, "the rerun server")
        result = run(gcs("launch", "--scenario", "short", "--quiet", "--rerun-connect",
                         f"rerun+http://127.0.0.1:{port}/proxy"), tmp_path)
        time.sleep(1.0)
    finally:
        stop(server)
    assert result.returncode == 0, result.stderr
    store = RrdReader(tmp_path / "stream.rrd").stream().collect()
    entities = {col.entity_path for col in store.schema().component_columns()}
    assert any(e.startswith("/truth/") for e in entities) and any(e.startswith("/fsw/") for e in entities)
