"""MAVLink FTP (FILE_TRANSFER_PROTOCOL), the part the flight software needs: it has no files
to serve, so every request is answered at once with a NAK (pure). A ground station that tries
MAVFTP first (MAVProxy's parameter download, ``ftp list``) then falls back to the message
protocols at once instead of waiting for its FTP time-outs.

Payload layout (https://mavlink.io/en/services/ftp.html): seq uint16, session uint8, opcode
uint8, size uint8, req_opcode uint8, burst_complete uint8, padding uint8, offset uint32, then
up to 239 data bytes.
"""

from __future__ import annotations

import struct

PAYLOAD_BYTES = 251
_HEADER = struct.Struct("<HBBBBBBI")
OP_LIST_DIRECTORY, OP_OPEN_FILE_RO, OP_CREATE_FILE, OP_OPEN_FILE_WO = 3, 4, 6, 11
OP_NAK = 129
ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 7, 10
_NO_SUCH_FILE = (OP_LIST_DIRECTORY, OP_OPEN_FILE_RO, OP_CREATE_FILE, OP_OPEN_FILE_WO)
"""Requests that name a path: "file not found" (there are none); any other: "unknown command"."""


def nak(request: bytes) -> bytes | None:
    """The NAK payload answering a request payload; None for a payload too short to be one
    (or a NAK/ACK itself, which is not answered)."""
    if len(request) < _HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, _offset = _HEADER.unpack_from(request)
    if opcode >= 128:
        return None
    error = ERR_FILE_NOT_FOUND if opcode in _NO_SUCH_FILE else ERR_UNKNOWN_COMMAND
    reply = _HEADER.pack((seq + 1) & 0xFFFF, session, OP_NAK, 1, opcode, 0, 0, 0) + bytes([error])
    return reply.ljust(PAYLOAD_BYTES, b"\0")
