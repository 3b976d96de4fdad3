"""The standard telemetry a ground station may re-rate (pure): MAV_CMD_SET_MESSAGE_INTERVAL,
MAV_CMD_GET_MESSAGE_INTERVAL and the older REQUEST_DATA_STREAM, within limits.

The streams are the common messages a GCS shows (:data:`STREAMS`): position, attitude, system
status, current mode. Each is sent every ``divider`` frames of the 25 Hz frame: an interval is
rounded to whole frames and held within [one frame, ``INTERVAL_MAX_US``]; shorter intervals are
refused (the frame is the fastest anything happens), -1 stops a stream, 0 restores its default.
A stream given an interval by SET_MESSAGE_INTERVAL keeps it through later REQUEST_DATA_STREAMs
(which MAVProxy sends again from time to time), as ArduPilot does, until an interval of 0
hands it back. The project's own messages (PARAFOIL_*) keep their fixed rates: the launcher's and the
monitor's books depend on them, so a request to re-rate one is denied, and any other message
is unsupported. The rates are for the whole ground link (every ground station sees the same
telemetry), and a restart goes back to the defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from links.timebase import FRAME_PERIOD_S

# MAVLink values (common.xml; tests/flightsw/test_streams.py checks them against the dialect)
ACCEPTED, DENIED, UNSUPPORTED = 0, 2, 3
SYS_STATUS, ATTITUDE, GLOBAL_POSITION_INT, CURRENT_MODE = 1, 30, 33, 436
DATA_STREAM_ALL, DATA_STREAM_EXTENDED_STATUS, DATA_STREAM_POSITION, DATA_STREAM_EXTRA1 = 0, 2, 6, 10

FRAME_US = round(FRAME_PERIOD_S * 1e6)
INTERVAL_MAX_US = 10_000_000
"""Longest interval taken (us): a slower stream is as good as stopped, and says so."""
FIXED_RATE_IDS = range(52100, 52200)
"""The project's own messages (links/mavlink/parafoil.xml): fixed rates."""


@dataclass(frozen=True, slots=True)
class Stream:
    msg_id: int
    name: str
    default_divider: int
    """Frames between two messages by default."""


STREAMS = {s.msg_id: s for s in (
    Stream(GLOBAL_POSITION_INT, "GLOBAL_POSITION_INT", 5),
    Stream(ATTITUDE, "ATTITUDE", 5),
    Stream(SYS_STATUS, "SYS_STATUS", 25),
    Stream(CURRENT_MODE, "CURRENT_MODE", 25),
)}
DATA_STREAMS = {
    DATA_STREAM_ALL: tuple(STREAMS),
    DATA_STREAM_EXTENDED_STATUS: (SYS_STATUS, CURRENT_MODE),
    DATA_STREAM_POSITION: (GLOBAL_POSITION_INT,),
    DATA_STREAM_EXTRA1: (ATTITUDE,),
}
"""REQUEST_DATA_STREAM's stream ids (ArduPilot's grouping) -> the streams they rate."""


class StreamRates:
    """The divider of each stream (None: stopped)."""

    def __init__(self) -> None:
        self.divider: dict[int, int | None] = {s.msg_id: s.default_divider for s in STREAMS.values()}
        self.pinned: set[int] = set()
        """Streams whose interval SET_MESSAGE_INTERVAL set: REQUEST_DATA_STREAM leaves them alone."""

    def due(self, frame_index: int) -> list[int]:
        """The streams to send in this frame."""
        return [msg_id for msg_id, d in self.divider.items() if d is not None and frame_index % d == 0]

    def set_interval(self, msg_id: float, interval_us: float) -> tuple[int, str]:
        """MAV_CMD_SET_MESSAGE_INTERVAL (param1, param2): the MAV_RESULT and a line for the operator."""
        if not (math.isfinite(msg_id) and math.isfinite(interval_us)) or msg_id != int(msg_id):
            return DENIED, "interval refused: params must be numbers"
        if not 0 <= msg_id < 2**24:  # MAVLink 2 message ids have 24 bits
            return UNSUPPORTED, "interval: no such message id"
        msg_id = int(msg_id)
        if msg_id in FIXED_RATE_IDS:
            return DENIED, f"interval: message {msg_id} has a fixed rate"
        if msg_id not in STREAMS:
            return UNSUPPORTED, f"interval: message {msg_id} not streamed"
        name = STREAMS[msg_id].name
        if interval_us == 0:
            self.divider[msg_id] = STREAMS[msg_id].default_divider
            self.pinned.discard(msg_id)
            return ACCEPTED, f"{name} at its default rate"
        if interval_us != -1 and not FRAME_US <= interval_us <= INTERVAL_MAX_US:
            return DENIED, f"interval {interval_us:g} us not in [{FRAME_US}, {INTERVAL_MAX_US}]"
        self.pinned.add(msg_id)
        if interval_us == -1:
            self.divider[msg_id] = None
            return ACCEPTED, f"{name} stopped"
        self.divider[msg_id] = max(1, round(interval_us / FRAME_US))
        return ACCEPTED, f"{name} every {self.interval_us(msg_id) / 1e3:g} ms"

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL's interval_us: the interval in force, -1 stopped, 0 not a stream."""
        if msg_id not in self.divider:
            return 0
        d = self.divider[msg_id]
        return -1 if d is None else d * FRAME_US

    def data_stream(self, stream_id: int, rate_hz: int, start: bool) -> None:
        """REQUEST_DATA_STREAM: its group at ``rate_hz`` (held within the limits), stopped with
        ``start`` false or a rate of 0; an unknown group changes nothing."""
        for msg_id in DATA_STREAMS.get(stream_id, ()):
            if msg_id in self.pinned:
                continue
            if not start or rate_hz <= 0:
                self.divider[msg_id] = None
            else:
                interval_us = min(max(1e6 / rate_hz, FRAME_US), INTERVAL_MAX_US)
                self.divider[msg_id] = max(1, round(interval_us / FRAME_US))
