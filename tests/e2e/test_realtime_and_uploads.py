"""A real-time flight (short scenario, 65 s of flight) with, during it: a signed wind-table
upload that is acknowledged and used, unsigned and wrong-key uploads refused, a table the
vehicle's own validation refuses, and MAVProxy attached as a ground station."""

import json
import math
import sys
import time
import warnings

import pytest

from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, dialect, open_link, read_key
from links.mavlink.transfer import UploadError, WindTableKind, upload
from links.wind_table import WindLayer
from tests.e2e.helpers import free_port, gcs, project_processes, run, start, stop

GOOD_CSV = "altitude_m,wind_north_mps,wind_east_mps\n0,-1.0,0.5\n500,-2.0,1.0\n1500,-3.0,1.5\n"


def wait_for_status(port: int, timeout_s: float = 30.0):
    conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 1)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            msg = conn.recv_match(type="PARAFOIL_STATUS", blocking=True, timeout=0.3)
            if msg is not None and msg.wind_table_version >= 1:
                return msg
    finally:
        conn.close()
    raise AssertionError("no PARAFOIL_STATUS with the scenario's wind table")


@pytest.fixture(scope="module")
def realtime_flight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("realtime")
    assert run(gcs("keygen", str(tmp / "good.key")), tmp).returncode == 0
    assert run(gcs("keygen", str(tmp / "wrong.key")), tmp).returncode == 0
    (tmp / "good.csv").write_text(GOOD_CSV)
    port = free_port()
    launch = start(gcs("launch", "--scenario", "short", "--realtime", "--key", str(tmp / "good.key"),
                       "--ground-port", str(port), "--summary", str(tmp / "summary.json"), "--quiet"), tmp, "launch.log")
    results = {}
    try:
        wait_for_status(port)
        target = f"udpout:127.0.0.1:{port}"
        results["unsigned"] = run(gcs("upload-wind", str(tmp / "good.csv"), "--target", target, "--version", "5"), tmp)
        results["wrong_key"] = run(gcs("upload-wind", str(tmp / "good.csv"), "--target", target, "--version", "5",
                                       "--key", str(tmp / "wrong.key")), tmp)
        results["good"] = run(gcs("upload-wind", str(tmp / "good.csv"), "--target", target, "--key",
                                  str(tmp / "good.key")), tmp)
        # bypass the CLI's own check: the vehicle must refuse a NaN layer by itself
        conn = open_link(target, SYSID_GCS, 191)
        conn.setup_signing(read_key(tmp / "good.key"), sign_outgoing=True)
        try:
            upload(conn, WindTableKind(), (SYSID_VEHICLE, COMPID_FSW), 9,
                   [WindLayer(0.0, 1.0, 1.0), WindLayer(100.0, math.nan, 0.0)])
            results["onboard_invalid"] = "accepted"
        except UploadError as exc:
            results["onboard_invalid"] = str(exc)
        finally:
            conn.close()
        results["status_after"] = wait_for_status(port)
        mavproxy = start([sys.executable, "-m", "MAVProxy.mavproxy", f"--master=udpout:127.0.0.1:{port}",
                          "--non-interactive", "--daemon", "--nowait", "--state-basedir", str(tmp)], tmp, "mavproxy.log")
        time.sleep(8)
        stop(mavproxy)
        results["mavproxy"] = (tmp / "mavproxy.log").read_text()
        launch.wait(timeout=200)
    finally:
        stop(launch)
    results["launch_rc"] = launch.returncode
    results["summary"] = json.loads((tmp / "summary.json").read_text()) if (tmp / "summary.json").exists() else None
    results["launch_log"] = (tmp / "launch.log").read_text()
    return results


def check_realtime_books(summary, launch_log):
    """Zero frames over budget and no guidance slot miss; a late start (the host woke the
    process late) is counted apart and reported as a warning, not hidden and not blamed on us."""
    frames, tasks = summary["frames"], summary["tasks"]
    assert frames["over_budget"] == 0, launch_log
    assert tasks["pgui"]["slot_misses"] == 0 and tasks["pgui"]["runs"] >= frames["count"] // 10 - 1
    assert set(tasks) == {"pnav", "pmng", "pgui", "pcon"}
    assert frames["overruns"] == frames["late_start"] + frames["host_paused"]
    if frames["overruns"]:
        warnings.warn(f"host: {frames['late_start']} real-time frames started late, {frames['host_paused']} ran long "
                      f"while the machine stopped (host watch); frame max {frames['max_ms']} ms")


def test_realtime_holds_the_frame_with_zero_overruns(realtime_flight):
    r = realtime_flight
    assert r["launch_rc"] == 0, r["launch_log"]
    assert r["summary"]["frames"]["count"] >= 60 * 25
    check_realtime_books(r["summary"], r["launch_log"])
    assert project_processes() == []


@pytest.mark.slow  # a full default flight in real time takes 5.5 minutes
@pytest.mark.timeout(900)
def test_the_default_flight_in_real_time_holds_the_frame(tmp_path):
    result = run(gcs("launch", "--realtime", "--summary", str(tmp_path / "summary.json"), "--quiet"), tmp_path,
                 timeout=900)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["landed"] and summary["touchdown"]["miss_m"] < 100.0
    check_realtime_books(summary, result.stdout)
    assert project_processes() == []


def test_signed_upload_is_acknowledged_and_used(realtime_flight):
    r = realtime_flight
    assert r["launch_rc"] == 0, r["launch_log"]
    assert r["summary"]["frames"]["count"] >= 60 * 25
    assert r["good"].returncode == 0, r["good"].stderr
    assert "wind table v2 (3 layers) accepted" in r["good"].stdout
    assert r["status_after"].wind_table_version == 2
    assert r["summary"]["wind_table"] == {"version": 2, "layers": 3}


def test_unsigned_and_wrong_key_uploads_are_refused(realtime_flight):
    r = realtime_flight
    for kind in ("unsigned", "wrong_key"):
        assert r[kind].returncode == 1, r[kind].stdout
        assert "no answer from the vehicle" in r[kind].stderr
    assert "refused unsigned WIND_TABLE_COUNT" in r["unsigned"].stderr
    refused = r["summary"]["ground_refused"]
    assert refused["unsigned"] >= 1 and refused["bad_signature"] >= 1


def test_vehicle_validation_refuses_a_bad_table_and_keeps_the_active_one(realtime_flight):
    r = realtime_flight
    assert "refused by the vehicle" in r["onboard_invalid"] and "WIND_TABLE_ERROR_INVALID" in r["onboard_invalid"]
    assert "item 1" in r["onboard_invalid"]  # the ACK names the offending layer
    assert r["status_after"].wind_table_version == 2


def test_mavproxy_sees_the_flight_software_as_a_vehicle(realtime_flight):
    assert "Detected vehicle 1:1" in realtime_flight["mavproxy"], realtime_flight["mavproxy"][-2000:]
