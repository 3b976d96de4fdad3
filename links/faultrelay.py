"""A loopback UDP relay that injects link faults (issue 12, item 1): loss, duplication,
reordering, corruption and latency, per direction, drawn from a seeded generator.

``parafoil-gcs launch`` puts one in a MAVLink link when the scenario's ``[faults.sensor_link]``
or ``[faults.ground_link]`` table asks for it: the sender talks to the relay's port, the relay
to the real one, and what comes back is relayed to the last peer heard (both directions have
their own faults). Nothing in the flight software or the simulator changes. Only 127.0.0.1.

:class:`FaultPlan` is the pure part (a datagram in, the datagrams to send and when out);
:class:`UdpRelay` is the socket shell, a daemon thread.
"""

from __future__ import annotations

import heapq
import math
import select
import socket
import threading
import time
from dataclasses import dataclass, fields

import numpy as np

FAULT_NAMES = ("loss", "duplicate", "reorder", "corrupt", "latency_s")
LATENCY_MAX_S = 5.0


class FaultError(ValueError):
    """A fault setting out of range; the message names it."""


@dataclass(frozen=True, slots=True)
class LinkFaults:
    """What one direction of a link does wrong (probabilities per datagram, 0 to 1)."""

    loss: float = 0.0
    """The datagram is dropped."""
    duplicate: float = 0.0
    """The datagram is sent twice."""
    reorder: float = 0.0
    """The datagram is held back and sent after the next one."""
    corrupt: float = 0.0
    """One byte of the datagram is flipped (the MAVLink CRC then refuses it)."""
    latency_s: float = 0.0
    """Every datagram is delayed by this much (s)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            high = LATENCY_MAX_S if f.name == "latency_s" else 1.0
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not 0.0 <= value <= high:
                raise FaultError(f"{f.name} = {value!r} is outside [0, {high:g}]")

    @property
    def any(self) -> bool:
        return any(getattr(self, f.name) for f in fields(self))


NO_FAULTS = LinkFaults()


class FaultPlan:
    """Which datagrams go, when, and what they carry: one direction of a link, seeded."""

    def __init__(self, faults: LinkFaults, rng: np.random.Generator) -> None:
        self.faults, self.rng = faults, rng
        self._held: bytes | None = None
        self.counts = dict.fromkeys(("in", "out", "lost", "duplicated", "reordered", "corrupted"), 0)

    def apply(self, datagram: bytes, now_s: float) -> list[tuple[float, bytes]]:
        """The (send time s, bytes) pairs for ``datagram`` received at ``now_s``."""
        f, draw = self.faults, self.rng.random(4)
        self.counts["in"] += 1
        if draw[0] < f.loss:
            self.counts["lost"] += 1
            return []
        data = bytearray(datagram)
        if draw[1] < f.corrupt and data:
            self.counts["corrupted"] += 1
            k = int(self.rng.integers(len(data)))
            data[k] ^= 1 << int(self.rng.integers(8))
        out = [bytes(data)] * (2 if draw[2] < f.duplicate else 1)
        self.counts["duplicated"] += len(out) - 1
        if self._held is not None:  # the one held back goes after this one
            out.append(self._held)
            self._held = None
        elif draw[3] < f.reorder:
            self.counts["reordered"] += 1
            self._held, out = out[-1], out[:-1]
        self.counts["out"] += len(out)
        return [(now_s + f.latency_s, d) for d in out]


class UdpRelay(threading.Thread):
    """Relay datagrams arriving at 127.0.0.1:``listen_port`` to 127.0.0.1:``target_port``
    through ``forward``'s faults, and what comes back through ``back``'s. Each sender gets a
    socket of its own towards the target (as a NAT would), so the target answers each one
    apart: a ground link keeps its several ground stations."""

    def __init__(self, listen_port: int, target_port: int, forward: LinkFaults, back: LinkFaults,
                 seed: int) -> None:
        super().__init__(daemon=True, name=f"relay {listen_port}->{target_port}")
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
        self.forward, self.back = FaultPlan(forward, rngs[0]), FaultPlan(back, rngs[1])
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", listen_port))
        self.target = ("127.0.0.1", target_port)
        self._rear: dict[tuple[str, int], socket.socket] = {}
        """Sender address -> its socket towards the target."""
        self._peer_of: dict[socket.socket, tuple[str, int]] = {}
        self._queue: list[tuple[float, int, socket.socket, tuple[str, int], bytes]] = []
        self._order = 0
        self._stopping = threading.Event()

    def _rear_for(self, addr: tuple[str, int]) -> socket.socket:
        sock = self._rear.get(addr)
        if sock is None:
            sock = self._rear[addr] = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1", 0))
            self._peer_of[sock] = addr
        return sock

    def _schedule(self, plan: FaultPlan, data: bytes, sock: socket.socket, to) -> None:
        for at, out in plan.apply(data, time.monotonic()):
            heapq.heappush(self._queue, (at, self._order, sock, to, out))
            self._order += 1

    def run(self) -> None:
        while not self._stopping.is_set():
            wait = 0.05 if not self._queue else max(0.0, min(0.05, self._queue[0][0] - time.monotonic()))
            readable, _, _ = select.select([self.front, *self._rear.values()], [], [], wait)
            for sock in readable:
                try:
                    data, addr = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self.front:
                    self._schedule(self.forward, data, self._rear_for(addr), self.target)
                else:
                    self._schedule(self.back, data, self.front, self._peer_of[sock])
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, sock, to, data = heapq.heappop(self._queue)
                try:
                    sock.sendto(data, to)
                except OSError:  # the other end is not there (yet): a loss like any other
                    pass

    def stop(self) -> None:
        self._stopping.set()
        self.join(timeout=2.0)
        for sock in (self.front, *self._rear.values()):
            sock.close()
