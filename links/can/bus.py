"""Open the CAN bus from python-can configuration (interface + channel).

Default: the python-can-remote hub on loopback, started as
``python -m links.can.hub --port PORT`` (python-can-remote's server on a virtual channel,
127.0.0.1 only) and joined with ``interface="remote"``, ``channel="ws://127.0.0.1:PORT/"``. ``socketcan`` on
``vcan0`` or a real adapter is a configuration change only. udp_multicast is refused: it
leaves the host on these machines.
"""

from __future__ import annotations

import socket
from dataclasses import dataclass
from urllib.parse import urlparse

import can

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
