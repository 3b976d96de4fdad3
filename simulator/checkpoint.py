"""The simulator's checkpoint: the world of the frame about to be sent, kept so that a simulator
killed mid-flight and started again (``--state-dir``) goes on from where it was.

The checkpoint is written before each frame's samples go out, so the flight software has seen
at most that frame: the restarted simulator sends it again, which the flight software takes as
the lockstep re-send it already answers (``Verdict.REPEAT``). Everything that decides what
comes next is in it: the world (vehicle state, winches, time, the random generators of the
sensors and the gusts), the CAN receiver's E2E state, the command in force and the
``[faults.can]`` generator. A lockstep flight with a restart is therefore the flight without
one, bit for bit.

Cost: about 50 us a frame. The checkpoint is a pickle of the simulator's own objects, the world
without what never changes in flight (``World.dynamic_state``: the restarted simulator builds
the scenario and the vehicle model again from its arguments), about 1.5 kB. numpy's random
generators and small float arrays are pickled by their exact contents (a generator's state
dict, an array's Python floats): their stock reductions take 20 and 8 us each, and the whole
pickle 80-170 us on this host, up to a tenth of the simulator's lockstep frame. It is written
with one ``pwrite`` into the older of two slots of one file, each slot with its length and CRC-32. A
process killed during a write spoils only that slot: the other holds the frame before, which
the flight software has answered at most (then it answers it again). The file is not fsynced:
it survives the process, not the machine, which is what a restart of the process needs.

A pickle is code: the simulator reads only the checkpoint in its own ``--state-dir``, written
by itself, and one of another flight (another scenario, seed, campaign shot or clock) is
refused by its fingerprint.
"""

from __future__ import annotations

import hashlib
import io
import os
import pickle
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

CHECKPOINT_FILE = "sim_checkpoint.bin"
"""The checkpoint's name in the simulator's ``--state-dir``."""
CHECKPOINT_FORMAT = 1
"""Version of the slots' layout; another one is refused."""
SLOT_BYTES = 1 << 20
"""Room for one slot (header and pickle); the file is sparse, only the written bytes count."""
_HEADER = struct.Struct("<4sHQII")
"""Slot header: magic, format, frame index, payload length (bytes), payload CRC-32."""
_MAGIC = b"PFCK"
_FLOAT_ARRAY_MAX = 64
"""Float arrays up to this many elements are pickled as lists (the world's states and vectors)."""


def _generator(bit_generator: str, state: dict) -> np.random.Generator:
    """A numpy Generator on a ``bit_generator`` (its class name) at ``state``."""
    generator = np.random.Generator(getattr(np.random, bit_generator)())
    generator.bit_generator.state = state
    return generator


def _float_array(values: list) -> np.ndarray:
    return np.array(values, dtype=np.float64)


class _Pickler(pickle.Pickler):
    """The stock pickler, with the cheap exact reductions of the module docstring."""

    def reducer_override(self, obj: Any) -> Any:
        if type(obj) is np.random.Generator:
            bits = obj.bit_generator
            return _generator, (type(bits).__name__, bits.state)
        if type(obj) is np.ndarray and obj.dtype == np.float64 and obj.ndim == 1 and obj.size <= _FLOAT_ARRAY_MAX:
            return _float_array, (obj.tolist(),)
        return NotImplemented


def dumps(obj: Any) -> bytes:
    """``obj`` pickled as a checkpoint is (:class:`_Pickler`); ``pickle.loads`` reads it back."""
    out = io.BytesIO()
    _Pickler(out, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return out.getvalue()


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed; the message names the file and why."""


def fingerprint(*parts: Any) -> str:
    """A digest of what makes a flight this flight (scenario text, seed, shot, clock)."""
    return hashlib.sha256(repr(parts).encode()).hexdigest()


class Checkpoint:
    """One flight's checkpoint (``state_dir / CHECKPOINT_FILE``); ``flight``: its :func:`fingerprint`."""

    def __init__(self, state_dir: Path, flight: str) -> None:
        self.path = state_dir / CHECKPOINT_FILE
        self.flight = flight
        self._fd: int | None = None
        self._next_slot = 0

    def save(self, frame: int, state: dict[str, Any]) -> None:
        """Keep ``state`` as the checkpoint of frame ``frame`` (in the older slot)."""
        payload = dumps((self.flight, state))
        if _HEADER.size + len(payload) > SLOT_BYTES:
            raise CheckpointError(f"{self.path}: a checkpoint of {len(payload)} bytes does not fit a slot")
        if self._fd is None:
            self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
        header = _HEADER.pack(_MAGIC, CHECKPOINT_FORMAT, frame, len(payload), zlib.crc32(payload))
        os.pwrite(self._fd, header + payload, self._next_slot * SLOT_BYTES)
        self._next_slot ^= 1

    def load(self) -> dict[str, Any] | None:
        """The state of the newest whole slot; None if there is no checkpoint. CheckpointError for a file that is not a checkpoint of
        this flight, or with no whole slot."""
        try:
            blob = self.path.read_bytes()
        except FileNotFoundError:
            return None
        slots = []
        for slot in (0, 1):
            at = slot * SLOT_BYTES
            if len(blob) < at + _HEADER.size:
                continue
            magic, fmt, frame, length, crc = _HEADER.unpack_from(blob, at)
            payload = blob[at + _HEADER.size:at + _HEADER.size + length]
            if magic == _MAGIC and fmt == CHECKPOINT_FORMAT and len(payload) == length and zlib.crc32(payload) == crc:
                slots.append((frame, slot, payload))
        if not slots:
            raise CheckpointError(f"{self.path}: no whole checkpoint in it (format {CHECKPOINT_FORMAT} expected); "
                                  "remove it to start the flight from its beginning")
        frame, slot, payload = max(slots)
        flight, state = pickle.loads(payload)
        if flight != self.flight:
            raise CheckpointError(f"{self.path}: the checkpoint of another flight (scenario, seed, shot or clock "
                                  "differ); remove it or use another --state-dir")
        self._next_slot = slot ^ 1  # the older one is written next
        return state

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def clear(self) -> None:
        """The flight is over: nothing to resume."""
        self.close()
        self.path.unlink(missing_ok=True)
