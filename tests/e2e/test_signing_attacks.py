"""Signing that cannot be turned against the vehicle, over the real ground link of a flight
software started by hand (issue 12, item 4 and 5): a forged packet with a huge timestamp on a
ground stream, a keyed packet far in the future, a replayed upload, and a flood of unsigned
packets. Each attack is refused and counted by reason, and a legitimate upload still passes."""

import time

import pytest

from links.mavlink.connection import (COMPID_FSW, SIGNING_EPOCH_UNIX_S, SIGNING_TICKS_PER_S, SYSID_GCS, SYSID_VEHICLE,
                                      dialect, open_link, read_key, signing_timestamp)
from links.mavlink.transfer import UploadError, WindTableKind, upload
from links.wind_table import WindLayer
from tests.e2e.helpers import gcs, run, start_fsw_by_hand, stop

LAYERS = [WindLayer(0.0, 1.0, 2.0), WindLayer(500.0, 3.0, 4.0)]
FLOOD_S = 3.0
FLOOD_RATE_HZ = 2000.0


def signed_link(port, key, link_id, component=191, timestamp_s=None):
    conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, component)
    conn.setup_signing(key, sign_outgoing=True, link_id=link_id,
                       initial_timestamp=None if timestamp_s is None else signing_timestamp(timestamp_s))
    return conn


def try_upload(conn, version):
    try:
        upload(conn, WindTableKind(), (SYSID_VEHICLE, COMPID_FSW), version, LAYERS)
        return "accepted"
    except UploadError as exc:
        return str(exc)


def status(port, timeout_s=10.0):
    """The vehicle's next PARAFOIL_STATUS (an unsigned heartbeat makes this peer known)."""
    conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 42)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            msg = conn.recv_match(type="PARAFOIL_STATUS", blocking=True, timeout=0.5)
            if msg is not None:
                return msg
    finally:
        conn.close()
    raise AssertionError("no PARAFOIL_STATUS from the flight software")


def flood(port, count_texts_on):
    """FLOOD_RATE_HZ unsigned COMMAND_LONGs for FLOOD_S; the STATUSTEXTs a listening ground peer
    received meanwhile (and one second after). Returns (packets sent, refusal texts heard)."""
    attacker = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 66)
    texts, sent = [], 0
    try:
        start = time.monotonic()
        while (now := time.monotonic()) < start + FLOOD_S + 1.0:
            if now < start + FLOOD_S and sent < (now - start) * FLOOD_RATE_HZ:
                for _ in range(20):
                    attacker.mav.command_long_send(1, 1, dialect.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
                sent += 20
            while (msg := count_texts_on.recv_match(type="STATUSTEXT", blocking=False)) is not None:
                texts.append(msg.text)
            if int(now * 2) % 2 == 0:
                count_texts_on.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(0.001)
    finally:
        attacker.close()
    return sent, [t for t in texts if t.startswith("refused")]


def test_forged_future_replayed_and_flooded_packets_are_refused_and_uploads_still_pass(tmp_path):
    hub, fsw, ground, key_path = start_fsw_by_hand(tmp_path)
    key, wrong = read_key(key_path), bytes(32)
    results = {}
    try:
        status(ground, 20.0)  # up
        # 1. a forged packet with timestamp 2^48 - 2 on stream (link 0, 255, 191), then that stream signs right
        forger = signed_link(ground, wrong, 0, timestamp_s=SIGNING_EPOCH_UNIX_S + (2**48 - 2) / SIGNING_TICKS_PER_S)
        forger.mav.command_long_send(1, 1, dialect.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
        forger.close()
        time.sleep(0.3)
        results["after_forgery"] = try_upload(signed_link(ground, key, 0), 2)
        # 2. a keyed packet an hour ahead, then a new stream at the wall clock
        ahead = signed_link(ground, key, 9, component=192, timestamp_s=time.time() + 3600.0)
        ahead.mav.command_long_send(1, 1, dialect.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
        ahead.close()
        time.sleep(0.3)
        results["after_future"] = try_upload(signed_link(ground, key, 10, component=193), 3)
        # 3. the CLI, on a stream of its own each time
        (tmp_path / "wind.csv").write_text("altitude_m,wind_north_mps,wind_east_mps\n0,1,1\n800,2,3\n")
        results["cli"] = run(gcs("upload-wind", str(tmp_path / "wind.csv"), "--target", f"udpout:127.0.0.1:{ground}",
                                 "--key", str(key_path), "--version", "4"), tmp_path)
        # 4. a captured signed upload replayed byte for byte to the running vehicle: nothing changes
        capture = signed_link(ground, key, 11, component=194)
        sent_bytes = []
        original_write = capture.write
        capture.write = lambda buf: (sent_bytes.append(bytes(buf)), original_write(buf))[1]
        results["captured"] = try_upload(capture, 5)
        replayer = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 195)
        for buf in sent_bytes:
            replayer.write(buf)
        replayer.close()
        time.sleep(0.5)
        results["before_flood"] = status(ground)
        # 5. a flood of unsigned packets while a ground peer listens
        listener = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 43)
        results["sent"], results["texts"] = flood(ground, listener)
        listener.close()
        results["after_flood"] = status(ground)
    finally:
        stop(fsw)
        stop(hub)
    log = (tmp_path / "fsw.log").read_text()
    assert results["after_forgery"] == "accepted", (results, log[-2000:])
    assert results["after_future"] == "accepted", (results, log[-2000:])
    assert results["cli"].returncode == 0, results["cli"].stderr
    assert results["captured"] == "accepted"
    before = results["before_flood"]
    assert before.wind_table_version == 5  # the replay of version 5 did not count as a new upload
    assert before.gnd_badsig_refused >= 1 and before.gnd_future_refused >= 1 and before.gnd_stale_refused >= len(
        [b for b in sent_bytes if b]) - 1
    after = results["after_flood"]
    flood_refused = after.gnd_unsigned_refused - before.gnd_unsigned_refused
    print(f"\nflood: {results['sent']} unsigned packets in {FLOOD_S:g} s, {flood_refused} refused and counted, "
          f"{len(results['texts'])} refusal STATUSTEXTs heard, {log.count('[fsw] refused')} log lines; refusals "
          f"before it: wrong key {before.gnd_badsig_refused}, ahead {before.gnd_future_refused}, "
          f"stale {before.gnd_stale_refused}")
    assert flood_refused >= 0.9 * results["sent"], (flood_refused, results["sent"])
    # one refusal text (and log line) a second at most, not one per packet
    assert 1 <= len(results["texts"]) <= FLOOD_S + 3, results["texts"]
    assert log.count("[fsw] refused") <= FLOOD_S + 6 + 4, log[-3000:]


@pytest.mark.slow  # 40 s on this host, beyond the must-holds
def test_the_signing_key_is_rotated_by_a_signed_command_and_survives_a_restart(tmp_path):
    """``parafoil-gcs rotate-key``: SETUP_SIGNING signed with the key in force. An unsigned one,
    or one signed with a wrong key, changes nothing; after the rotation only the new key
    uploads, also after a SIGKILL and a restart with the old ``--key`` (the store keeps it)."""
    import signal

    from tests.e2e.helpers import start

    hub, fsw, ground, key_path = start_fsw_by_hand(tmp_path, "--state-dir", str(tmp_path / "state"))
    new_key, wrong_key = tmp_path / "new.key", tmp_path / "wrong.key"
    target = ["--target", f"udpout:127.0.0.1:{ground}"]
    landing = ["--lat", "43.6", "--lon", "1.37", "--alt", "150", "--approach", "0"]
    again = None
    r = {}
    try:
        status(ground, 20.0)
        assert run(gcs("keygen", str(new_key)), tmp_path).returncode == 0
        assert run(gcs("keygen", str(wrong_key)), tmp_path).returncode == 0
        unsigned = open_link(f"udpout:127.0.0.1:{ground}", SYSID_GCS, 191)
        unsigned.mav.setup_signing_send(SYSID_VEHICLE, COMPID_FSW, list(bytes(range(32))), 0)
        unsigned.close()
        r["wrong_rotation"] = run(gcs("rotate-key", *target, "--key", str(wrong_key), "--new-key", str(new_key)),
                                  tmp_path)
        r["old_before"] = run(gcs("upload-landing", *target, "--key", str(key_path), *landing), tmp_path)
        r["rotation"] = run(gcs("rotate-key", *target, "--key", str(key_path), "--new-key", str(new_key)), tmp_path)
        r["old_after"] = run(gcs("upload-landing", *target, "--key", str(key_path), *landing), tmp_path)
        r["new_after"] = run(gcs("upload-landing", *target, "--key", str(new_key), *landing), tmp_path)
        fsw.send_signal(signal.SIGKILL)
        fsw.wait(timeout=10)
        again = start(fsw.args, tmp_path, "fsw2.log")  # still --key k.key
        status(ground, 20.0)
        r["old_restarted"] = run(gcs("upload-landing", *target, "--key", str(key_path), *landing), tmp_path)
        r["new_restarted"] = run(gcs("upload-landing", *target, "--key", str(new_key), *landing), tmp_path)
    finally:
        stop(fsw)
        if again is not None:
            stop(again)
        stop(hub)
    assert r["wrong_rotation"].returncode == 1 and "no packet signed with the new key" in r["wrong_rotation"].stderr
    assert r["old_before"].returncode == 0, r["old_before"].stderr
    assert r["rotation"].returncode == 0 and "signing key rotated" in r["rotation"].stdout, r["rotation"].stderr
    assert r["old_after"].returncode == 1 and r["new_after"].returncode == 0, (r["old_after"].stderr,
                                                                               r["new_after"].stderr)
    assert "signing key from the store" in (tmp_path / "fsw2.log").read_text()
    assert r["old_restarted"].returncode == 1 and r["new_restarted"].returncode == 0, r["new_restarted"].stderr
    assert "refused unsigned SETUP_SIGNING" in (tmp_path / "fsw.log").read_text()
