"""A real-time flight (short scenario, 65 s of flight) with, during it: a signed wind-table
upload that is acknowledged and used (the guidance's wind, in PARAFOIL_WIND, moves to the
uploaded table's), unsigned and wrong-key uploads refused, a table the vehicle's own validation
refuses, and MAVProxy attached as a ground station."""

import json
import math
import sys
import threading
import time
import warnings

import pytest

from flightsw.config import GncConfig
from flightsw.guidance.interface import bias_correlation_m
from flightsw.guidance.wind_frame import descent_drift_ne_m
from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, dialect, open_link, read_key
from links.mavlink.transfer import UploadError, WindTableKind, upload
from links.scenario import load
from links.wind_table import WindLayer, WindTable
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


class WindListener(threading.Thread):
    """A ground peer that keeps the vehicle's telemetry coming (heartbeats) and keeps every
    PARAFOIL_WIND it receives."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 2)
        self.samples: list = []
        self.done = threading.Event()

    def run(self) -> None:
        last_heartbeat = -math.inf
        try:
            while not self.done.is_set():
                if time.monotonic() - last_heartbeat > 0.5:
                    self.conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                    last_heartbeat = time.monotonic()
                msg = self.conn.recv_match(type="PARAFOIL_WIND", blocking=True, timeout=0.2)
                if msg is not None:
                    self.samples.append(msg)
        finally:
            self.conn.close()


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
    listener = WindListener(port)
    try:
        wait_for_status(port)
        listener.start()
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
        time.sleep(15)  # the guidance flies on with the new table: its wind in PARAFOIL_WIND
        listener.done.set()
        listener.join(timeout=5)
        results["wind"] = listener.samples
        mavproxy = start([sys.executable, "-m", "MAVProxy.mavproxy", f"--master=udpout:127.0.0.1:{port}",
                          "--non-interactive", "--daemon", "--nowait", "--state-basedir", str(tmp)], tmp, "mavproxy.log")
        time.sleep(8)
        stop(mavproxy)
        results["mavproxy"] = (tmp / "mavproxy.log").read_text()
        launch.wait(timeout=200)
    finally:
        listener.done.set()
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
    assert set(tasks) == {"pnav", "pmng", "pgui", "pcon", "lines", "tlm", "integ", "hbeat", "rerun"}
    count = frames["count"]   # the I/O tasks at their table rates (every frame, 5 Hz, 1 Hz)
    assert tasks["lines"]["runs"] == count and abs(tasks["tlm"]["runs"] - count / 5) <= 1
    assert abs(tasks["integ"]["runs"] - count / 25) <= 1 and tasks["hbeat"]["runs"] <= count / 25 + 1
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
    # used: what the guidance is given and what it computes from it, as the vehicle reports them
    wind = [m for m in r["wind"] if math.isfinite(m.height_agl_m) and m.height_agl_m > 20.0]
    before, after = [m for m in wind if m.wind_table_version == 1], [m for m in wind if m.wind_table_version == 2]
    assert before and after and max(m.time_usec for m in before) < min(m.time_usec for m in after), \
        [m.wind_table_version for m in r["wind"]]
    scn = load("short")
    tables = {1: WindTable(1, scn.wind_table),
              2: WindTable(2, tuple(WindLayer(*map(float, line.split(","))) for line in GOOD_CSV.splitlines()[1:]))}
    config = GncConfig.from_mapping(dict(scn.gnc))
    sink, lp_alt, correlation_m = config.sink_mps, scn.landing_point.alt_m, bias_correlation_m(config)

    def expected_drift(m, version):
        """The drift over the descent from the reported height with table ``version`` and its
        knowledge error there (the reported estimate minus that table), computed on the ground."""
        table_wind = tables[version].wind_ne_mps(m.height_agl_m)
        bias = (m.estimate_wind_north_mps - table_wind[0], m.estimate_wind_east_mps - table_wind[1])
        return descent_drift_ne_m(tables[version], m.height_agl_m, sink, lp_alt, bias, correlation_m)

    # the table's wind at the vehicle's height is the active table's: calm before, the upload's after
    for m in wind:
        table_wind = tables[m.wind_table_version].wind_ne_mps(m.height_agl_m)
        assert (m.table_wind_north_mps, m.table_wind_east_mps) == pytest.approx(table_wind, abs=1e-4), m
    assert all(abs(m.table_wind_north_mps) > 0.9 for m in after)
    # the guidance's drift follows the table in force (from a cycle, 0.4-0.8 s, after the upload on).
    # A reported drift is the last cycle's: computed from the height and wind estimate of a frame
    # up to two cycles back (more under load: a slot miss keeps the output in force), so it is
    # compared with the drift the ground computes from the samples of the last 2 s before it
    settled = [m for m in after if m.time_usec > min(n.time_usec for n in after) + 1.5e6]
    assert len(settled) >= 10
    for version, samples in ((1, [m for m in before if m.time_usec > min(n.time_usec for n in before) + 1.5e6]),
                             (2, settled)):
        for m in samples:
            inputs = [n for n in wind if n.wind_table_version == version and 0 <= m.time_usec - n.time_usec <= 2e6]
            got = (m.drift_north_m, m.drift_east_m)
            error, want = min((math.dist(got, w), w) for w in map(lambda n: expected_drift(n, version), inputs))
            assert error < 1.5 + 0.03 * math.hypot(*want), (version, m, want)
    first = settled[0]  # the old table would have the guidance aim tens of metres elsewhere
    assert math.dist((first.drift_north_m, first.drift_east_m), expected_drift(first, 1)) > 10.0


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
