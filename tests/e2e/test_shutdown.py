"""A launch stopped from outside (issue 13, item 5): SIGTERM, SIGHUP or SIGINT sent to the
launcher alone, mid-flight, stops every process it started and says so; SIGKILL, which it
cannot catch, still leaves no process behind (each asked for SIGTERM when its parent dies).
Checked by pid: the processes of this test session that are still there afterwards."""

import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from tests.e2e.helpers import ENV, project_processes, start_hub, stop


def wait_for(predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if (value := predicate()):
            return value
        time.sleep(0.1)
    raise AssertionError(f"no {what} within {timeout_s:.0f} s")


def simulator_running() -> bool:
    for pid in project_processes():
        try:
            if b"simulator.app" in open(f"/proc/{pid}/cmdline", "rb").read():
                return True
        except OSError:
            pass
    return False


# SIGTERM in the default run (issue 13); the other three on demand (-m slow), 5.5 s a launch
ON_DEMAND = pytest.mark.slow


@pytest.mark.parametrize("sig", [signal.SIGTERM, pytest.param(signal.SIGHUP, marks=ON_DEMAND),
                                 pytest.param(signal.SIGINT, marks=ON_DEMAND),
                                 pytest.param(signal.SIGKILL, marks=ON_DEMAND)], ids=lambda s: s.name)
def test_a_launch_stopped_mid_flight_leaves_no_process_behind(tmp_path, sig):
    assert project_processes() == []
    # started as a shell starts a background job: with SIGINT ignored (CI's runner does that too)
    launcher = subprocess.Popen([sys.executable, "-m", "groundstation.cli", "launch", "--realtime", "--scenario", "short",
                                 "--quiet"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                stdin=subprocess.DEVNULL, env=dict(ENV, TMPDIR=str(tmp_path)), start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        wait_for(simulator_running, 60.0, "simulator")
        time.sleep(2.0)  # in flight
        running = project_processes()
        assert len(running) == 3, running  # hub, flight software, simulator
        os.kill(launcher.pid, sig)  # the launcher alone, not its group
        _, err = launcher.communicate(timeout=30)
        left = wait_for(lambda: project_processes() == [] or None, 15.0, "stop of every process")
    finally:
        if launcher.poll() is None:
            os.killpg(launcher.pid, signal.SIGKILL)
            launcher.wait()
        for pid in project_processes():
            os.kill(pid, signal.SIGKILL)
    assert left
    if sig == signal.SIGKILL:
        assert launcher.returncode == -signal.SIGKILL
    else:
        assert launcher.returncode == 128 + sig, err
        assert f"stopped by {sig.name}; the processes it started are stopped" in err
        assert "Traceback" not in err, err


@pytest.mark.parametrize("how", ["end_of_input", "SIGTERM"])
def test_a_held_simulator_stops_before_its_first_frame(tmp_path, how):
    """``--start-on-stdin`` (the launcher's held start): without its start line, at the end of
    input or on SIGTERM, the simulator sends no frame and exits 0 at once."""
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(0.0)
    hub, hub_port = start_hub(tmp_path)
    log = open(tmp_path / "sim.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "simulator.app", "--scenario", "short", "--sensors",
                             f"udpout:127.0.0.1:{listener.getsockname()[1]}", "--can-channel",
                             f"ws://127.0.0.1:{hub_port}/", "--start-on-stdin"], stdin=subprocess.PIPE, stdout=log,
                            stderr=subprocess.STDOUT, env=ENV, start_new_session=True)
    try:
        time.sleep(2.0)  # starting up or held: not flying either way
        assert proc.poll() is None, (tmp_path / "sim.log").read_text()
        if how == "SIGTERM":
            proc.send_signal(signal.SIGTERM)
        else:
            proc.stdin.close()
        assert proc.wait(timeout=5) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        stop(hub)
        log.close()
        with pytest.raises(BlockingIOError):
            listener.recv(4096)  # not one sample sent
        listener.close()
    assert "stopped before the first frame" in (tmp_path / "sim.log").read_text()
