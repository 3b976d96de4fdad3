"""A standard ground station operates the vehicle (issue 13), over the real links with the real
MAVProxy, signed from a passphrase (``signing key PASSPHRASE`` against a vehicle keyed with
``parafoil-gcs keygen --passphrase``): a QGC WPL mission with home at item 0 and the NAV_LAND at
item 1 loads and reads back (``wp list``), a fence of exclusion polygons loads and reads back
(``fence list``), ``param show`` lists every parameter, ``param set`` of a valid value changes
the running configuration (the failure-injection switch: an injection is then taken and shows
in PARAFOIL_STATUS) and of an invalid one is refused with the reason. Unsigned and wrong-key
PARAM_SET, mission and fence uploads change nothing. Then the simulator flies the no_fly_zone
scenario against what MAVProxy uploaded: the flight is the launched one, bit for bit, so the
zone MAVProxy loaded is the zone the plan avoided (tests/e2e/test_fence.py checks that flight's
plans and track against it)."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flightsw.config import GncConfig
from flightsw.parameters import PARAMS
from links import scenario as scenario_mod
from links.can.bus import hub_channel
from links.fence import fence_items, uplinked
from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, dialect, open_link, passphrase_key
from tests.e2e.helpers import ENV, free_ports, gcs, project_processes, run, start, start_hub, stop
from tests.e2e.test_signing_attacks import status

PASSPHRASE = "parafoil-bench-7"  # one word: MAVProxy's `signing key` takes the first
SCENARIO = "no_fly_zone"


def wpl_degrees(e7: int) -> str:
    """A degE7 value as a WPL file's degrees that MAVProxy turns back into the same degE7 (it
    truncates ``x * 1e7``)."""
    return f"{(e7 + 0.5) / 1e7:.8f}"


def mission_file(path: Path, scn) -> None:
    lp = scn.landing_point
    lat, lon = wpl_degrees(round(lp.lat_deg * 1e7)), wpl_degrees(round(lp.lon_deg * 1e7))
    path.write_text("QGC WPL 110\n"
                    f"0\t1\t0\t16\t0\t0\t0\t0\t{lat}\t{lon}\t{lp.alt_m:.2f}\t1\n"  # home, AMSL
                    f"1\t0\t3\t21\t0\t0\t0\t{lp.approach_heading_deg:.1f}\t{lat}\t{lon}\t0.0\t1\n")  # above home


def fence_file(path: Path, scn) -> None:
    lines = ["QGC WPL 110"]
    for k, item in enumerate(fence_items(uplinked(scn.fence))):
        lines.append(f"{k}\t0\t0\t{item.command}\t{item.vertex_count:g}\t0\t0\t0\t{wpl_degrees(item.lat_e7)}\t"
                     f"{wpl_degrees(item.lon_e7)}\t0\t1")
    path.write_text("\n".join(lines) + "\n")


class MavProxy:
    """MAVProxy driven through its prompt (stdin), its output in a log read back by pattern."""

    def __init__(self, tmp: Path, ground_port: int) -> None:
        self.log_path = tmp / "mavproxy.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "MAVProxy.mavproxy", f"--master=udpout:127.0.0.1:{ground_port}", "--nowait",
             "--state-basedir", str(tmp)], cwd=tmp, stdin=subprocess.PIPE, stdout=self.log, stderr=subprocess.STDOUT,
            env=ENV, text=True, start_new_session=True)
        self.seen = 0

    def cmd(self, line: str) -> None:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = 20.0) -> str:
        """The log from the last match on, up to and including the next line matching ``pattern``."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            text = self.log_path.read_text()
            match = re.compile(pattern, re.M).search(text, self.seen)
            if match:
                chunk, self.seen = text[self.seen:match.end()], match.end()
                return chunk
            time.sleep(0.1)
        raise AssertionError(f"MAVProxy never printed {pattern!r}; its log:\n{self.log_path.read_text()[-3000:]}")

    def until(self, line: str, pattern: str, timeout_s: float = 15.0) -> str:
        """Send ``line`` every second until the log shows ``pattern`` (a value MAVProxy caches
        only once the vehicle's answer is in)."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.cmd(line)
            try:
                return self.expect(pattern, 1.0)
            except AssertionError:
                if time.monotonic() > deadline:
                    raise

    def stop(self) -> None:
        stop(self.proc)
        self.log.close()


def param_value(port: int, key: bytes, param_id: str) -> float:
    conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 193)
    conn.setup_signing(key, sign_outgoing=True)
    try:
        for _ in range(20):
            conn.mav.param_request_read_send(SYSID_VEHICLE, COMPID_FSW, param_id.encode(), -1)
            msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if msg is not None and msg.param_id == param_id:
                return msg.param_value
    finally:
        conn.close()
    raise AssertionError(f"no PARAM_VALUE {param_id}")


def hostile_uploads(port: int, key: bytes | None) -> None:
    """PARAM_SET, a mission and a fence list from a ground that signs with ``key`` (None: unsigned)."""
    conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 194)
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True)
    for _ in range(3):
        conn.mav.param_set_send(SYSID_VEHICLE, COMPID_FSW, b"H_FINAL_M", 999.0, dialect.MAV_PARAM_TYPE_REAL32)
        conn.mav.mission_count_send(SYSID_VEHICLE, COMPID_FSW, 1, dialect.MAV_MISSION_TYPE_MISSION)
        conn.mav.mission_item_int_send(SYSID_VEHICLE, COMPID_FSW, 0, dialect.MAV_FRAME_GLOBAL_INT,
                                       dialect.MAV_CMD_NAV_LAND, 0, 1, 0, 0, 0, 45.0, 436100000, 13700000, 150.0,
                                       dialect.MAV_MISSION_TYPE_MISSION)
        conn.mav.mission_clear_all_send(SYSID_VEHICLE, COMPID_FSW, dialect.MAV_MISSION_TYPE_FENCE)
        time.sleep(0.2)
    conn.close()


@pytest.mark.timeout(600)
def test_mavproxy_operates_a_vehicle_signed_from_a_passphrase(tmp_path):
    from simulator.campaign.inprocess import InProcessFlight

    scn = scenario_mod.load(SCENARIO)
    mission_file(tmp_path / "mission.txt", scn)
    fence_file(tmp_path / "fence.txt", scn)
    with open(tmp_path / "wind.csv", "w", newline="") as f:
        rows = csv.writer(f)
        rows.writerow(["altitude_m", "wind_north_mps", "wind_east_mps"])
        rows.writerows([layer.altitude_m, layer.wind_north_mps, layer.wind_east_mps] for layer in scn.wind_table)
    key_path = tmp_path / "bench.key"
    assert run(gcs("keygen", str(key_path), "--passphrase", PASSPHRASE), tmp_path).returncode == 0
    key = passphrase_key(PASSPHRASE)
    hub, hub_port = start_hub(tmp_path)
    ground, sensors = free_ports(2)
    fsw = start([sys.executable, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{sensors}", "--ground",
                 f"udpin:127.0.0.1:{ground}", "--key", str(key_path), "--state-dir", str(tmp_path / "state"),
                 "--can-channel", hub_channel(hub_port)], tmp_path, "fsw.log")
    mavproxy = sim = None
    try:
        status(ground, 20.0)
        mavproxy = MavProxy(tmp_path, ground)
        mavproxy.expect("Detected vehicle 1:1")
        mavproxy.cmd(f"signing key {PASSPHRASE}")
        mavproxy.expect("Setup signing key")
        mavproxy.cmd("wp load mission.txt")
        loaded = mavproxy.expect("Got MISSION_ACK: TYPE_MISSION: ACCEPTED")
        mavproxy.cmd("wp list")
        listed = mavproxy.expect("Saved 2 waypoints")
        mavproxy.cmd("fence load fence.txt")
        mavproxy.expect("AP: fence set, 1 no-fly zones")
        mavproxy.cmd("fence list")
        fenced = mavproxy.expect(r"Saved \d+ fence items")
        mavproxy.cmd("param fetch")
        mavproxy.expect(f"Received {len(PARAMS)} parameters", 60.0)
        mavproxy.cmd("param show *")
        shown = mavproxy.expect(max(p.param_id for p in PARAMS))  # MAVProxy lists them by name
        mavproxy.cmd("param set FAILURE_INJECT 1")
        mavproxy.until("param show FAILURE_INJECT", r"FAILURE_INJECT\s+1\.0")
        injected = run(gcs("inject-failure", "--target", f"udpout:127.0.0.1:{ground}", "--key", str(key_path),
                           "--unit", "gps", "--type", "off"), tmp_path)
        after_set = status(ground)
        cleared = run(gcs("inject-failure", "--target", f"udpout:127.0.0.1:{ground}", "--key", str(key_path),
                          "--unit", "gps", "--type", "ok"), tmp_path)
        mavproxy.cmd("param set H_FINAL_M -3")
        refused = mavproxy.expect(r"refused H_FINAL_M: must be positive, got -3\.0")
        hostile_uploads(ground, None)
        hostile_uploads(ground, bytes(range(32)))
        h_final_after = param_value(ground, key, "H_FINAL_M")
        mavproxy.cmd("wp list")
        relisted = mavproxy.expect("Saved 2 waypoints")
        mavproxy.cmd("long REQUEST_MESSAGE 148")  # (MAVProxy does not print these ACKs: its tlog is read below)
        mavproxy.cmd("long REQUEST_MESSAGE 435 0")  # every submode's AVAILABLE_MODES
        mavproxy.cmd("long SET_MESSAGE_INTERVAL 30 40000")  # ATTITUDE at the frame rate
        mavproxy.expect("Got COMMAND_ACK: SET_MESSAGE_INTERVAL: ACCEPTED")
        mavproxy.cmd("long SET_MESSAGE_INTERVAL 52100 40000")  # PARAFOIL_STATUS: fixed
        mavproxy.expect("Got COMMAND_ACK: SET_MESSAGE_INTERVAL: DENIED")
        wind = run(gcs("upload-wind", str(tmp_path / "wind.csv"), "--target", f"udpout:127.0.0.1:{ground}", "--key",
                       str(key_path), "--version", str(scn.wind_table_version)), tmp_path)
        sim = start([sys.executable, "-m", "simulator.app", "--scenario", SCENARIO, "--sensors",
                     f"udpout:127.0.0.1:{sensors}", "--can-channel", hub_channel(hub_port)], tmp_path, "sim.log")
        sim.wait(timeout=300)
    finally:
        for proc in (sim, fsw, hub):
            if proc is not None:
                stop(proc)
        if mavproxy is not None:
            mavproxy.stop()
    assert "AP: mission items ignored: 0 home" in loaded, loaded
    assert re.search(r"^16 0 ", listed, re.M) and re.search(r"^21 3 .* p4=0\.0", listed, re.M), listed
    assert len(re.findall(r"^5002 ", fenced, re.M)) == len(scn.no_fly_zones_ne_m[0]), fenced
    assert all(p.param_id in shown for p in PARAMS), shown
    assert injected.returncode == 0 and after_set.injected_failures == 1 << dialect.FAILURE_UNIT_SENSOR_GPS, \
        injected.stderr
    assert cleared.returncode == 0
    assert "AP: refused H_FINAL_M: must be positive, got -3.0" in refused
    assert h_final_after == GncConfig.from_mapping(dict(scn.gnc)).h_final_m  # nothing hostile took
    assert re.search(r"^21 3 .* p4=0\.0", relisted, re.M), relisted  # the mission is still MAVProxy's
    assert wind.returncode == 0, wind.stderr
    said = (tmp_path / "sim.log").read_text()
    touchdown = [line for line in said.splitlines() if line.startswith("[sim] touchdown ")]
    assert len(touchdown) == 1, said[-2000:]
    assert json.loads(touchdown[0].removeprefix("[sim] touchdown ")) == InProcessFlight(scn).run().touchdown
    assert project_processes() == []
    check_mavproxys_tlog(tmp_path / "mav.tlog")


def check_mavproxys_tlog(path: Path) -> None:
    """What MAVProxy received, from its own .tlog: the version with its capabilities, every
    submode by name, the current mode, SYS_STATUS with the sensors healthy in flight, and
    ATTITUDE at the 40 ms interval set (in the flight's time: lockstep runs faster)."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(path), dialect="parafoil")
    messages = []
    while (msg := log.recv_match()) is not None:
        if msg.get_srcSystem() == SYSID_VEHICLE:
            messages.append(msg)
    kinds = {m.get_type() for m in messages}
    assert {"SYS_STATUS", "CURRENT_MODE", "AUTOPILOT_VERSION", "AVAILABLE_MODES"} <= kinds, kinds
    version = next(m for m in messages if m.get_type() == "AUTOPILOT_VERSION")
    assert version.capabilities & dialect.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert version.capabilities & dialect.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    modes = {m.mode_name for m in messages if m.get_type() == "AVAILABLE_MODES"}
    assert {"TERGUID", "FLARE", "LANDED"} <= modes and len(modes) == len(dialect.enums["PARAFOIL_SUBMODE"]) - 1
    current = {m.custom_mode for m in messages if m.get_type() == "CURRENT_MODE"}
    assert {dialect.PARAFOIL_SUBMODE_STANDBY, dialect.PARAFOIL_SUBMODE_TERGUID} <= current
    in_flight = [m for m in messages if m.get_type() == "SYS_STATUS" and m.load > 0]
    gps = dialect.MAV_SYS_STATUS_SENSOR_GPS
    assert in_flight and all(m.onboard_control_sensors_present & gps for m in in_flight)
    assert sum(bool(m.onboard_control_sensors_health & gps) for m in in_flight) > len(in_flight) // 2
    attitude_ms = [m.time_boot_ms for m in messages if m.get_type() == "ATTITUDE"]
    steps = [b - a for a, b in zip(attitude_ms, attitude_ms[1:])]
    assert len(steps) > 1000 and sorted(steps)[len(steps) // 2] == 40, sorted(set(steps))[:10]
