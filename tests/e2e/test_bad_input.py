"""Bad input to the command-line tools, as a user would give it: one test per case found by
trying the CLIs. Each runs the tool in a subprocess and checks the exit code, that the message
names the file, field or value, and that no traceback reaches the user. Files live in tmp_path;
every process a launch starts is gone when the test ends."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from links.can.bus import hub_channel
from links.scenario import SCENARIO_DIR, SEED_MAX, load
from links.wind_table import VERSION_MAX
from tests.e2e.helpers import free_port, free_ports, gcs, project_processes, run, start_hub, stop

GOOD_PROBLEM = {"id": "good", "start": {"north_m": -500, "east_m": 900, "heading_deg": 180},
                "target": {"north_m": 0, "east_m": 0, "heading_deg": 0}, "airspeed_mps": 15, "maneuver_time_s": 300}
SHORT = (SCENARIO_DIR / "short.toml").read_text()


def guidance(*args: str) -> list[str]:
    return [sys.executable, "-m", "groundstation.guidance_tool.cli", *args]


def refused(result, code: int, *words: str) -> None:
    """Exit ``code``, every word in stderr, no traceback anywhere."""
    assert result.returncode == code, (result.returncode, result.stderr[-2000:])
    for word in words:
        assert word in result.stderr, (word, result.stderr[-2000:])
    assert "Traceback" not in result.stderr + result.stdout


def nothing_started() -> None:
    assert project_processes() == []


# ---------------------------------------------------------------------------------------- launch


def test_keep_logs_into_a_missing_folder_creates_it_and_keeps_the_summary(tmp_path):
    logs = tmp_path / "new" / "logs"
    summary = tmp_path / "s.json"
    result = run(gcs("launch", "--scenario", "short", "--quiet", "--keep-logs", str(logs), "--summary", str(summary)),
                 tmp_path, 300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert json.loads(summary.read_text())["landed"] is True
    assert sorted(p.name for p in logs.iterdir()) == ["fsw.log", "hub.log", "sim.log"]
    assert "touchdown" in (logs / "sim.log").read_text()
    nothing_started()


def test_keep_logs_onto_a_file_is_refused_before_flying(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("not a folder\n")
    refused(run(gcs("launch", "--scenario", "short", "--keep-logs", str(taken)), tmp_path, 60), 2,
            f"--keep-logs {taken}: is a file")
    nothing_started()


def test_a_recording_in_a_missing_folder_is_refused_before_flying(tmp_path):
    rrd = tmp_path / "missing" / "flight.rrd"
    refused(run(gcs("launch", "--scenario", "short", "--rrd", str(rrd)), tmp_path, 60), 2,
            f"--rrd {rrd}: folder {rrd.parent} does not exist")
    nothing_started()


def test_a_rerun_viewer_off_loopback_is_refused_before_flying(tmp_path):
    refused(run(gcs("launch", "--scenario", "short", "--rerun-connect", "rerun+http://192.0.2.1:9876/proxy"),
                tmp_path, 60), 2, "rerun viewer URL 'rerun+http://192.0.2.1:9876/proxy': only 127.0.0.1")
    nothing_started()


def test_flight_software_and_simulator_say_which_recording_they_cannot_open(tmp_path):
    hub, hub_port = start_hub(tmp_path)
    rrd = tmp_path / "missing" / "part.rrd"
    try:
        sensors, ground = free_ports(2)
        fsw = run([sys.executable, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{sensors}",
                   "--ground", f"udpin:127.0.0.1:{ground}", "--can-channel", hub_channel(hub_port),
                   "--rrd", str(rrd)], tmp_path, 60)
        sim = run([sys.executable, "-m", "simulator.app", "--scenario", "short", "--sensors",
                   f"udpout:127.0.0.1:{free_port()}", "--can-channel", hub_channel(hub_port), "--rrd", str(rrd)],
                  tmp_path, 60)
    finally:
        stop(hub)
    for result, prog in ((fsw, "parafoil-fsw"), (sim, "parafoil-sim")):
        refused(result, 2, f"{prog}: recording {rrd}: folder {rrd.parent} does not exist")


def test_a_negative_seed_is_refused_by_the_ground(tmp_path):
    result = run(gcs("launch", "--scenario", "short", "--seed", "-3"), tmp_path, 60)
    refused(result, 2, "argument --seed: '-3': must be an integer from 0 to")
    assert "parafoil-sim" not in result.stderr  # refused here, not by the simulator it would start
    nothing_started()


def test_a_non_utf8_scenario_is_refused_naming_file_and_line(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(SHORT.replace('name = "short"', 'name = "court\xe9"').encode("latin-1"))
    refused(run(gcs("launch", "--scenario", str(path)), tmp_path, 60), 2, f"{path}:1: not UTF-8 text (byte 0xe9)")
    nothing_started()


@pytest.mark.parametrize("old, new, words", [
    ("altitude_m = 420.0", "altitude_m = 1e300", "start.altitude_m = 1e+300 m is outside [10, 10850] m"),
    ("altitude_m = 420.0", "altitude_m = 5.0", "start.altitude_m = 5.0 m is outside [10, 10850] m"),
    ("north_m = -300.0", "north_m = 1e12", "start.north_m = 1000000000000.0 m is outside [-100000, 100000] m"),
    ("north_m = -300.0\neast_m = 100.0", "north_m = -80000.0\neast_m = 80000.0",
     "[start] is 113137 m from the landing point, farther than 100000 m"),
    ("heading_deg = 20.0", "heading_deg = 1e300", "start.heading_deg = 1e+300 deg is outside [-360, 360] deg"),
    ("alt_m = 150.0", "alt_m = 1e5", "landing_point.alt_m = 100000.0 m is outside [-500, 9000] m"),
    ("lat_deg = 43.6", "lat_deg = 1e300", "lat/lon out of range: 1e+300"),
    ("ground_wind_from_deg = 0.0", "ground_wind_from_deg = 1e9",
     "landing_point.ground_wind_from_deg = 1000000000.0 deg is outside [-360, 360] deg"),
    ("version = 1", f"version = {2**40}", f"wind_table.version {2**40}: must be an integer from 1 to {VERSION_MAX}"),
    ("seed = 3", "seed = -1", f"seed -1: must be an integer from 0 to {SEED_MAX}"),
    ("realtime_duration_s = 65.0", "realtime_duration_s = 1e300", "realtime_duration_s = 1e+300 s is outside (0, 86400] s"),
    ("north_mps = [0.0, 0.0]", "north_mps = [0.0, 1e12]", "[wind_truth] layer 1: wind speed 1000000000000.0 m/s exceeds 60"),
    ('model = "space_rider_class"', 'model = "../../etc/passwd"', "vehicle.model '../../etc/passwd' is not a vehicle name"),
])
def test_scenario_values_outside_their_physical_range_are_refused(tmp_path, old, new, words):
    assert SHORT.count(old) >= 1
    path = tmp_path / "bad.toml"
    path.write_text(SHORT.replace(old, new, 1))
    refused(run(gcs("launch", "--scenario", str(path)), tmp_path, 60), 2, f"parafoil-gcs launch: {path}: ", words)
    nothing_started()


def _gnc_scenario(tmp_path: Path, gnc: str) -> Path:
    path = tmp_path / "gnc.toml"
    path.write_text(SHORT + "\n[gnc]\n" + gnc)
    return path


def test_launch_flies_the_scenario_gnc_table(tmp_path):
    from simulator.campaign.inprocess import InProcessFlight

    path = _gnc_scenario(tmp_path, "delta_s_terminal = 0.1\n")
    summary = tmp_path / "s.json"
    result = run(gcs("launch", "--scenario", str(path), "--quiet", "--summary", str(summary), "--keep-logs",
                     str(tmp_path / "logs")), tmp_path, 300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "GNC configuration from" in (tmp_path / "logs" / "fsw.log").read_text()
    launched = json.loads(summary.read_text())["touchdown"]
    assert launched == InProcessFlight(load(str(path))).run().touchdown  # the table reached the onboard GNC
    assert launched != InProcessFlight(load("short")).run().touchdown  # and it changed the flight
    nothing_started()


@pytest.mark.parametrize("gnc, words", [
    ("h_finall_m = 350.0\n", "gnc: unknown key(s) h_finall_m"),
    ("airspeed_mps = -16.4\n", "gnc.airspeed_mps: must be positive, got -16.4"),
])
def test_launch_reports_the_flight_software_refusing_the_gnc_table(tmp_path, gnc, words):
    path = _gnc_scenario(tmp_path, gnc)
    logs = tmp_path / "logs"
    result = run(gcs("launch", "--scenario", str(path), "--quiet", "--keep-logs", str(logs)), tmp_path, 120)
    refused(result, 2, f"{path}: the flight software refused the [gnc] table: {words}")
    assert words in (logs / "fsw.log").read_text()  # the logs are kept when the launch fails too
    nothing_started()


# ----------------------------------------------------------------------------- other gcs commands


def test_keygen_into_a_missing_folder_says_so(tmp_path):
    key = tmp_path / "no_such_folder" / "flight.key"
    refused(run(gcs("keygen", str(key)), tmp_path, 60), 2, f"{key}: folder {key.parent} does not exist")
    assert not key.parent.exists()


def test_keygen_from_a_passphrase_on_stdin_and_bad_passphrases(tmp_path):
    import hashlib

    key = tmp_path / "pass.key"
    result = subprocess.run(gcs("keygen", str(key), "--passphrase", "-"), input="our bench passphrase\n",
                            capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert result.returncode == 0 and "from the passphrase" in result.stdout, result.stderr
    assert key.read_text().strip() == hashlib.sha256(b"our bench passphrase").hexdigest()
    assert oct(key.stat().st_mode & 0o777) == "0o600"
    for bad, words in (("", "the passphrase is empty"), ("m\u00f6we", "the passphrase must be ASCII")):
        refused(run(gcs("keygen", str(tmp_path / "bad.key"), "--passphrase", bad), tmp_path, 60), 2,
                f"--passphrase: {words}")
    assert not (tmp_path / "bad.key").exists()


def test_a_non_utf8_wind_csv_is_refused_naming_file_and_line(tmp_path):
    csv = tmp_path / "wind.csv"
    csv.write_bytes(b"altitude_m,wind_north_mps,wind_east_mps\n0,1.0,2.0\n500,1.0,\xb02.0\n")
    refused(run(gcs("upload-wind", str(csv), "--target", f"udpout:127.0.0.1:{free_port()}", "--version", "2"),
                tmp_path, 60), 2, f"{csv}:3: not UTF-8 text (byte 0xb0)")


@pytest.mark.parametrize("version", ["-3", str(2**40), "0", "two"])
def test_a_wind_table_version_outside_uint32_is_refused(tmp_path, version):
    csv = tmp_path / "wind.csv"
    csv.write_text("altitude_m,wind_north_mps,wind_east_mps\n0,1.0,2.0\n")
    refused(run(gcs("upload-wind", str(csv), "--target", f"udpout:127.0.0.1:{free_port()}", "--version", version),
                tmp_path, 60), 2, f"argument --version: '{version}': must be an integer from 1 to {VERSION_MAX}")


def test_monitor_with_no_vehicle_says_so(tmp_path):
    target = f"udpout:127.0.0.1:{free_port()}"
    refused(run(gcs("monitor", "--target", target, "--duration", "1.5"), tmp_path, 60), 1,
            f"parafoil-gcs monitor: no vehicle at {target}")


# ----------------------------------------------------------------------------- parafoil-guidance


def test_solve_a_missing_file(tmp_path):
    refused(run(guidance("solve", str(tmp_path / "nope.jsonl")), tmp_path, 60), 2,
            f"{tmp_path / 'nope.jsonl'}: No such file or directory")


def test_solve_a_directory(tmp_path):
    refused(run(guidance("solve", str(tmp_path)), tmp_path, 60), 2,
            f"{tmp_path}: is a directory, expected a JSON Lines file")


def test_solve_a_binary_file_refuses_each_line_and_names_the_file(tmp_path):
    binary = tmp_path / "random.bin"
    binary.write_bytes(bytes(range(256)) * 3)  # three lines end at each 0x0a; 0x80-0xff are not UTF-8
    result = run(guidance("solve", str(binary)), tmp_path, 60)
    out = [json.loads(line) for line in result.stdout.splitlines()]
    refused(result, 2, f"parafoil-guidance solve: {binary}: {len(out)} of {len(out)} problem lines not solved")
    assert len(out) == 4 and all("error" in o and "status" not in o for o in out)
    assert [o["line"] for o in out] == [1, 2, 3, 4]
    assert out[0]["error"].startswith("line: not JSON")  # bytes 0x00-0x0a decode, as control characters
    assert all(o["error"].startswith("line: not UTF-8 text (byte 0x80 at column 118)") for o in out[1:])


def test_solve_keeps_going_after_bad_lines_and_bounds_what_it_accepts(tmp_path):
    problems = tmp_path / "p.jsonl"
    lines = [json.dumps(dict(GOOD_PROBLEM, id="huge_time", maneuver_time_s=1e12)),
             json.dumps(dict(GOOD_PROBLEM, id="far", start={"north_m": 1e12, "east_m": 0, "heading_deg": 0})),
             json.dumps(dict(GOOD_PROBLEM, id="slow", airspeed_mps=1e-9)),
             json.dumps(dict({k: v for k, v in GOOD_PROBLEM.items() if k != "maneuver_time_s"}, id="deep",
                             altitude_m=20000, sink_rate_mps=0.001)),
             json.dumps(dict(GOOD_PROBLEM, id="big_int", maneuver_time_s=10**400)),
             "[" * 100_000,
             "x" * (2 << 20),
             '{"id": "digits", "airspeed_mps": 1' + "0" * 5000 + "}",
             json.dumps(GOOD_PROBLEM)]
    problems.write_text("\n".join(lines) + "\n")
    started = time.monotonic()
    result = run(guidance("solve", str(problems)), tmp_path, 60)
    assert time.monotonic() - started < 10.0
    refused(result, 2, f"parafoil-guidance solve: {problems}: 8 of 9 problem lines not solved",
            "line 1: maneuver_time_s: 1000000000000.0 s is out of range (must be at most 3600 s)")
    out = [json.loads(line) for line in result.stdout.splitlines()]
    errors = {o["line"]: o["error"] for o in out if "error" in o}
    assert "start.north_m: 1000000000000.0 m is out of range" in errors[2]
    assert "airspeed_mps: the target is 1030 m from the start" in errors[3]
    assert "altitude_m / sink_rate_mps: 20000 m / 0.001 m/s" in errors[4]
    assert "maneuver_time_s: must be finite, got an integer of" in errors[5]
    assert errors[6] == "line: not JSON (nested too deep)"
    assert errors[7] == f"line: longer than {1 << 20} bytes"
    assert errors[8].startswith("line: not usable JSON (Exceeds the limit (4300 digits)")
    assert out[-1]["id"] == "good" and out[-1]["status"] == "optimal"


def test_solve_the_largest_accepted_problem_in_well_under_10_s(tmp_path):
    """The corner of the accepted ranges: an hour of maneuver at 100 m/s, 1000 nodes, 200 wind
    layers at 60 m/s, 100 no-fly zones (one a 1000-vertex polygon), 25 Hz output samples."""
    corner = {"id": "corner", "start": {"north_m": 1000, "east_m": 1000, "heading_deg": 360, "heading_rate_deg_s": 90},
              "target": {"north_m": 0, "east_m": 0, "heading_deg": -360}, "airspeed_mps": 100,
              "altitude_m": 20000, "sink_rate_mps": 5.6, "nodes": 1000,
              "wind": {"table": [[a * 100, 60 * (-1) ** a, 0] for a in range(200)]},
              "no_fly_zones": [{"circle": {"north_m": 1e3 * k, "east_m": 500, "radius_m": 100}} for k in range(99)]
              + [{"polygon": [[k, (k * 7) % 100] for k in range(1000)]}]}
    problems = tmp_path / "corner.jsonl"
    problems.write_text(json.dumps(corner) + "\n")
    started = time.monotonic()
    result = run(guidance("solve", str(problems), "--step-s", "0.04"), tmp_path, 60)
    elapsed = time.monotonic() - started
    assert result.returncode == 0, result.stderr[-2000:]
    record = json.loads(result.stdout)
    assert record["status"] in ("optimal", "suboptimal", "unacceptable", "backup")
    assert math.isclose(record["maneuver_time_s"], 20000 / 5.6) and len(record["path"]) <= 100_001
    assert elapsed < 10.0


@pytest.mark.parametrize("content, words", [
    ('{"start": ', "not JSON (Expecting value at line 2 column 1)"),
    (json.dumps({k: v for k, v in GOOD_PROBLEM.items() if k != "target"}), "target: missing"),
    (json.dumps(dict(GOOD_PROBLEM, maneuver_time_s=1e12)), "maneuver_time_s: 1000000000000.0 s is out of range"),
])
def test_sweep_with_a_bad_base_problem_names_the_file_and_field(tmp_path, content, words):
    base = tmp_path / "base.json"
    base.write_text(content + "\n")
    refused(run(guidance("sweep", "--base", str(base), "--png", ""), tmp_path, 60), 2,
            f"parafoil-guidance: {base}: {words}")


def test_sweep_to_a_value_outside_the_range_is_refused_before_solving(tmp_path):
    refused(run(guidance("sweep", "--vary", "maneuver_time_s", "--from", "100", "--to", "1e9", "--png", ""),
                tmp_path, 60), 2, "--to 1e+09: maneuver_time_s: 1000000000.0 s is out of range")
