"""Process helpers for the loopback end-to-end tests: start by command line, stop by pid."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import uuid
from pathlib import Path

from groundstation.launcher import free_port, wait_for_tcp  # noqa: F401  (re-exported for the tests)

SESSION_TAG = f"PARAFOIL_TEST_SESSION={uuid.uuid4()}"
"""Every process this test session starts inherits this variable, so leftovers can be found by
it (and processes of another session running on the same machine are not mistaken for ours)."""
ENV = dict(os.environ, CI="1", RERUN_ANALYTICS="false", PYTHONUNBUFFERED="1",
           PARAFOIL_TEST_SESSION=SESSION_TAG.split("=", 1)[1])


def start(argv: list[str], cwd: Path, log_name: str) -> subprocess.Popen:
    log = open(cwd / log_name, "w")
    return subprocess.Popen(argv, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=ENV)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()


def run(argv: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=ENV)


def gcs(*args: str) -> list[str]:
    return [sys.executable, "-m", "groundstation.cli", *args]


def start_hub(cwd: Path) -> tuple[subprocess.Popen, int]:
    port = free_port(socket.SOCK_STREAM)
    proc = start([sys.executable, "-m", "links.can.hub", "--port", str(port)], cwd, "hub.log")
    try:
        wait_for_tcp(port, 15.0, proc, "the CAN hub")
    except Exception:
        stop(proc)
        raise
    return proc, port


def project_processes() -> list[int]:
    """Pids of running processes of this project (hub, fsw, sim) started by this test session."""
    pids = []
    marker = SESSION_TAG.encode()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            environ = (entry / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if marker in environ and any(k in cmd for k in ("-m links.can.hub", "-m flightsw.app", "-m simulator.app")):
            pids.append(int(entry.name))
    return pids
