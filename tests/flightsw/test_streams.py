"""The standard telemetry's rates (flightsw/streams.py): intervals rounded to frames within the
limits, the project's messages fixed, REQUEST_DATA_STREAM by group."""

from flightsw import streams as S
from links.mavlink.connection import dialect


def test_the_codes_are_mavlinks():
    assert (S.SYS_STATUS, S.ATTITUDE, S.GLOBAL_POSITION_INT, S.CURRENT_MODE) == (
        dialect.MAVLINK_MSG_ID_SYS_STATUS, dialect.MAVLINK_MSG_ID_ATTITUDE, dialect.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        dialect.MAVLINK_MSG_ID_CURRENT_MODE)
    assert (S.DATA_STREAM_ALL, S.DATA_STREAM_EXTENDED_STATUS, S.DATA_STREAM_POSITION, S.DATA_STREAM_EXTRA1) == (
        dialect.MAV_DATA_STREAM_ALL, dialect.MAV_DATA_STREAM_EXTENDED_STATUS, dialect.MAV_DATA_STREAM_POSITION,
        dialect.MAV_DATA_STREAM_EXTRA1)
    assert (S.ACCEPTED, S.DENIED, S.UNSUPPORTED) == (
        dialect.MAV_RESULT_ACCEPTED, dialect.MAV_RESULT_DENIED, dialect.MAV_RESULT_UNSUPPORTED)
    assert dialect.MAVLINK_MSG_ID_PARAFOIL_STATUS in S.FIXED_RATE_IDS


def test_defaults_and_intervals_within_the_limits():
    r = S.StreamRates()
    assert r.due(0) == [S.GLOBAL_POSITION_INT, S.ATTITUDE, S.SYS_STATUS, S.CURRENT_MODE]
    assert r.due(5) == [S.GLOBAL_POSITION_INT, S.ATTITUDE] and r.due(3) == []
    assert r.set_interval(S.ATTITUDE, 40_000) == (S.ACCEPTED, "ATTITUDE every 40 ms")
    assert r.due(3) == [S.ATTITUDE] and r.interval_us(S.ATTITUDE) == 40_000
    assert r.set_interval(S.GLOBAL_POSITION_INT, 130_000)[0] == S.ACCEPTED
    assert r.interval_us(S.GLOBAL_POSITION_INT) == 120_000  # whole frames
    assert r.set_interval(S.SYS_STATUS, -1) == (S.ACCEPTED, "SYS_STATUS stopped") and r.interval_us(S.SYS_STATUS) == -1
    assert S.SYS_STATUS not in r.due(0)
    assert r.set_interval(S.SYS_STATUS, 0)[0] == S.ACCEPTED and r.interval_us(S.SYS_STATUS) == 1_000_000
    for msg_id, interval, result in ((S.ATTITUDE, 10_000, S.DENIED), (float("nan"), 1e6, S.DENIED),
                                     (S.ATTITUDE, float("inf"), S.DENIED), (30.5, 1e6, S.DENIED), (S.ATTITUDE, 20e6, S.DENIED),
                                     (dialect.MAVLINK_MSG_ID_PARAFOIL_STATUS, 1e6, S.DENIED),
                                     (dialect.MAVLINK_MSG_ID_VFR_HUD, 1e6, S.UNSUPPORTED)):
        before = dict(r.divider)
        assert r.set_interval(msg_id, interval)[0] == result
        assert r.divider == before  # nothing changed
        assert len(r.set_interval(msg_id, interval)[1]) <= 50  # a STATUSTEXT


def test_request_data_stream_rates_its_group():
    r = S.StreamRates()
    r.data_stream(S.DATA_STREAM_POSITION, 2, True)
    assert r.interval_us(S.GLOBAL_POSITION_INT) == 480_000 and r.interval_us(S.ATTITUDE) == 200_000  # 2 Hz: 12.5 frames
    r.data_stream(S.DATA_STREAM_ALL, 100, True)  # faster than the frame: the frame
    assert all(r.interval_us(m) == S.FRAME_US for m in S.STREAMS)
    r.data_stream(S.DATA_STREAM_EXTENDED_STATUS, 4, False)
    assert r.interval_us(S.SYS_STATUS) == r.interval_us(S.CURRENT_MODE) == -1
    r.data_stream(99, 4, True)  # unknown group: nothing
    assert r.interval_us(S.ATTITUDE) == S.FRAME_US


def test_an_interval_set_holds_through_later_data_stream_requests_until_reset():
    r = S.StreamRates()
    r.set_interval(S.ATTITUDE, 40_000)
    r.data_stream(S.DATA_STREAM_ALL, 4, True)  # MAVProxy's periodic request
    assert r.interval_us(S.ATTITUDE) == 40_000 and r.interval_us(S.GLOBAL_POSITION_INT) == 240_000
    r.set_interval(S.ATTITUDE, 0)
    r.data_stream(S.DATA_STREAM_ALL, 4, True)
    assert r.interval_us(S.ATTITUDE) == 240_000
