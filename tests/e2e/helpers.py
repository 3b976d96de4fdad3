"""Process helpers for the loopback end-to-end tests: start by command line, stop by pid."""

from __future__ import annotations

import atexit
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

from groundstation.launcher import free_port, free_ports, wait_for_tcp  # noqa: F401  (re-exported for the tests)

SESSION_TAG = f"PARAFOIL_TEST_SESSION={uuid.uuid4()}"
"""Every process this test session starts inherits this variable, so leftovers can be found by
it (and processes of another session running on the same machine are not mistaken for ours)."""
BYTECODE_DIR = tempfile.mkdtemp(prefix="parafoil-test-bytecode-")
"""Where the processes of this session keep their compiled modules (removed at the session's
end). A host may set PYTHONDONTWRITEBYTECODE (this one does): then every process the tests
start compiled every module of the project again, the 1.9 MB MAVLink dialect alone in 0.33 s,
and a launched flight spent 2 s of its start in the compiler."""
atexit.register(shutil.rmtree, BYTECODE_DIR, ignore_errors=True)
ENV = dict({name: value for name, value in os.environ.items() if name != "PYTHONDONTWRITEBYTECODE"},
           CI="1", RERUN_ANALYTICS="false", PYTHONUNBUFFERED="1", PYTHONPYCACHEPREFIX=BYTECODE_DIR,
           PARAFOIL_TEST_SESSION=SESSION_TAG.split("=", 1)[1])


def start(argv: list[str], cwd: Path, log_name: str) -> subprocess.Popen:
    """Start a process in its own session, so :func:`stop` stops it with every child it started
    (``python -m rerun`` runs the rerun binary as its child)."""
    log = open(cwd / log_name, "w")
    return subprocess.Popen(argv, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=ENV,
                            start_new_session=True)


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM to the process's group (it and its children), SIGKILL after 5 s."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # whatever of the group is left
    except ProcessLookupError:
        pass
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


def start_fsw_by_hand(cwd: Path, *extra: str) -> tuple[subprocess.Popen, subprocess.Popen, int, Path]:
    """The CAN hub and a signed flight software started as the README's "by hand" section does
    (``extra``: more fsw arguments): (hub, fsw, the fsw's ground UDP port, the key file). Stop
    both with :func:`stop`; ``start(fsw.args, ...)`` starts the same flight software again."""
    from links.can.bus import hub_channel

    hub, hub_port = start_hub(cwd)
    ground, sensors = free_ports(2)
    key = cwd / "k.key"
    if run(gcs("keygen", str(key)), cwd).returncode != 0:
        stop(hub)
        raise RuntimeError("parafoil-gcs keygen failed")
    fsw = start([sys.executable, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{sensors}",
                 "--ground", f"udpin:127.0.0.1:{ground}", "--key", str(key),
                 "--can-channel", hub_channel(hub_port), *extra], cwd, "fsw.log")
    try:
        wait_for_fsw(ground, key, fsw)
    except Exception:
        stop(fsw)
        stop(hub)
        raise
    return hub, fsw, ground, key


FSW_READY_TIMEOUT_S = 60.0
"""How long :func:`wait_for_fsw` waits for the first heartbeat: the start-up (imports, the MAVLink
dialect, the GNC's tables) took up to 5 s beside a busy CI run, longer than the ground CLI's
upload retries, so a test that uploaded at once flaked."""


def wait_for_fsw(ground_port: int, key: Path, fsw: subprocess.Popen, timeout_s: float = FSW_READY_TIMEOUT_S) -> None:
    """Wait, as an operator does before the first upload, for the flight software's first signed
    heartbeat on its ground port (``RuntimeError`` if it exits or stays silent)."""
    from links.mavlink.connection import COMPID_GCS_MONITOR, SYSID_GCS, dialect, open_link, read_key, sign_ground_session

    conn = open_link(f"udpout:127.0.0.1:{ground_port}", SYSID_GCS, COMPID_GCS_MONITOR)
    try:
        sign_ground_session(conn, read_key(key))
        deadline = time.monotonic() + timeout_s
        while True:
            conn.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, dialect.MAV_STATE_ACTIVE)
            if conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2) is not None:
                return
            if fsw.poll() is not None:
                raise RuntimeError(f"the flight software exited at start (code {fsw.returncode})")
            if time.monotonic() > deadline:
                raise RuntimeError(f"no heartbeat from the flight software within {timeout_s:.0f} s")
    finally:
        conn.close()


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


def send_random_sensor_packets(mav, rng, count: int, time_scale_us: float = 1e6) -> None:
    """``count`` sensor messages of random kinds with random, well-formed but wild fields (the
    kind of traffic a broken or hostile peer sends), through the pymavlink sender ``mav``."""
    for _ in range(count):
        v = rng.normal(0.0, 1e3, 12) * rng.choice([1e-3, 1.0, 1e6], 12)
        kind = rng.integers(4)
        t_us = int(abs(v[0]) * time_scale_us)
        if kind == 0:
            mav.attitude_quaternion_send(0, *v[:7])
        elif kind == 1:
            mav.hil_sensor_send(t_us, *v[1:11], 0.0, 0.0, 15.0, 0x1FFF)
        elif kind == 2:
            mav.hil_gps_send(t_us, 3, int(v[1]) % 900_000_000, int(v[2]) % 1_800_000_000, int(v[3]) % 10**7,
                             100, 100, 0, int(v[4]) % 30000, int(v[5]) % 30000, int(v[6]) % 30000, 0, 10)
        else:
            mav.parafoil_radalt_send(t_us, v[1], 1500.0, 1)
