"""The simulator's CAN input over the real hub (E2E drops, command timeout to neutral) and
clear failures: a port already bound, a CAN hub that is not there, launch cleaning up."""

import sys
import time

import can

from links.can import codec
from links.can.bus import CanConfig, hub_channel, open_bus
from links.deflection import LineDeflection
from links.mavlink.connection import SYSID_GCS, dialect, open_link
from tests.e2e.helpers import free_port, free_ports, gcs, project_processes, run, start, start_hub, stop


SIM_START_TIMEOUT_S = 60.0


def _latest_state(truth, seconds):
    """The newest PARAFOIL_SIM_STATE after ``seconds`` (waiting longer for one if none came)."""
    end = time.monotonic() + seconds
    last = None
    while time.monotonic() < end or (last is None and time.monotonic() < end + SIM_START_TIMEOUT_S):
        msg = truth.recv_match(type="PARAFOIL_SIM_STATE", blocking=True, timeout=0.05)
        if msg is not None:
            last = msg
    return last


def test_simulator_drops_bad_frames_and_goes_neutral_without_commands(tmp_path):
    hub, hub_port = start_hub(tmp_path)
    truth_port, sensor_port = free_ports(2)
    truth = open_link(f"udpin:127.0.0.1:{truth_port}", SYSID_GCS, 1)
    sim = start([sys.executable, "-m", "simulator.app", "--scenario", "short", "--realtime",
                 "--sensors", f"udpout:127.0.0.1:{sensor_port}", "--truth", f"udpout:127.0.0.1:{truth_port}",
                 "--can-channel", hub_channel(hub_port)], tmp_path, "sim.log")
    bus = None
    try:
        deadline = time.monotonic() + SIM_START_TIMEOUT_S  # a first start compiles the 6DOF kernel
        while True:  # wait until the simulator is flying (past its first integration step)
            msg = truth.recv_match(type="PARAFOIL_SIM_STATE", blocking=True, timeout=0.2)
            if msg is not None and msg.time_usec > 500_000:
                break
            assert time.monotonic() < deadline and sim.poll() is None, (tmp_path / "sim.log").read_text()
        bus = open_bus(CanConfig("remote", hub_channel(hub_port)))
        counter = 0
        for _ in range(25):  # one second of good commands: hard right
            bus.send(codec.encode(LineDeflection(0.0, 0.8), counter, 0))
            counter += 1
            time.sleep(0.04)
        state = _latest_state(truth, 0.3)
        assert state.can_valid >= 20
        assert not state.flags & dialect.PARAFOIL_SIM_FLAG_WINCH_NEUTRAL
        assert state.line_right > 0.3  # the winch followed the command
        good = codec.encode(LineDeflection(0.0, 0.8), counter, 0)
        corrupt = bytearray(good.data)
        corrupt[3] ^= 0x10
        for _ in range(5):
            bus.send(can.Message(arbitration_id=good.arbitration_id, data=bytes(corrupt), is_extended_id=False))
            time.sleep(0.02)
        for _ in range(5):  # the same counter over and over: stale
            bus.send(good)
            time.sleep(0.02)
        state = _latest_state(truth, 1.5)  # no valid command for > 0.5 s
        assert state.can_bad_crc == 5
        assert state.can_stale >= 4
        assert state.flags & dialect.PARAFOIL_SIM_FLAG_WINCH_NEUTRAL
        assert state.line_right < 0.3  # winding back to neutral
    finally:
        if bus is not None:
            bus.shutdown()
        stop(sim)
        stop(hub)
        truth.close()
    assert "winches to neutral" in (tmp_path / "sim.log").read_text()


def test_flight_software_refuses_a_port_in_use_with_a_clear_message(tmp_path):
    hub, hub_port = start_hub(tmp_path)
    port = free_port()
    holder = open_link(f"udpin:127.0.0.1:{port}", SYSID_GCS, 1)
    try:
        result = run([sys.executable, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{port}",
                      "--ground", f"udpin:127.0.0.1:{free_port()}", "--can-channel", hub_channel(hub_port)], tmp_path, 60)
    finally:
        holder.close()
        stop(hub)
    assert result.returncode == 2
    assert "already in use" in result.stderr and "Traceback" not in result.stderr + result.stdout


def test_processes_say_when_the_can_hub_is_not_there(tmp_path):
    channel = hub_channel(free_port())
    sensors, ground = free_ports(2)
    fsw = run([sys.executable, "-m", "flightsw.app", "--sensors", f"udpin:127.0.0.1:{sensors}",
               "--ground", f"udpin:127.0.0.1:{ground}", "--can-channel", channel], tmp_path, 60)
    sim = run([sys.executable, "-m", "simulator.app", "--sensors", f"udpout:127.0.0.1:{free_port()}",
               "--can-channel", channel], tmp_path, 60)
    for result in (fsw, sim):
        assert result.returncode == 2
        assert "is the CAN hub running" in result.stderr and "Traceback" not in result.stderr + result.stdout


def test_launch_cleans_up_after_a_failure(tmp_path):
    port = free_port()
    holder = open_link(f"udpin:127.0.0.1:{port}", SYSID_GCS, 1)  # the flight software cannot bind its ground port
    try:
        result = run(gcs("launch", "--ground-port", str(port), "--quiet"), tmp_path, 120)
    finally:
        holder.close()
    assert result.returncode == 1
    assert "flight software exited at start" in result.stderr and "already in use" in result.stderr
    assert "Traceback" not in result.stderr
    assert project_processes() == []


def test_launch_refuses_an_unknown_scenario(tmp_path):
    result = run(gcs("launch", "--scenario", "no_such_scenario"), tmp_path, 60)
    assert result.returncode == 2
    assert "unknown scenario 'no_such_scenario'" in result.stderr
