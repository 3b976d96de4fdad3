"""The in-process link: the sensor link's MAVLink bytes without a socket (fast campaigns).

What the simulator side sends through :attr:`InProcessLink.mav` (the same ``codec.send_*``
calls as over UDP) is packed by pymavlink into datagrams kept in order; :meth:`receive`
parses them one by one on the flight-software side, exactly as
:func:`links.mavlink.connection.recv_datagram` does for a UDP datagram. So an in-process
flight sees the same message contents as the wire, with the same float32 and integer
quantisation, and the same parser.
"""

from __future__ import annotations

from links.mavlink.connection import DatagramSink, dialect, parse_datagram


class InProcessLink:
    """One direction of a MAVLink 2 link, sender ``(source_system, source_component)``."""

    def __init__(self, source_system: int, source_component: int) -> None:
        self._wire = DatagramSink()
        self.mav = dialect.MAVLink(self._wire, source_system, source_component)
        """The sending end: ``codec.send_gps(link.mav, sample)`` and the like."""
        self._rx = dialect.MAVLink(None)
        self._rx.robust_parsing = True

    def write(self, datagram: bytes) -> None:
        """Send raw bytes as one datagram (what ``one_datagram`` and hostile peers do)."""
        self._wire.write(datagram)

    def receive(self) -> list:
        """Every message sent since the last call, parsed datagram by datagram."""
        queue, self._wire.queue = self._wire.queue, []
        return [msg for datagram in queue for msg in parse_datagram(self._rx, datagram)]
