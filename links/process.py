"""What every process of the stack shares on its command line and at shutdown."""

from __future__ import annotations

import argparse
import ctypes
import os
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


PARENT_PID_ENV = "PARAFOIL_PARENT_PID"
"""Set by ``parafoil-gcs launch`` in the environment of the processes it starts: its pid."""
_PR_SET_PDEATHSIG = 1
"""prctl option (linux/prctl.h): the signal this process gets when its parent dies."""


def stop_with_parent() -> None:
    """A process started by the launcher (``PARENT_PID_ENV`` set) is sent SIGTERM when the
    launcher dies, however it dies, SIGKILL included (Linux ``PR_SET_PDEATHSIG``), so that no
    hub, flight software or simulator outlives it; one whose launcher died before the call
    stops at once. Elsewhere (no variable, or no prctl): nothing."""
    parent = os.environ.get(PARENT_PID_ENV)
    if parent is None:
        return
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # not Linux: the launcher's own handlers still stop its processes
        return
    prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if str(os.getppid()) != parent:
        raise SystemExit(f"the launcher (pid {parent}) that started this process is gone")


def stop_on_signals(stop: Callable[[], None]) -> None:
    """Call ``stop`` on SIGTERM and SIGINT (the loops then end cleanly and close their links)."""
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda signum, frame: stop())
