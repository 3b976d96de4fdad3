"""Restart without loss (issue 12, item 2), over the real links against a flight software
started by hand with ``--state-dir``: killed with SIGKILL and started again, it comes back with
the wind table, landing point and fence it had accepted, and a signed upload captured before
the kill, replayed byte for byte after it, is refused as stale."""

import json
import signal
import time

from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, open_link, read_key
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
