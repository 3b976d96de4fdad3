"""The parameter protocol without a store (a flight software started without --state-dir): a
live parameter set over the signed ground link is flown and answered; one that applies only at
a start is refused, since nothing would keep it."""

import time

from links.mavlink.connection import COMPID_FSW, SYSID_GCS, SYSID_VEHICLE, StatusTexts, dialect, open_link, read_key
from tests.e2e.helpers import project_processes, start_fsw_by_hand, stop
from tests.e2e.test_signing_attacks import status


def answers(port, key, sets):
    """The PARAM_VALUE and the STATUSTEXTs that answer each (id, value) PARAM_SET."""
    conn = open_link(f"udpout:127.0.0.1:{port}", SYSID_GCS, 195)
    conn.setup_signing(key, sign_outgoing=True)
    out, joiner = [], StatusTexts()
    try:
        for param_id, value in sets:
            conn.mav.param_set_send(SYSID_VEHICLE, COMPID_FSW, param_id.encode(), value,
                                    dialect.MAV_PARAM_TYPE_REAL32)
            texts, deadline = [], time.monotonic() + 3.0
            while time.monotonic() < deadline:
                msg = conn.recv_match(type=["PARAM_VALUE", "STATUSTEXT"], blocking=True, timeout=0.2)
                if msg is not None and msg.get_type() == "STATUSTEXT":
                    if (text := joiner.take(msg)) is not None:
                        texts.append(text)
                elif msg is not None and msg.param_id == param_id:
                    out.append((msg.param_value, texts))
                    break
            else:
                raise AssertionError(f"no PARAM_VALUE for {param_id}")
    finally:
        conn.close()
    return out


def test_without_a_store_a_live_set_is_flown_and_an_at_start_one_refused(tmp_path):
    hub, fsw, ground, key_path = start_fsw_by_hand(tmp_path)
    try:
        status(ground, 20.0)
        (flare, flare_texts), (tracker, tracker_texts) = answers(ground, read_key(key_path),
                                                                 [("H_FLARE_M", 12.0), ("TRACKER", 3.0)])
    finally:
        stop(fsw)
        stop(hub)
    assert flare == 12.0 and flare_texts == []
    assert tracker == 2.0  # the default, kept
    assert "refused TRACKER: applies at a start, and no --state-dir keeps it" in tracker_texts, tracker_texts
    assert project_processes() == []
