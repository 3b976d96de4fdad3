"""The ground link's signing policy (links/mavlink/connection.py SignedGroundLink) on packets
packed by pymavlink itself: the signature before the timestamp, the one-minute window ahead,
replays, refusals counted by reason."""

import pytest
from pymavlink import mavutil

from links.mavlink.connection import (SIGNING_TICKS_PER_S, SignedGroundLink, dialect, fresh_link_id,
                                      signing_timestamp)

KEY = bytes(range(32))
OTHER_KEY = bytes(32)
NOW_S = 1_790_000_000.0  # a Unix time in 2026


class Endpoint:
    """A MAVLink endpoint without a socket: pymavlink's parser and packer, signing set up as a link does."""

    setup_signing = mavutil.mavfile.setup_signing

    def __init__(self, system=255, component=191):
        self.mav = dialect.MAVLink(None, srcSystem=system, srcComponent=component)
        self.mav.robust_parsing = True  # as pymavlink links parse: a refused packet is BAD_DATA


def vehicle():
    end = Endpoint(1, 1)
    return end, SignedGroundLink(end, KEY, clock=lambda: NOW_S)


def packet(key=KEY, timestamp_s=NOW_S, link_id=0, msg=None, component=191):
    """One signed COMMAND_LONG (bytes) from the stream (link_id, 255, component), or unsigned if ``key`` is None."""
    sender = Endpoint(255, component)
    if key is not None:
        sender.setup_signing(key, sign_outgoing=True, link_id=link_id, initial_timestamp=signing_timestamp(timestamp_s))
    msg = msg or sender.mav.command_long_encode(1, 1, dialect.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
    return bytes(msg.pack(sender.mav))


def accepted(end, data):
    return [m.get_type() for m in end.mav.parse_buffer(data) or []] == ["COMMAND_LONG"]


def test_a_forged_packet_with_a_huge_timestamp_does_not_lock_the_stream_out():
    end, link = vehicle()
    forged = packet(OTHER_KEY, timestamp_s=(2**48 - 2) / SIGNING_TICKS_PER_S + 1420070400)
    assert not accepted(end, forged)
    assert accepted(end, packet())  # the ground CLI's own stream, at the clock's time
    assert link.refused == {"unsigned": 0, "wrong_key": 1, "stale": 0, "future": 0}
    assert "wrong signature" in link.last_refusal


def test_a_keyed_packet_far_ahead_is_refused_and_does_not_drag_the_clock():
    end, link = vehicle()
    before = end.mav.signing.timestamp
    assert not accepted(end, packet(timestamp_s=NOW_S + 3600.0, link_id=7))
    assert end.mav.signing.timestamp == before
    assert accepted(end, packet(timestamp_s=NOW_S + 30.0, link_id=8))  # within the minute: clock skew
    assert accepted(end, packet(link_id=9))  # a new stream at the clock's time still starts
    assert link.refused["future"] == 1 and "ahead" in link.last_refusal


def test_replays_and_streams_starting_far_behind_are_stale():
    end, link = vehicle()
    data = packet(link_id=3)
    assert accepted(end, data)
    assert not accepted(end, data)  # the same bytes again
    assert not accepted(end, packet(timestamp_s=NOW_S - 120.0, link_id=4))  # a new stream 2 min behind
    assert accepted(end, packet(timestamp_s=NOW_S - 30.0, link_id=5))  # 30 s behind: the window
    assert link.refused == {"unsigned": 0, "wrong_key": 0, "stale": 2, "future": 0}
    assert "old timestamp" in link.last_refusal


def test_unsigned_commands_are_refused_and_unsigned_heartbeats_pass():
    end, link = vehicle()
    assert not accepted(end, packet(key=None))
    beat = Endpoint().mav.heartbeat_encode(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert [m.get_type() for m in end.mav.parse_buffer(bytes(beat.pack(Endpoint().mav)))] == ["HEARTBEAT"]
    assert link.refused == {"unsigned": 1, "wrong_key": 0, "stale": 0, "future": 0}
    assert link.last_refusal == "unsigned COMMAND_LONG"


@pytest.mark.parametrize("draws", [200])
def test_each_ground_session_signs_on_a_link_id_of_its_own(draws):
    ids = {fresh_link_id() for _ in range(draws)}
    assert ids <= set(range(1, 256)) and len(ids) > draws // 3


def test_a_passphrase_key_is_the_one_mavproxy_derives():
    from MAVProxy.modules.mavproxy_signing import SigningModule

    from links.mavlink.connection import passphrase_key

    for passphrase in ("parafoil", "correct horse battery staple", "x" * 200):
        assert passphrase_key(passphrase) == SigningModule.passphrase_to_key(None, passphrase)
    for bad, words in (("", "empty"), ("clé", "ASCII")):
        with pytest.raises(ValueError, match=words):
            passphrase_key(bad)


def test_chunked_status_texts_are_joined_and_a_lost_chunk_is_marked():
    from links.mavlink.connection import StatusTexts, dialect

    def text(chunk, text_id=0, seq=0, src=1):
        msg = dialect.MAVLink_statustext_message(dialect.MAV_SEVERITY_INFO, chunk.encode(), text_id, seq)
        msg._header = dialect.MAVLink_header(msg.id, srcSystem=src, srcComponent=1)
        return msg

    long = "x" * 50 + "y" * 50 + "end"
    joiner = StatusTexts()
    assert joiner.take(text("short")) == "short"
    assert joiner.take(text(long[:50], 7, 0)) is None and joiner.take(text(long[50:100], 7, 1)) is None
    assert joiner.take(text("short", src=2)) == "short"  # others pass meanwhile
    assert joiner.take(text(long[100:], 7, 2)) == long
    assert joiner.take(text("a" * 50, 8, 0)) is None and joiner.take(text("", 8, 2)) == "a" * 50 + " ... "
