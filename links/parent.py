"""A process started by ``parafoil-gcs launch`` dies with it (standard library only, so that the
CAN hub, which imports nothing else of the project, starts as fast as before)."""

from __future__ import annotations

import ctypes
import os
import signal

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
