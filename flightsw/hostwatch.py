"""Host watch: a tiny separate process that notices when the machine itself stops running.

On a virtual machine the host can pause every vCPU for tens to hundreds of milliseconds. A
frame caught by such a pause runs long on the wall clock although the flight software did
nothing wrong, and on such a VM even the thread's CPU clock keeps counting through the pause.
The watch is a second process that sleeps ``TICK_S`` and reports every wake-up later than
``GAP_MIN_S`` (end time on the monotonic clock, gap length) through a pipe. Being a separate
process it does not share the frame's GIL: when the flight software's own code runs long,
the watch (on the other CPU, or scheduled in between: it needs microseconds) keeps ticking;
when the machine stops, it stops too. The executive books a long frame inside which the watch
saw the machine stop as ``host_paused``, not ``over_budget``.

``python -m flightsw.hostwatch FD PARENT_PID`` is the child; it exits when its parent does.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import time
from collections import deque

TICK_S = 0.001
"""Sleep of the watch between two looks at the clock (s)."""
GAP_MIN_S = 0.005
"""A wake-up later than this after the previous one is reported as a machine stop (s)."""
KEEP = 256
"""Stops the parent keeps (the newest)."""
PARENT_CHECK_S = 0.2
_RECORD = struct.Struct("<dd")


def _child(fd: int, parent_pid: int) -> None:
    os.set_blocking(fd, False)
    last = last_parent_check = time.monotonic()
    while True:
        time.sleep(TICK_S)
        now = time.monotonic()
        if now - last > GAP_MIN_S:
            try:
                os.write(fd, _RECORD.pack(now, now - last))
            except BlockingIOError:
                pass  # the parent has not read for a long time: this stop is dropped
            except BrokenPipeError:
                return
        last = now
        if now - last_parent_check > PARENT_CHECK_S:
            last_parent_check = now
            if os.getppid() != parent_pid:
                return


class HostWatch:
    """The parent's side: starts the watch and says how long the machine stopped in a window."""

    def __init__(self) -> None:
        self._read_fd, write_fd = os.pipe()
        os.set_blocking(self._read_fd, False)
        self._proc = subprocess.Popen([sys.executable, "-m", "flightsw.hostwatch", str(write_fd), str(os.getpid())],
                                      pass_fds=(write_fd,), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL)
        os.close(write_fd)
        self._stops: deque[tuple[float, float]] = deque(maxlen=KEEP)
        self._partial = b""

    def _drain(self) -> None:
        while True:
            try:
                data = os.read(self._read_fd, 64 * _RECORD.size)
            except BlockingIOError:
                return
            if not data:
                return
            data = self._partial + data
            whole = len(data) - len(data) % _RECORD.size
            self._stops.extend(_RECORD.iter_unpack(data[:whole]))
            self._partial = data[whole:]

    def stopped_s(self, start: float, end: float) -> float:
        """Seconds of [start, end] (monotonic) in which the watch saw the machine stopped."""
        self._drain()
        return sum(max(0.0, min(end, gap_end) - max(start, gap_end - gap)) for gap_end, gap in self._stops)

    def close(self) -> None:
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        os.close(self._read_fd)


if __name__ == "__main__":
    _child(int(sys.argv[1]), int(sys.argv[2]))
