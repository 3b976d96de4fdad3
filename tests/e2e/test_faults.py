"""Processes and links that fail and come back (issue 12, items 1-3), over the real links: a
flight software started by hand with ``--state-dir``, killed with SIGKILL and started again,
comes back with the wind table, landing point and fence it had accepted and refuses the replay
of an upload captured before the kill; launched flights survive the flight software, the CAN
hub or the simulator killed mid-flight and lossy links; an upload cut in half leaves the old table in force."""

import json
import signal
import time

import pytest

from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, dialect, open_link, read_key
from links.mavlink.transfer import UploadError, WindTableKind, upload
from links.wind_table import WindLayer
from tests.e2e.helpers import gcs, project_processes, run, start, start_fsw_by_hand, stop
from tests.e2e.test_fence import FENCE_CSV
from tests.e2e.test_signing_attacks import status


def test_a_killed_flight_software_comes_back_with_its_uploads_and_refuses_their_replay(tmp_path):
    hub, fsw, ground, key_path = start_fsw_by_hand(tmp_path, "--state-dir", str(tmp_path / "state"))
    target, key = ["--target", f"udpout:127.0.0.1:{ground}"], ["--key", str(key_path)]
    (tmp_path / "fence.csv").write_text(FENCE_CSV)
    again = None
    try:
        status(ground, 20.0)
        uploads = [run(gcs("upload-landing", *target, *key, "--lat", "43.6", "--lon", "1.37", "--alt", "150",
                           "--approach", "90"), tmp_path),
                   run(gcs("upload-fence", str(tmp_path / "fence.csv"), *target, *key), tmp_path)]
        capture = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        capture.setup_signing(read_key(key_path), sign_outgoing=True, link_id=33)
        sent = []
        write = capture.write
        capture.write = lambda buf: (sent.append(bytes(buf)), write(buf))[1]
        upload(capture, WindTableKind(), (SYSID_VEHICLE, COMPID_FSW), 4, [WindLayer(0.0, 2.0, 1.0)])
        capture.close()
        before = status(ground)
        fsw.send_signal(signal.SIGKILL)
        fsw.wait(timeout=10)
        again = start(fsw.args, tmp_path, "fsw2.log")
        restored = status(ground, 20.0)
        replay = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        for buf in sent:
            replay.write(buf)
        replay.close()
        time.sleep(0.5)
        after_replay = status(ground)
        conn = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        conn.setup_signing(read_key(key_path), sign_outgoing=True, link_id=34)
        try:
            upload(conn, WindTableKind(), (SYSID_VEHICLE, COMPID_FSW), 5, [WindLayer(0.0, 3.0, 1.0)])
            fresh = "accepted"
        except UploadError as exc:
            fresh = str(exc)
        conn.close()
        last = status(ground)
    finally:
        stop(fsw)
        if again is not None:
            stop(again)
        stop(hub)
    assert all(u.returncode == 0 for u in uploads), [u.stderr for u in uploads]
    assert (before.wind_table_version, before.landing_point_set) == (4, 1)
    assert (restored.wind_table_version, restored.wind_table_layers, restored.landing_point_set) == (4, 1, 1)
    assert "restored wind v4, landing point set, 1 zones" in (tmp_path / "fsw2.log").read_text()
    assert after_replay.gnd_stale_refused >= len(sent) - 1 and after_replay.wind_table_version == 4
    assert fresh == "accepted" and last.wind_table_version == 5


def test_the_windy_flight_survives_a_flight_software_killed_at_1000_m(tmp_path):
    """``[faults] kill_fsw_below_m = 1000``: the launcher kills the fsw with SIGKILL, its
    supervisor starts it again, the store brings back the table and the landing point, and the
    flight resumes in TERGUID and lands within the 150 m requirement."""
    result = run(gcs("launch", "--scenario", "fsw_restart", "--summary", str(tmp_path / "s.json"), "--keep-logs",
                     str(tmp_path / "logs"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    log = (tmp_path / "logs" / "fsw.log").read_text()
    assert 900.0 < summary["killed_at_m"]["fsw"] <= 1000.0
    assert [(r["process"], r["code"]) for r in summary["restarts"]] == [("fsw", -signal.SIGKILL)]
    assert "restored wind v1, landing point set, 0 zones, flight resumed from TERGUID" in log
    assert summary["wind_table"]["version"] == 1 and summary["touchdown"]["miss_m"] < 150.0, summary["touchdown"]
    assert project_processes() == []


@pytest.mark.slow  # 18 s; in the default run, the fsw killed and restarted reconnects to the hub (the two tests above)
def test_a_can_hub_killed_at_900_m_is_restarted_and_both_ends_reconnect(tmp_path):
    """``[faults] kill_hub_below_m = 900``: the fsw and the simulator lose the bus, keep running,
    and reconnect once the supervisor has started the hub again; the lockstep barrier holds the
    simulator until the frame's command comes, so the flight is the in-process one, bit for bit."""
    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    result = run(gcs("launch", "--scenario", "hub_restart", "--summary", str(tmp_path / "s.json"), "--keep-logs",
                     str(tmp_path / "logs"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert 800.0 < summary["killed_at_m"]["hub"] <= 900.0
    assert [(r["process"], r["code"]) for r in summary["restarts"]] == [("hub", -signal.SIGKILL)]
    for name in ("fsw", "sim"):
        log = (tmp_path / "logs" / f"{name}.log").read_text()
        assert log.count("CAN bus lost") == 1 and log.count("CAN bus back after") == 1, log[-2000:]
    assert summary["touchdown"] == InProcessFlight(load("hub_restart")).run().touchdown
    assert project_processes() == []


@pytest.mark.slow  # 24 s; in the default run, a resumed world flies on bit for bit (tests/simulator/test_checkpoint.py)
def test_a_simulator_killed_at_900_m_goes_on_from_its_checkpoint_and_lands_as_without_the_kill(tmp_path):
    """``[faults] kill_sim_below_m = 900``: the supervisor starts the simulator again, it
    resumes from the checkpoint of the frame it was about to send, the flight software answers
    that frame again, and the lockstep flight is the one without the kill, bit for bit. The
    restarted simulator records into a part of its own: the merged recording holds the truth
    before the kill and after it (a SIGKILL loses what rerun had not yet written, about 2 s)."""
    import numpy as np
    from rerun.chunk import RrdReader

    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    result = run(gcs("launch", "--scenario", "sim_restart", "--summary", str(tmp_path / "s.json"), "--keep-logs",
                     str(tmp_path / "logs"), "--rrd", str(tmp_path / "flight.rrd"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert 800.0 < summary["killed_at_m"]["sim"] <= 900.0
    assert [(r["process"], r["code"]) for r in summary["restarts"]] == [("sim", -signal.SIGKILL)]
    log = (tmp_path / "logs" / "sim.log").read_text()
    assert log.count("resumed from") == 1 and log.count("touchdown {") == 1, log[-2000:]
    assert summary["touchdown"] == InProcessFlight(load("sim_restart")).run().touchdown
    truth_t_s = np.sort([t.total_seconds() for chunk in RrdReader(tmp_path / "flight.rrd").stream()
                         if chunk.entity_path == "/truth/altitude_m" and not chunk.is_static
                         for t in chunk.to_record_batch().column("sim_time").to_pylist()])
    killed_t_s = float(log.split("(t=")[1].split(" s")[0])
    assert truth_t_s[0] < killed_t_s - 10.0 and truth_t_s[-1] > killed_t_s + 10.0
    assert np.max(np.diff(truth_t_s)) < 5.0
    assert project_processes() == []


@pytest.mark.slow  # 33 s; in the default run, the relays' loss (tests/links/test_faultrelay.py), the re-requested
#                   upload item and the cut upload (test_an_upload_cut_in_half_leaves_the_old_table_active)
def test_the_windy_flight_through_lossy_links_uploads_and_lands_as_without_loss(tmp_path):
    """``lossy_links``: 20 % of the sensor datagrams and 30 % of the ground link's, both ways,
    lost in fault relays. The uploads complete (a lost ACK is answered again), and the lockstep
    barrier makes the flight the in-process one, bit for bit; the loss costs wall time only
    (measured by tests/benchmarks/test_bench_lossy_links.py)."""
    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    result = run(gcs("launch", "--scenario", "lossy_links", "--summary", str(tmp_path / "s.json"), "--quiet"),
                 tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    faults = summary["link_faults"]
    assert faults["sensor_link"]["forward"]["lost"] > 0.15 * faults["sensor_link"]["forward"]["in"]
    assert min(faults["ground_link"][way]["lost"] for way in ("forward", "back")) > 0
    assert summary["wind_table"]["version"] == 1 and summary["uploads_ms"]["landing_point"] > 0
    assert summary["touchdown"] == InProcessFlight(load("lossy_links")).run().touchdown
    assert summary["touchdown"]["miss_m"] < 150.0


def test_an_upload_cut_in_half_leaves_the_old_table_active(tmp_path):
    """A signed wind-table upload that stops after half its layers: the vehicle re-requests the
    missing item, gives up (WIND_TABLE_ERROR_TIMEOUT), and the table in force stays whole."""
    hub, fsw, ground, key_path = start_fsw_by_hand(tmp_path)
    kind, target = WindTableKind(), (SYSID_VEHICLE, COMPID_FSW)
    layers = [WindLayer(100.0 * k, 1.0 + k, 0.5) for k in range(4)]
    try:
        status(ground, 20.0)
        conn = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        conn.setup_signing(read_key(key_path), sign_outgoing=True, link_id=40)
        upload(conn, kind, target, 2, layers)
        kind.send_count(conn, target, 3, len(layers))
        answered, acks, deadline = set(), [], time.monotonic() + 8.0
        while time.monotonic() < deadline and not acks:
            msg = conn.recv_match(type=["WIND_TABLE_REQUEST", "WIND_TABLE_ACK"], blocking=True, timeout=0.2)
            if msg is None:
                continue
            if msg.get_type() == "WIND_TABLE_ACK":
                acks.append(msg)
            elif msg.seq < len(layers) // 2:
                kind.send_item(conn, target, 3, msg.seq, layers[msg.seq])
                answered.add(msg.seq)
        conn.close()
        after = status(ground)
    finally:
        stop(fsw)
        stop(hub)
    assert answered == {0, 1}
    assert [(a.version, a.result) for a in acks] == [(3, dialect.WIND_TABLE_ERROR_TIMEOUT)]
    assert (after.wind_table_version, after.wind_table_layers) == (2, 4)
    assert "wind v3 refused: no item 2" in (tmp_path / "fsw.log").read_text()


@pytest.mark.slow  # a launched flight of 25-45 s on this host; beyond the must-holds
def test_degraded_line_commands_are_refused_and_re_sent(tmp_path):
    """``[faults.can]``: 10 % of the line-command frames lost, 5 % doubled, 5 % held back (stale
    counters), 5 % with a bit flipped. The simulator's receiver refuses the bad ones (counted in
    the summary), the lockstep re-send brings the command again, and the flight is the
    in-process one, bit for bit."""
    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    result = run(gcs("launch", "--scenario", "can_faults", "--summary", str(tmp_path / "s.json"), "--quiet"),
                 tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["can"]["bad_crc"] > 0 and summary["can"]["stale"] > 0
    assert summary["touchdown"] == InProcessFlight(load("can_faults")).run().touchdown


@pytest.mark.slow  # a 65 s real-time flight
def test_a_stopped_flight_software_catches_up_in_real_time(tmp_path):
    """``[faults] fsw_stalls``: the launcher stops the fsw (SIGSTOP) for 0.3 s and for 2 s of a
    real-time flight. Its frames start late (counted as late starts), the simulator puts the
    winches to neutral through the 2 s stall, and the flight goes on to its end."""
    import dataclasses

    from links.scenario import load, to_toml

    scn = dataclasses.replace(load("short"), name="short_stalls", fsw_stalls=((20.0, 0.3), (40.0, 2.0)))
    (tmp_path / "short_stalls.toml").write_text(to_toml(scn))
    result = run(gcs("launch", "--scenario", str(tmp_path / "short_stalls.toml"), "--realtime", "--summary",
                     str(tmp_path / "s.json"), "--keep-logs", str(tmp_path / "logs"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    frames = summary["frames"]
    assert [s["duration_s"] for s in summary["stalls"]] == [0.3, 2.0]
    assert frames["late_start"] > 0
    assert summary["sim_time_s"] >= scn.realtime_duration_s - 1.0
    sim_log = (tmp_path / "logs" / "sim.log").read_text()
    neutral = [line for line in sim_log.splitlines() if "winches to neutral" in line]
    assert any(f"t={40.0 + k / 100:.2f} s" in line for line in neutral for k in range(0, 100)), neutral
