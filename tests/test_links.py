"""Link contracts: generated dialect matches its XML, wind tables, CAN E2E, list transfer."""

import can
import pytest

from links.can import codec
from links.deflection import LineDeflection, SymAsym, to_lines, to_sym_asym
from links.mavlink import generate
from links.mavlink.connection import dialect
from links.mavlink.transfer import AnswerAgain, Complete, Failed, ListReceiver, Request
from links.wind_table import WindTableError, parse_csv
from tests.e2e.helpers import gcs, run

HEADER = "altitude_m,wind_north_mps,wind_east_mps\n"


def test_committed_dialect_matches_a_fresh_generation(tmp_path):
    generate.generate(tmp_path / "parafoil.py")
    assert (tmp_path / "parafoil.py").read_text() == generate.OUTPUT.read_text()


@pytest.mark.parametrize("body, line, words", [
    ("0,1,1\n0,2,2\n", 3, "duplicate altitude"),
    ("0,1,1\n500,2,2\n300,1,1\n", 4, "altitudes must increase"),
    ("0,1,1\n100,nan,1\n", 3, "not a finite number"),
    ("0,1,1\n100,61,0\n", 3, "exceeds 60 m/s"),
    ("0,1,1\n100,abc,0\n", 3, "is not a number"),
])
def test_malformed_tables_name_the_line(tmp_path, body, line, words):
    path = tmp_path / "w.csv"
    path.write_text(HEADER + body)
    with pytest.raises(WindTableError, match=f"{path}:{line}: .*{words}"):
        parse_csv(path)


def test_empty_and_wrong_header_are_refused(tmp_path):
    (tmp_path / "e.csv").write_text(HEADER)
    with pytest.raises(WindTableError, match="empty"):
        parse_csv(tmp_path / "e.csv")
    (tmp_path / "h.csv").write_text("alt,n,e\n0,1,1\n")
    with pytest.raises(WindTableError, match=r"h.csv:1: header"):
        parse_csv(tmp_path / "h.csv")


def test_upload_cli_refuses_a_malformed_file_naming_the_line(tmp_path):
    (tmp_path / "bad.csv").write_text(HEADER + "0,1,1\n0,2,2\n")
    result = run(gcs("upload-wind", str(tmp_path / "bad.csv"), "--target", "udpout:127.0.0.1:9"), tmp_path)
    assert result.returncode == 2
    assert "bad.csv:3" in result.stderr and "Traceback" not in result.stderr


def test_can_frame_round_trip_and_e2e_checks():
    rx = codec.LineCommandReceiver()
    first = codec.encode(LineDeflection(0.2, 0.7), 3, 42)
    frame = rx.accept(first)
    assert frame is not None and frame.frame_tag == 42
    assert frame.lines.left == pytest.approx(0.2) and frame.lines.right == pytest.approx(0.7)
    assert rx.accept(first) is None and rx.stale == 1  # repeated counter
    corrupt = bytearray(codec.encode(LineDeflection(0.2, 0.7), 4, 43).data)
    corrupt[2] ^= 0x01
    assert rx.accept(can.Message(arbitration_id=first.arbitration_id, data=bytes(corrupt), is_extended_id=False)) is None
    assert rx.bad_crc == 1
    assert rx.accept(codec.encode(LineDeflection(0.0, 0.0), 4, 44)) is not None
    assert rx.valid == 2


def test_mixer_signs_and_saturation():
    assert to_sym_asym(LineDeflection(0.1, 0.6)) == SymAsym(0.1, pytest.approx(0.5))
    lines = to_lines(SymAsym(0.8, 0.5))  # asymmetric keeps priority
    assert lines.right == pytest.approx(1.0) and lines.left == pytest.approx(0.5)
    with pytest.raises(ValueError):
        to_lines(SymAsym(float("nan"), 0.0))


def test_receiver_rerequests_out_of_sequence_and_times_out():
    rx = ListReceiver(max_items=10, item_timeout_s=0.5, max_rerequests=2)
    peer = (255, 190)
    assert rx.on_count(0.0, 7, 3, peer) == [Request(7, 0, peer)]
    assert rx.on_item(0.1, 7, 0, "a", peer) == [Request(7, 1, peer)]
    assert rx.on_item(0.2, 7, 2, "c", peer) == [Request(7, 1, peer)]  # out of sequence: ask again
    assert rx.tick(0.8) == [Request(7, 1, peer)]
    assert rx.on_item(0.9, 7, 1, "b", peer) == [Request(7, 2, peer)]
    assert rx.on_item(1.0, 7, 2, "c", peer) == [Complete(7, ("a", "b", "c"), peer)]
    assert rx.on_count(2.0, 8, 0, peer)[0].result == dialect.WIND_TABLE_ERROR_COUNT
    rx.on_count(3.0, 9, 2, peer)
    rx.tick(3.6), rx.tick(4.2)
    failed = rx.tick(4.8)
    assert isinstance(failed[0], Failed) and failed[0].result == dialect.WIND_TABLE_ERROR_TIMEOUT


def test_a_repeated_last_item_gets_the_same_answer_again():
    """The ground's retry when the ACK was lost: its last item again, answered again (and only
    that item of that list from that peer)."""
    rx = ListReceiver(max_items=10)
    peer = (255, 190)
    rx.on_count(0.0, 4, 2, peer)
    rx.on_item(0.1, 4, 0, "a", peer)
    assert rx.on_item(0.2, 4, 1, "b", peer) == [Complete(4, ("a", "b"), peer)]
    assert rx.on_item(0.3, 4, 1, "b", peer) == []  # not answered yet: nothing to repeat
    rx.answered((4, dialect.WIND_TABLE_ACCEPTED, 2))
    assert rx.on_item(1.3, 4, 1, "b", peer) == [AnswerAgain((4, dialect.WIND_TABLE_ACCEPTED, 2), peer)]
    assert rx.on_item(1.4, 4, 0, "a", peer) == [] and rx.on_item(1.5, 4, 1, "b", (255, 191)) == []
    assert rx.on_item(1.6, 5, 1, "b", peer) == []


def test_a_new_count_from_the_same_ground_restarts_the_list_and_another_ground_waits():
    """COUNT repeated as it was: a lost request, asked again. The same ground with another count
    or version starts over (the hypothesis fuzzer found the old receiver completing a list of
    the first count after a second COUNT); another ground meanwhile is told busy."""
    rx = ListReceiver(max_items=10)
    peer, other = (255, 190), (255, 191)
    assert rx.on_count(0.0, 0, 2, peer) == [Request(0, 0, peer)]
    assert rx.on_item(0.1, 0, 0, "a", peer) == [Request(0, 1, peer)]
    assert rx.on_count(0.2, 0, 2, peer) == [Request(0, 1, peer)]  # a repeat: carries on
    assert rx.on_count(0.3, 0, 1, other)[0].result == dialect.WIND_TABLE_ERROR_BUSY
    assert rx.on_count(0.4, 0, 1, peer) == [Request(0, 0, peer)]  # starts over
    assert rx.on_item(0.5, 0, 0, "z", peer) == [Complete(0, ("z",), peer)]


def test_a_repeated_or_replayed_can_frame_never_moves_the_receiver_on():
    rx = codec.LineCommandReceiver()
    frames = [codec.encode(LineDeflection(0.1, 0.2), k, 100 + k) for k in range(8)]
    assert rx.accept(frames[5]) is not None
    assert rx.accept(frames[0]) is None  # an old frame replayed (counter jump): refused ...
    assert rx.accept(frames[5]) is None  # ... the same frame again: refused ...
    assert rx.accept(frames[6]) is not None  # ... and the next frame in sequence is still taken
    assert (rx.valid, rx.stale) == (2, 2)


def test_the_can_receiver_resynchronises_after_a_gap_on_two_frames_in_sequence():
    rx = codec.LineCommandReceiver()
    assert rx.accept(codec.encode(LineDeflection(0.1, 0.2), 0, 0)) is not None
    assert rx.accept(codec.encode(LineDeflection(0.1, 0.2), 9, 9)) is None  # 8 frames lost
    assert rx.accept(codec.encode(LineDeflection(0.1, 0.2), 10, 10)) is not None


def test_a_repeated_command_with_a_new_counter_is_taken():
    rx = codec.LineCommandReceiver()
    assert rx.accept(codec.encode(LineDeflection(0.3, 0.3), 4, 7)) is not None
    again = rx.accept(codec.encode(LineDeflection(0.3, 0.3), 5, 7))  # the lockstep answer to a re-sent sample
    assert again is not None and again.frame_tag == 7


def test_a_truncated_datagram_cannot_swallow_the_next_one():
    from links.mavlink.connection import dialect, parse_datagram

    good = dialect.MAVLink_parafoil_radalt_message(1_000_000, 275.0, 1500.0, 1).pack(dialect.MAVLink(None, 2, 1))
    parser = dialect.MAVLink(None)
    parser.robust_parsing = True
    first = parse_datagram(parser, good[: len(good) // 2])
    second = parse_datagram(parser, good)
    assert [m.get_type() for m in first] == ["BAD_DATA"]
    assert [m.get_type() for m in second] == ["PARAFOIL_RADALT"] and second[0].height_agl_m == 275.0
    garbage_then_good = parse_datagram(parser, b"\x00\xff\x13" + good)
    assert [m.get_type() for m in garbage_then_good][-1] == "PARAFOIL_RADALT"


def test_free_ports_drawn_together_are_different_and_free():
    """Ports taken together are held until the last is picked (two taken one by one can be the
    same port, and the second process to bind it then fails: a flaky start)."""
    import socket

    from groundstation.launcher import free_ports

    for kind in (socket.SOCK_DGRAM, socket.SOCK_STREAM):
        for _ in range(50):
            ports = free_ports(5, kind)
            assert len(set(ports)) == 5
        held = []
        try:
            for port in ports:  # free once returned: each can be bound on loopback
                s = socket.socket(socket.AF_INET, kind)
                held.append(s)
                s.bind(("127.0.0.1", port))
        finally:
            for s in held:
                s.close()
