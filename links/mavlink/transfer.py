"""Reliable list upload in the style of the MAVLink mission protocol, both ends.

    ground                         vehicle
    COUNT(version, n)      --->
                           <---    REQUEST(0)
    ITEM(0)                --->
                           <---    REQUEST(1)         (re-requested on timeout or
    ...                                                out-of-sequence items)
    ITEM(n-1)              --->
                           <---    ACK(result)        (after onboard validation; a repeated
                                                       ITEM(n-1), the ground's retry when the
                                                       ACK was lost, gets the same ACK again)

The vehicle side (:class:`ListReceiver`) is a pure state machine fed with decoded messages
and a clock; it never swaps anything in itself: it hands the complete list to its owner,
which validates it and replaces its active copy in one assignment, or keeps the old one.
Three lists use it: the wind table (WIND_TABLE_* dialect messages, versioned), the landing
point (the standard MISSION_* messages with one MAV_CMD_NAV_LAND item) and the fence (the
same messages with ``mission_type`` FENCE: exclusion polygon vertices, links/fence.py; an
upload of no items clears it, as in the mission protocol).
The ground side is :func:`upload` over a pymavlink connection.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

from links.mavlink.connection import StatusTexts, dialect
from links.fence import FenceItem
from links.messages import LandingPoint

ITEM_TIMEOUT_S = 0.4
"""Vehicle: re-request the expected item after this long without it."""
MAX_REREQUESTS = 8
"""Vehicle: give up (ACK timeout) after this many re-requests of one item."""


@dataclass(frozen=True, slots=True)
class Request:
    version: int
    seq: int
    peer: tuple[int, int]


@dataclass(frozen=True, slots=True)
class Complete:
    version: int
    items: tuple[Any, ...]
    peer: tuple[int, int]


@dataclass(frozen=True, slots=True)
class Failed:
    version: int
    result: int
    seq: int
    reason: str
    peer: tuple[int, int]


@dataclass(frozen=True, slots=True)
class AnswerAgain:
    """The ground repeated the last item of a list already answered (our ACK was lost): send
    ``answer`` again, what the owner passed to :meth:`ListReceiver.answered`."""

    answer: Any
    peer: tuple[int, int]


Action = Request | Complete | Failed | AnswerAgain


@dataclass
class _Transfer:
    version: int
    count: int
    peer: tuple[int, int]
    items: list[Any] = field(default_factory=list)
    last_activity_s: float = 0.0
    rerequests: int = 0


class ListReceiver:
    """Vehicle end of one list transfer (pure: time comes in as ``now_s``, monotonic seconds)."""

    def __init__(self, max_items: int, item_timeout_s: float = ITEM_TIMEOUT_S,
                 max_rerequests: int = MAX_REREQUESTS) -> None:
        self.max_items = max_items
        self.item_timeout_s = item_timeout_s
        self.max_rerequests = max_rerequests
        self._active: _Transfer | None = None
        self._last: tuple[int, tuple[int, int], int] | None = None
        """The last completed list: (version, peer, its last item's seq)."""
        self._answer: Any = None
        """The owner's answer to it (:meth:`answered`)."""

    def answered(self, answer: Any) -> None:
        """The owner's answer (its ACK) to the last Complete, sent again on a repeated last item."""
        self._answer = answer

    def on_count(self, now_s: float, version: int, count: int, peer: tuple[int, int]) -> list[Action]:
        t = self._active
        if t is not None and (t.version, t.count, t.peer) == (version, count, peer):
            # the ground repeated COUNT: our first request was lost
            t.last_activity_s = now_s
            return [Request(version, len(t.items), peer)]
        if t is not None and t.peer == peer:
            t = self._active = None  # the same ground starts another list: the one in progress is dropped
        if t is not None and now_s - t.last_activity_s < self.item_timeout_s * self.max_rerequests:
            return [Failed(version, dialect.WIND_TABLE_ERROR_BUSY, 0, "another upload is in progress", peer)]
        if count == 0 or count > self.max_items:
            self._active = None
            return [Failed(version, dialect.WIND_TABLE_ERROR_COUNT, count,
                           f"count {count} outside 1..{self.max_items}", peer)]
        self._active = _Transfer(version, count, peer, last_activity_s=now_s)
        return [Request(version, 0, peer)]

    def on_item(self, now_s: float, version: int, seq: int, item: Any, peer: tuple[int, int]) -> list[Action]:
        t = self._active
        if t is None or t.version != version or t.peer != peer:
            if self._answer is not None and self._last == (version, peer, seq):
                return [AnswerAgain(self._answer, peer)]
            return []
        expected = len(t.items)
        t.last_activity_s = now_s
        if seq != expected:
            # out of sequence (a lost or duplicated item): ask again for the one we need
            return [Request(version, expected, peer)]
        t.items.append(item)
        t.rerequests = 0
        if len(t.items) < t.count:
            return [Request(version, len(t.items), peer)]
        self._active = None
        self._last, self._answer = (version, peer, seq), None
        return [Complete(version, tuple(t.items), peer)]

    def tick(self, now_s: float) -> list[Action]:
        t = self._active
        if t is None or now_s - t.last_activity_s < self.item_timeout_s:
            return []
        if t.rerequests >= self.max_rerequests:
            self._active = None
            return [Failed(t.version, dialect.WIND_TABLE_ERROR_TIMEOUT, len(t.items),
                           f"no item {len(t.items)} after {t.rerequests} requests", t.peer)]
        t.rerequests += 1
        t.last_activity_s = now_s
        return [Request(t.version, len(t.items), t.peer)]


# ---------------------------------------------------------------- ground end


class ListKind(Protocol):
    """How one list maps onto MAVLink messages (wind table or mission)."""

    name: str

    def send_count(self, conn, target: tuple[int, int], version: int, count: int) -> None: ...
    def send_item(self, conn, target: tuple[int, int], version: int, seq: int, item: Any) -> None: ...
    def reply(self, msg, version: int) -> tuple[str, int, int] | None:
        """('request', seq, 0) or ('ack', result, seq) for a reply to this upload, else None."""
        ...


class WindTableKind:
    name = "wind table"
    accepted = dialect.WIND_TABLE_ACCEPTED

    def send_count(self, conn, target, version, count):
        conn.mav.wind_table_count_send(target[0], target[1], version, count)

    def send_item(self, conn, target, version, seq, item):
        conn.mav.wind_table_item_send(target[0], target[1], version, seq,
                                      item.altitude_m, item.wind_north_mps, item.wind_east_mps)

    def reply(self, msg, version):
        kind = msg.get_type()
        if kind == "WIND_TABLE_REQUEST" and msg.version == version:
            return ("request", msg.seq, 0)
        if kind == "WIND_TABLE_ACK" and msg.version == version:
            return ("ack", msg.result, msg.seq)
        return None


class MissionKind:
    """The landing point as a one-item mission: MAV_CMD_NAV_LAND, param4 = approach heading."""

    name = "landing point"
    accepted = dialect.MAV_MISSION_ACCEPTED
    mission_type = dialect.MAV_MISSION_TYPE_MISSION

    def send_count(self, conn, target, version, count):
        conn.mav.mission_count_send(target[0], target[1], count, self.mission_type)

    def send_item(self, conn, target, version, seq, item: LandingPoint):
        conn.mav.mission_item_int_send(
            target[0], target[1], seq, dialect.MAV_FRAME_GLOBAL_INT, dialect.MAV_CMD_NAV_LAND,
            0, 1, 0.0, 0.0, 0.0, float(item.approach_heading_deg),
            int(round(item.lat_deg * 1e7)), int(round(item.lon_deg * 1e7)), float(item.alt_m),
            self.mission_type)

    def reply(self, msg, version):
        kind = msg.get_type()
        if getattr(msg, "mission_type", None) != self.mission_type:
            return None
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return ("request", msg.seq, 0)
        if kind == "MISSION_ACK":
            return ("ack", msg.type, 0)
        return None


class FenceKind(MissionKind):
    """The no-fly zones as a fence list: one MISSION_ITEM_INT per polygon vertex (links/fence.py)."""

    name = "fence"
    mission_type = dialect.MAV_MISSION_TYPE_FENCE

    def send_item(self, conn, target, version, seq, item: FenceItem):
        conn.mav.mission_item_int_send(
            target[0], target[1], seq, item.frame, item.command, 0, 1, float(item.vertex_count), 0.0, 0.0, 0.0,
            item.lat_e7, item.lon_e7, 0.0, self.mission_type)


class UploadError(RuntimeError):
    """The upload failed; the message is for the operator."""


@dataclass(frozen=True, slots=True)
class UploadResult:
    round_trip_s: float
    items_sent: int
    retries: int


def upload(conn, kind: ListKind, target: tuple[int, int], version: int, items: list[Any], *,
           timeout_s: float = 1.0, max_retries: int = 5,
           on_text: Callable[[str], None] | None = None) -> UploadResult:
    """Upload ``items`` and wait for the vehicle's ACK (UploadError on refusal or silence).

    Retries COUNT (or the last item) after ``timeout_s`` of silence, ``max_retries`` times.
    STATUSTEXT from the vehicle is passed to ``on_text`` so refusals reach the operator.
    """
    started = time.monotonic()
    kind.send_count(conn, target, version, len(items))
    last_sent: tuple[str, int] = ("count", 0)
    retries = sent = 0
    deadline = time.monotonic() + timeout_s
    texts: list[str] = []
    joiner = StatusTexts()
    while True:
        msg = conn.recv_match(blocking=True, timeout=0.05)
        if msg is not None:
            if msg.get_type() == "STATUSTEXT":
                if (text := joiner.take(msg)) is not None:
                    texts.append(text)
                    if on_text:
                        on_text(text)
                continue
            if msg.get_type() == "BAD_DATA" and "signature" in str(getattr(msg, "reason", "")).lower():
                texts.append("the vehicle's packets fail our signature check (wrong key?)")
            reply = kind.reply(msg, version)
            if reply is not None:
                deadline = time.monotonic() + timeout_s
                if reply[0] == "request":
                    seq = reply[1]
                    if not 0 <= seq < len(items):
                        raise UploadError(f"{kind.name}: vehicle requested item {seq} of {len(items)}")
                    kind.send_item(conn, target, version, seq, items[seq])
                    last_sent = ("item", seq)
                    sent += 1
                else:
                    result, seq = reply[1], reply[2]
                    if result == kind.accepted:
                        return UploadResult(time.monotonic() - started, sent, retries)
                    versioned = isinstance(kind, WindTableKind)  # MISSION_ACK carries no version and no item
                    enum = "WIND_TABLE_RESULT" if versioned else "MAV_MISSION_RESULT"
                    name = dialect.enums[enum][result].name if result in dialect.enums[enum] else str(result)
                    detail = f": {texts[-1]}" if texts else ""
                    what = f"{kind.name} version {version}" if versioned else kind.name
                    where = f", item {seq}" if versioned else ""
                    raise UploadError(f"{what} refused by the vehicle ({name}{where}){detail}")
        if time.monotonic() > deadline:
            if retries >= max_retries:
                why = f"; the vehicle said: {texts[-1]}" if texts else ""
                raise UploadError(f"{kind.name}: no answer from the vehicle after {retries} retries{why}")
            retries += 1
            if last_sent[0] == "count":
                kind.send_count(conn, target, version, len(items))
            else:
                kind.send_item(conn, target, version, last_sent[1], items[last_sent[1]])
            deadline = time.monotonic() + timeout_s
