"""Open the CAN bus from python-can configuration (interface + channel).

Default: the python-can-remote hub on loopback, started as
``python -m links.can.hub --port PORT`` (python-can-remote's server on a virtual channel,
127.0.0.1 only) and joined with ``interface="remote"``, ``channel="ws://127.0.0.1:PORT/"``. ``socketcan`` on
``vcan0`` or a real adapter is a configuration change only. udp_multicast is refused: it
leaves the host on these machines.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import urlparse

import can

try:  # python-can-remote's error for a closed websocket (not an OSError)
    from can_remote.websocket import WebsocketClosed
except ImportError:  # pragma: no cover - the remote interface is not installed
    class WebsocketClosed(Exception):  # type: ignore[no-redef]
        pass

BUS_ERRORS = (OSError, can.CanError, WebsocketClosed)
"""What a bus's send, recv or shutdown raises when its hub or device goes away."""
RECONNECT_PERIOD_S = 0.5
"""A lost bus is reopened at most this often (s)."""

DEFAULT_HUB_PORT = 54701
REFUSED_INTERFACES = frozenset({"udp_multicast"})


class CanBusError(RuntimeError):
    """The bus could not be opened; the message says which and why."""


@dataclass(frozen=True, slots=True)
class CanConfig:
    interface: str = "remote"
    channel: str = f"ws://127.0.0.1:{DEFAULT_HUB_PORT}/"

    def __post_init__(self) -> None:
        if self.interface in REFUSED_INTERFACES:
            raise CanBusError(f"CAN interface {self.interface!r} is refused: it sends beyond this host")
        if self.interface == "remote":
            host = urlparse(self.channel if "://" in self.channel else "ws://" + self.channel).hostname
            if host not in ("127.0.0.1", "localhost"):
                raise CanBusError(f"CAN hub {self.channel!r}: host {host!r} is not loopback")


def hub_channel(port: int) -> str:
    return f"ws://127.0.0.1:{port}/"


def open_bus(config: CanConfig) -> can.BusABC:
    """Open the bus; CanBusError with a clear message if the hub or device is not there."""
    try:
        bus = can.Bus(interface=config.interface, channel=config.channel, receive_own_messages=False)
        if config.interface == "remote":
            # one small websocket frame per line command: Nagle would hold each back for an ACK
            bus.socket.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return bus
    except (OSError, can.CanError, Exception) as exc:  # python-can-remote raises plain errors too
        raise CanBusError(f"cannot open CAN bus {config.interface}:{config.channel}: {exc or type(exc).__name__}"
                          " (is the CAN hub running? parafoil-gcs launch starts one)") from None


class ReconnectingBus:
    """A CAN bus that comes back: when a send or a receive fails (the hub stopped, the device
    went away) the bus is dropped, and reopened at most every ``retry_s`` until it opens again.
    Meanwhile sends are dropped (counted in ``lost_sends``) and receives wait out their timeout
    and return None, so neither end of the line commands dies with its hub; whoever reads the
    commands goes to neutral on their absence (the simulator's COMMAND_TIMEOUT_S).

    The first open is :func:`open_bus`'s, errors included (a bus that is not there at start is
    a configuration error). ``say`` reports each loss and recovery (one line each)."""

    def __init__(self, config: CanConfig, say: Callable[[str], None] = lambda text: None,
                 retry_s: float = RECONNECT_PERIOD_S, clock: Callable[[], float] = time.monotonic,
                 opener: Callable[[CanConfig], can.BusABC] = open_bus) -> None:
        self.config, self.say, self.retry_s, self.clock, self.opener = config, say, retry_s, clock, opener
        self._bus: can.BusABC | None = opener(config)
        self._next_try_s = 0.0
        self._lost_at_s = 0.0
        self.lost_sends = 0
        """Frames not sent because the bus was down."""

    def _lose(self, exc: BaseException) -> None:
        bus, self._bus = self._bus, None
        self._lost_at_s = self._next_try_s = self.clock()
        try:
            bus.shutdown()
        except BUS_ERRORS:
            pass
        self.say(f"CAN bus lost ({type(exc).__name__}: {exc}); reconnecting every {self.retry_s:g} s")

    def _ensure(self) -> bool:
        if self._bus is not None:
            return True
        now = self.clock()
        if now < self._next_try_s:
            return False
        self._next_try_s = now + self.retry_s
        try:
            self._bus = self.opener(self.config)
        except CanBusError:
            return False
        self.say(f"CAN bus back after {now - self._lost_at_s:.1f} s")
        return True

    def send(self, msg: can.Message) -> bool:
        """Send ``msg``; False (and counted) if the bus is down."""
        if self._ensure():
            try:
                self._bus.send(msg)
                return True
            except BUS_ERRORS as exc:
                self._lose(exc)
        self.lost_sends += 1
        return False

    def recv(self, timeout: float) -> can.Message | None:
        """The next frame within ``timeout`` s, or None (also while the bus is down: the time is
        waited out, so a caller's loop keeps its pace)."""
        if self._ensure():
            try:
                return self._bus.recv(timeout=timeout)
            except BUS_ERRORS as exc:
                self._lose(exc)
        time.sleep(max(0.0, min(timeout, self._next_try_s - self.clock())))
        return None

    def shutdown(self) -> None:
        if self._bus is not None:
            try:
                self._bus.shutdown()
            except BUS_ERRORS:
                pass
            self._bus = None
