"""MAVLink connections for the project's dialect: URL strings, loopback policy, signing.

Every process opens its links here, by pymavlink URL strings such as
``udpin:127.0.0.1:14600`` (bind and listen; replies go to every peer heard) or
``udpout:127.0.0.1:14600`` (send to a listener). Only loopback addresses are accepted:
on the test machines any other address leaves the host.

Signing (MAVLink 2, pymavlink ``setup_signing``): the ground link of the flight software
accepts only packets signed with the shared 32-byte key, except HEARTBEAT so that a
ground station without the key still shows up; refusals are counted by kind.
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import os
import secrets
import socket
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402
import pymavlink.dialects.v20 as _v20  # noqa: E402

from links.mavlink import parafoil as dialect  # noqa: E402

# Register the generated module where pymavlink looks for dialects, then select it.
sys.modules["pymavlink.dialects.v20.parafoil"] = dialect
_v20.parafoil = dialect
mavutil.set_dialect("parafoil")

LOOPBACK_HOSTS = ("127.0.0.1", "localhost")
KEY_BYTES = 32

SYSID_VEHICLE = 1
COMPID_FSW = dialect.MAV_COMP_ID_AUTOPILOT1
SYSID_SIMULATOR = 2
COMPID_SIMULATOR = dialect.MAV_COMP_ID_SYSTEM_CONTROL
SYSID_GCS = 255
COMPID_GCS_LAUNCHER = dialect.MAV_COMP_ID_MISSIONPLANNER
COMPID_GCS_UPLOADER = dialect.MAV_COMP_ID_ONBOARD_COMPUTER
COMPID_GCS_MONITOR = dialect.MAV_COMP_ID_PATHPLANNER


class LinkError(RuntimeError):
    """A link could not be opened or used; the message says which and why, for the operator."""


@dataclass(frozen=True, slots=True)
class UdpUrl:
    mode: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.mode}:{self.host}:{self.port}"


def parse_url(url: str) -> UdpUrl:
    """Parse and check ``udpin:HOST:PORT`` / ``udpout:HOST:PORT`` with a loopback host."""
    parts = url.split(":")
    if len(parts) != 3 or parts[0] not in ("udpin", "udpout"):
        raise LinkError(f"MAVLink URL {url!r}: expected udpin:127.0.0.1:PORT or udpout:127.0.0.1:PORT")
    mode, host, port_text = parts
    if host not in LOOPBACK_HOSTS:
        raise LinkError(f"MAVLink URL {url!r}: host {host!r} is not loopback; this stack only talks on 127.0.0.1")
    try:
        port = int(port_text)
    except ValueError:
        raise LinkError(f"MAVLink URL {url!r}: port {port_text!r} is not a number") from None
    if not 0 < port < 65536:
        raise LinkError(f"MAVLink URL {url!r}: port {port} out of range")
    return UdpUrl(mode, "127.0.0.1", port)


def open_link(url: str, source_system: int, source_component: int) -> mavutil.mavfile:
    """Open a MAVLink 2 UDP link for the dialect; a clear LinkError if it cannot bind."""
    parsed = parse_url(url)
    try:
        if parsed.mode == "udpin":
            _probe_bind(parsed)
        conn = mavutil.mavlink_connection(str(parsed), source_system=source_system,
                                          source_component=source_component, dialect="parafoil")
    except OSError as exc:
        why = "the address is already in use" if exc.errno == errno.EADDRINUSE else exc.strerror
        raise LinkError(f"cannot open {parsed}: {why}") from None
    conn.mav.robust_parsing = True
    return conn


def parse_datagram(mav, data: bytes) -> list:
    """The messages of one datagram, parsed on their own by the parser ``mav``.

    pymavlink parses a UDP link as one byte stream, so the tail of a truncated datagram would
    swallow the start of the next one. Here the parser starts empty for each datagram, and
    whatever it leaves unparsed is dropped and reported as one BAD_DATA message: a bad
    datagram cannot eat a good one. Signature checks apply as with ``recv_match``."""
    _reset_parser(mav)
    messages = []
    chunk = data
    while (msg := mav.parse_char(chunk)) is not None:
        chunk = b""
        messages.append(msg)
    if mav.buf_len() > 0:
        messages.append(dialect.MAVLink_bad_data(bytearray(mav.buf[mav.buf_index:]), "truncated datagram"))
    _reset_parser(mav)
    return messages


def recv_datagram(conn: mavutil.mavfile, bookkeeping: bool = True) -> list | None:
    """The messages of the next queued UDP datagram of ``conn`` (:func:`parse_datagram`); None when
    no datagram is queued. ``bookkeeping``: pymavlink's per-link records (``post_message``: last
    message of each type, sequence losses), which a link that only feeds the intake can skip."""
    data = conn.recv()
    if not data:
        return None
    messages = parse_datagram(conn.mav, data)
    if bookkeeping:
        for msg in messages:
            conn.post_message(msg)
    return messages


class DatagramSink:
    """File-like sink of pymavlink's writes, one write a datagram: stands in for a link's file
    while :func:`one_datagram` gathers packets, and is the wire of links.inprocess."""

    def __init__(self) -> None:
        self.queue: list[bytes] = []

    def write(self, buf) -> None:
        self.queue.append(bytes(buf))


@contextmanager
def one_datagram(link):
    """Send every message sent inside the block in one UDP datagram (MAVLink packets back to
    back, as MAVLink over UDP allows): one frame's samples wake the receiver once, not once
    per message. ``link`` is a pymavlink connection or an in-process link (``.mav``, ``.write``)."""
    mav = link.mav
    saved, collect = mav.file, DatagramSink()
    mav.file = collect
    try:
        yield
    finally:
        mav.file = saved
        if collect.queue:
            link.write(b"".join(collect.queue))


def _reset_parser(mav) -> None:
    mav.buf = bytearray()
    mav.buf_index = 0
    mav.expected_length = dialect.HEADER_LEN_V1 + 2
    mav.have_prefix_error = False


def _probe_bind(parsed: UdpUrl) -> None:
    """Bind once without SO_REUSEADDR: pymavlink sets it, and on Linux two UDP sockets with
    it may share a port silently, so a second process would steal packets instead of failing."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.bind((parsed.host, parsed.port))
    finally:
        probe.close()


def generate_key() -> bytes:
    return secrets.token_bytes(KEY_BYTES)


class StatusTexts:
    """Whole operator texts out of STATUSTEXT messages: a message of its own (``id`` 0), or the
    chunks of a MAVLink 2 chunked text (one ``id``, ``chunk_seq`` 0, 1, ..., the last one
    shorter than 50 characters), joined when the last comes (a lost chunk shows as " ... ")."""

    CHUNK_CHARS = 50
    PENDING_MAX = 16
    """Texts being gathered at most (the oldest is dropped): a lost last chunk costs nothing."""

    def __init__(self) -> None:
        self._pending: dict[tuple[int, int, int], dict[int, str]] = {}

    def take(self, msg) -> str | None:
        """The whole text ``msg`` completes, None while chunks are still to come."""
        text_id = getattr(msg, "id", 0) if hasattr(msg, "chunk_seq") else 0
        if not text_id:
            return msg.text
        key = (msg.get_srcSystem(), msg.get_srcComponent(), text_id)
        chunks = self._pending.setdefault(key, {})
        chunks[msg.chunk_seq] = msg.text
        if len(self._pending) > self.PENDING_MAX:
            self._pending.pop(next(iter(self._pending)))
        if len(msg.text) >= self.CHUNK_CHARS:
            return None
        self._pending.pop(key, None)
        out, expected = "", 0
        for seq in sorted(chunks):
            out += (" ... " if seq != expected else "") + chunks[seq]
            expected = seq + 1
        return out


def passphrase_key(passphrase: str) -> bytes:
    """The signing key of a passphrase as MAVProxy (``signing key PASSPHRASE``) and
    QGroundControl derive it: SHA-256 of its ASCII bytes. ValueError for an empty one or one
    that is not ASCII (those tools could not type it)."""
    if not passphrase:
        raise ValueError("the passphrase is empty")
    try:
        data = passphrase.encode("ascii")
    except UnicodeEncodeError:
        raise ValueError("the passphrase must be ASCII (as MAVProxy and QGroundControl encode it)") from None
    return hashlib.sha256(data).digest()


def write_key(path: Path, key: bytes) -> None:
    """Write a signing key as 64 hex characters, readable by the owner only."""
    path = Path(path)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as fh:
        fh.write(key.hex() + "\n")


def read_key(path: Path) -> bytes:
    """Read a key file written by ``write_key``; LinkError naming the file if malformed."""
    path = Path(path)
    try:
        text = path.read_text().strip()
    except OSError as exc:
        raise LinkError(f"signing key {path}: {exc.strerror}") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise LinkError(f"signing key {path}: not a hex string") from None
    if len(key) != KEY_BYTES:
        raise LinkError(f"signing key {path}: {len(key)} bytes, expected {KEY_BYTES}")
    return key


SIGNING_EPOCH_UNIX_S = 1420070400
"""MAVLink signing timestamps count 10 us units from 2015-01-01 00:00 UTC (the signing spec)."""
SIGNING_TICKS_PER_S = 100_000
SIGNING_WINDOW_S = 60.0
"""The signing spec's window (s): a new stream may start at most this far behind the vehicle's
clock; the vehicle also refuses any timestamp more than this far ahead of it."""
_WINDOW_TICKS = int(SIGNING_WINDOW_S * SIGNING_TICKS_PER_S)
GROUND_REFUSAL_REASONS = ("unsigned", "wrong_key", "stale", "future")
"""Why a ground packet was refused: no signature; a signature not made with the key; a signed
timestamp not after its stream's last (a replay) or a new stream starting over a minute behind
the clock; a timestamp over a minute ahead of the clock."""


def signing_timestamp(unix_s: float) -> int:
    """The MAVLink signing timestamp (10 us units since 2015-01-01) of a Unix time (s)."""
    return int((max(unix_s, SIGNING_EPOCH_UNIX_S) - SIGNING_EPOCH_UNIX_S) * SIGNING_TICKS_PER_S)


def fresh_link_id() -> int:
    """A random signing link id (1-255) for one ground session, so that each session signs on a
    stream of its own (a stream is link id, system, component)."""
    return 1 + secrets.randbelow(255)


def sign_ground_session(conn: mavutil.mavfile, key: bytes) -> None:
    """Sign everything ``conn`` (a ground tool's link) sends with ``key``, on a fresh stream
    (:func:`fresh_link_id`) stamped from the wall clock."""
    conn.setup_signing(key, sign_outgoing=True, link_id=fresh_link_id())


class SignedGroundLink:
    """Signing policy of the flight software's ground link, with refusal counters by reason.

    Signed packets with the right key pass; HEARTBEAT passes unsigned (presence only, it
    commands nothing); everything else is refused and counted in ``refused`` by reason
    (:data:`GROUND_REFUSAL_REASONS`). ``last_refusal`` names the last refused message for operators.

    The signature is checked before its timestamp is looked at, and a timestamp is adopted
    only from a packet whose signature verifies and that is within :data:`SIGNING_WINDOW_S`
    ahead of the vehicle's clock (``clock``, Unix s): pymavlink 2.4's own check stores a
    stream's timestamp first and keeps the largest timestamp it ever saw, so one forged packet
    could lock a stream out and one keyed far-future packet could lock out every new one.
    """

    ALLOWED_UNSIGNED = frozenset({dialect.MAVLINK_MSG_ID_HEARTBEAT, dialect.MAVLINK_MSG_ID_RADIO_STATUS})

    def __init__(self, conn: mavutil.mavfile, key: bytes, clock: Callable[[], float] = time.time) -> None:
        self.refused = dict.fromkeys(GROUND_REFUSAL_REASONS, 0)
        self.last_refusal = ""
        self._key = key
        self._clock = clock
        self._reason: str | None = None
        """Why the signed packet being decoded failed (None: it had no signature)."""
        conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=self._allow_unsigned,
                           initial_timestamp=signing_timestamp(clock()))
        self._signing = conn.mav.signing
        conn.mav.check_signature = self.check_signature  # the instance's, in place of pymavlink's

    def rotate(self, key: bytes) -> None:
        """Sign and check with ``key`` from now on (a signed SETUP_SIGNING, or the store's key at
        start); the streams' timestamps are kept, so no old packet becomes new."""
        if len(key) != KEY_BYTES or not any(key):
            raise LinkError(f"a signing key is {KEY_BYTES} bytes, not all zero")
        self._key = key
        self._signing.secret_key = key

    @property
    def key(self) -> bytes:
        return self._key

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())

    def check_signature(self, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        """True if the signed packet ``msgbuf`` is to be accepted (then its stream's timestamp
        is adopted); else False, with the reason kept for :meth:`_allow_unsigned`."""
        link_id = msgbuf[-13]
        timestamp = int.from_bytes(msgbuf[-12:-6], "little")
        digest = hashlib.sha256(self._key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            self._reason = "wrong_key"
            return False
        now = signing_timestamp(self._clock())
        if timestamp > now + _WINDOW_TICKS:
            self._reason = "future"
            return False
        stream = (link_id, src_system, src_component)
        last = self._signing.stream_timestamps.get(stream)
        if (timestamp <= last) if last is not None else (timestamp + _WINDOW_TICKS < now):
            self._reason = "stale"
            return False
        self._signing.stream_timestamps[stream] = timestamp
        self._signing.timestamp = max(self._signing.timestamp, timestamp)
        return True

    def _allow_unsigned(self, mav, msg_id: int) -> bool:
        reason, self._reason = self._reason or "unsigned", None
        if msg_id in self.ALLOWED_UNSIGNED:
            return True
        name = dialect.mavlink_map[msg_id].msgname if msg_id in dialect.mavlink_map else f"id {msg_id}"
        self.refused[reason] += 1
        self.last_refusal = {"unsigned": f"unsigned {name}", "wrong_key": f"{name} with a wrong signature",
                             "stale": f"{name} with an old timestamp", "future": f"{name} timestamped ahead"}[reason]
        return False
