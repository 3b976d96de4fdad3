"""MAV_CMD_INJECT_FAILURE over the real ground link (issue 12, item 1): ``parafoil-gcs
inject-failure`` signs it, the flight software answers with COMMAND_ACK and reports the units
in force in PARAFOIL_STATUS; an unsigned one or one signed with another key changes nothing;
with the default configuration (``gnc.failure_injection = 0``) every injection is denied."""

import time

import pytest

from flightsw.failures import GPS, RADALT
from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, dialect, open_link
from tests.e2e.helpers import gcs, project_processes, run, start_fsw_by_hand, stop
from tests.e2e.test_signing_attacks import status


def inject(tmp_path, ground, key, unit, kind):
    return run(gcs("inject-failure", "--target", f"udpout:127.0.0.1:{ground}", "--key", str(key), "--unit", unit,
                   "--type", kind), tmp_path)


def status_after(ground, since_s):
    """A PARAFOIL_STATUS sent after ``since_s`` (monotonic): one that saw the last command."""
    while True:
        msg = status(ground)
        if time.monotonic() > since_s + 0.3:
            return msg


@pytest.mark.slow  # 18.5 s; in the default run, MAVProxy's signed injection is taken (test_mavproxy.py) and
#                   forged and unsigned commands are refused (test_signing_attacks.py, test_fuzz_handlers.py)
def test_a_signed_injection_is_taken_and_answered_an_unsigned_or_forged_one_is_not(tmp_path):
    (tmp_path / "gnc.toml").write_text("failure_injection = 1\n")
    hub, fsw, ground, key = start_fsw_by_hand(tmp_path, "--gnc", str(tmp_path / "gnc.toml"))
    try:
        status(ground, 20.0)
        off = inject(tmp_path, ground, key, "gps", "off")
        stuck = inject(tmp_path, ground, key, "radalt", "stuck")
        after = status_after(ground, time.monotonic())
        unsupported = inject(tmp_path, ground, key, "baro", "off")
        assert run(gcs("keygen", str(tmp_path / "other.key")), tmp_path).returncode == 0
        forged = inject(tmp_path, ground, tmp_path / "other.key", "gps", "ok")
        unsigned = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        unsigned.mav.command_long_send(SYSID_VEHICLE, COMPID_FSW, dialect.MAV_CMD_INJECT_FAILURE, 0,
                                       dialect.FAILURE_UNIT_SENSOR_GPS, dialect.FAILURE_TYPE_OK, 0, 0, 0, 0, 0)
        answer = unsigned.recv_match(type="COMMAND_ACK", blocking=True, timeout=2.0)
        unsigned.close()
        refused = status_after(ground, time.monotonic())
        cleared = [inject(tmp_path, ground, key, unit, "ok") for unit in ("gps", "radalt")]
        last = status_after(ground, time.monotonic())
    finally:
        stop(fsw)
        stop(hub)
    assert off.returncode == 0 and "gps off: accepted" in off.stdout, off.stderr
    assert stuck.returncode == 0, stuck.stderr
    assert after.injected_failures == (1 << GPS) | (1 << RADALT)
    assert unsupported.returncode == 1 and "MAV_RESULT_UNSUPPORTED" in unsupported.stderr
    assert forged.returncode == 1 and "no COMMAND_ACK" in forged.stderr
    assert answer is None
    assert refused.injected_failures == after.injected_failures
    assert refused.gnd_unsigned_refused >= 1 and refused.gnd_badsig_refused >= 1
    assert all(c.returncode == 0 for c in cleared) and last.injected_failures == 0
    log = (tmp_path / "fsw.log").read_text()
    assert "failure injected: GPS off" in log and "failure injected: radar altimeter stuck" in log
    assert project_processes() == []


def test_without_the_bench_switch_every_injection_is_denied(tmp_path):
    hub, fsw, ground, key = start_fsw_by_hand(tmp_path)
    try:
        status(ground, 20.0)
        denied = inject(tmp_path, ground, key, "gps", "off")
        after = status_after(ground, time.monotonic())
    finally:
        stop(fsw)
        stop(hub)
    assert denied.returncode == 1 and "MAV_RESULT_DENIED" in denied.stderr
    assert "vehicle: injection denied: gnc.failure_injection is 0" in denied.stderr
    assert after.injected_failures == 0
