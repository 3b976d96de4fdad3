"""What every process of the stack shares on its command line and at shutdown."""

from __future__ import annotations

import argparse
import signal
import uuid
from typing import Callable

from links.can.bus import DEFAULT_HUB_PORT, hub_channel


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer of at least ``minimum`` (0: "non-negative", 1: "positive"),
    refused with the text given."""
    what = {0: "a non-negative integer", 1: "a positive integer"}.get(minimum, f"an integer >= {minimum}")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, got {value}")
        return value

    return parse


def add_bus_and_recording_arguments(parser: argparse.ArgumentParser, peer: str) -> None:
    """--can-interface/--can-channel (python-can configuration) and the rerun options."""
    parser.add_argument("--can-interface", default="remote", help="python-can interface (default %(default)s)")
    parser.add_argument("--can-channel", default=hub_channel(DEFAULT_HUB_PORT), help="python-can channel (default %(default)s)")
    parser.add_argument("--rrd", help="save this process's rerun log to this file")
    parser.add_argument("--rerun-connect", help="stream to a rerun viewer at this 127.0.0.1 gRPC URL")
    parser.add_argument("--recording-id", default=str(uuid.uuid4()), help=f"rerun recording id shared with the {peer}")


def stop_on_signals(stop: Callable[[], None]) -> None:
    """Call ``stop`` on SIGTERM and SIGINT (the loops then end cleanly and close their links)."""
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda signum, frame: stop())
