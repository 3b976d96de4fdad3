"""The line-command CAN frame: DBC (cantools) encoding with AUTOSAR E2E profile 2 protection.

One frame per 25 Hz PGNC frame, flight software to the winches (links/can/parafoil.dbc).
The sender puts the rolling counter and the CRC; the receiver drops frames with a bad CRC
and frames whose counter repeats or jumps too far (stale), and counts each kind. Only an
accepted frame moves the receiver's counter on, so a repeated or replayed frame changes
nothing; after a gap of lost frames, two frames in sequence resynchronise it (like the
AUTOSAR E2E profile 2 state machine's SyncCounter). A sender that repeats a command (the
lockstep answer to a re-sent sample) sends it with a new counter.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import can
import cantools
from cantools.autosar.end_to_end import compute_profile2_crc

from links.deflection import LineDeflection

DBC_PATH = Path(__file__).resolve().parent / "parafoil.dbc"
DATABASE = cantools.database.load_file(DBC_PATH)
LINE_COMMAND = DATABASE.get_message_by_name("LINE_COMMAND")

DATA_ID_LIST = tuple(0x50 + 3 * i for i in range(16))
"""E2E profile 2 data ids, one per counter value (project constants, both ends)."""
COUNTER_MODULO = 16
MAX_DELTA_COUNTER = 3
"""Largest counter step still accepted (up to two lost frames in between)."""
FRAME_TAG_MODULO = 65536
"""Range of the FRAME_TAG field: the frame index (links/timebase.frame_index) modulo this."""


@dataclass(frozen=True, slots=True)
class LineCommandFrame:
    """Decoded LINE_COMMAND: lines as fractions of maximum stroke, E2E counter, frame tag."""

    lines: LineDeflection
    counter: int
    frame_tag: int


def encode(lines: LineDeflection, counter: int, frame_tag: int) -> can.Message:
    """Encode a line command with its E2E counter and CRC into a python-can message."""
    data = bytearray(LINE_COMMAND.encode({
        "CRC": 0,
        "COUNTER": counter % COUNTER_MODULO,
        "LEFT_LINE": round(min(max(lines.left, 0.0), 1.0), 4),
        "RIGHT_LINE": round(min(max(lines.right, 0.0), 1.0), 4),
        "FRAME_TAG": frame_tag % FRAME_TAG_MODULO,
    }, strict=False))  # every field is already within its DBC range (clamped or taken modulo above)
    data[0] = compute_profile2_crc(bytes(data), DATA_ID_LIST[counter % COUNTER_MODULO])
    return can.Message(arbitration_id=LINE_COMMAND.frame_id, data=bytes(data), is_extended_id=False)


class LineCommandSender:
    """Sender-side E2E state (pure): the rolling counter and the last command.

    Every frame, a repeat too, carries the next counter: the receiver refuses a repeated
    counter, so the lockstep answer to a re-sent sample (:meth:`repeat`) must be a new frame."""

    def __init__(self) -> None:
        self.counter = 0
        self.last: tuple[LineDeflection, int] | None = None
        """The last command sent and its frame tag."""

    def frame(self, lines: LineDeflection, tag: int) -> can.Message:
        """The LINE_COMMAND for ``lines`` in the frame tagged ``tag``."""
        msg = encode(lines, self.counter, tag)
        self.counter = (self.counter + 1) % COUNTER_MODULO
        self.last = (lines, tag)
        return msg

    def repeat(self) -> can.Message | None:
        """The last command again, under a new counter (None before the first)."""
        return self.frame(*self.last) if self.last is not None else None


def crc_ok(data: bytes) -> bool:
    if len(data) != LINE_COMMAND.length:
        return False
    return compute_profile2_crc(bytes(data), DATA_ID_LIST[data[1] & 0x0F]) == data[0]


def decode(data: bytes) -> LineCommandFrame:
    """Decode a frame whose CRC has been checked."""
    fields = LINE_COMMAND.decode(bytes(data), decode_choices=False, scaling=True)
    return LineCommandFrame(
        lines=LineDeflection(float(fields["LEFT_LINE"]), float(fields["RIGHT_LINE"])),
        counter=int(fields["COUNTER"]),
        frame_tag=int(fields["FRAME_TAG"]),
    )


class LineCommandReceiver:
    """Receiver-side E2E check (pure): CRC, then counter freshness; counts what it drops."""

    def __init__(self) -> None:
        self.valid = 0
        self.bad_crc = 0
        self.stale = 0
        self._last_counter: int | None = None
        self._resync_counter: int | None = None
        """Counter of the last frame refused for a jump: the next one in sequence after it resyncs."""

    def accept(self, msg: can.Message) -> LineCommandFrame | None:
        """The decoded command if ``msg`` is a valid, fresh LINE_COMMAND, else None."""
        if msg.arbitration_id != LINE_COMMAND.frame_id or msg.is_extended_id:
            return None
        if not crc_ok(msg.data):
            self.bad_crc += 1
            return None
        frame = decode(msg.data)
        last = self._last_counter
        if last is not None:
            delta = (frame.counter - last) % COUNTER_MODULO
            if delta == 0 or delta > MAX_DELTA_COUNTER:
                resync = self._resync_counter
                self._resync_counter = frame.counter if delta != 0 else resync
                if delta == 0 or resync is None or (frame.counter - resync) % COUNTER_MODULO != 1:
                    self.stale += 1  # repeated, replayed or out of sequence: nothing moves on
                    return None
        self._last_counter, self._resync_counter = frame.counter, None
        self.valid += 1
        return frame
