"""Telemetry logs (``.tlog``) of a ground link, as MAVProxy and QGroundControl write them: each
message, received or sent, as an 8-byte big-endian time stamp (us since 1970) and the message's
bytes (its signature included). pymavlink reads them back (``mavutil.mavlink_connection(FILE)``,
``mavlogdump.py FILE``; the project's own messages need the dialect: ``python -m
links.mavlink.logdump FILE``, which is mavlogdump with it)."""

from __future__ import annotations

import struct
import time
from pathlib import Path

_STAMP = struct.Struct(">Q")


class TelemetryLog:
    """The ``.tlog`` of one pymavlink connection: each message it parses (its parser's
    callback: a UDP link's receive bypasses pymavlink's own logfile) and each it sends (its
    send callback), in the order they happen. ``close`` flushes it."""

    def __init__(self, conn, path: str | Path) -> None:
        self.file = open(path, "wb")
        conn.mav.set_callback(self._write)
        conn.mav.set_send_callback(self._write)

    def _write(self, msg) -> None:
        if msg.get_type() != "BAD_DATA":
            self.file.write(_STAMP.pack(int(time.time() * 1e6)) + msg.get_msgbuf())

    def close(self) -> None:
        self.file.close()
