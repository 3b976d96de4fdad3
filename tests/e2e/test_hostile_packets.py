"""One bad packet must not end a flight: each case of the onboard-integrity issue, over the real
links (UDP MAVLink to the flight software's sensor port, the real CAN hub), during a lockstep
`parafoil-gcs launch` of the `short` scenario (from 420 m: the packets go in at 275 m, in
TERGUID, and the flight takes seconds, not the default's quarter of a minute). The flight goes
on and lands where the nominal one does, and the refusal is counted in the summary."""

import json
import math
import time

import numpy as np
import pytest

from links.can import codec as can_codec
from links.can.bus import CanConfig, hub_channel, open_bus
from links.mavlink import codec
from links.mavlink.connection import SYSID_GCS, dialect, open_link
from links.messages import ImuSample
from tests.e2e.helpers import free_port, gcs, project_processes, run, send_random_sensor_packets, start, stop

INJECT_BELOW_M = 275.0
"""The packets go in when the vehicle reports this height (m)."""
SAME_LANDING_M = 5.0
SCENARIO = "short"
WATCH_TIMEOUT_S = 240.0


def launch_and_inject(tmp, inject):
    """Launch the SCENARIO flight; when the fsw reports INJECT_BELOW_M, call ``inject(ports, t_s)``
    (``t_s`` the flight time of that telemetry). Returns (summary, injected?)."""
    ports = {"sensor": free_port(), "ground": free_port(), "hub": free_port(__import__("socket").SOCK_STREAM)}
    launch = start(gcs("launch", "--scenario", SCENARIO, "--summary", str(tmp / "summary.json"), "--quiet",
                       "--sensor-port", str(ports["sensor"]), "--ground-port", str(ports["ground"]),
                       "--hub-port", str(ports["hub"])), tmp, "launch.log")
    injected = False
    try:
        watch = open_link(f"udpout:127.0.0.1:{ports['ground']}", SYSID_GCS, 42)
        deadline = time.monotonic() + WATCH_TIMEOUT_S
        last_hb = 0.0
        while not injected and launch.poll() is None and time.monotonic() < deadline:
            if time.monotonic() - last_hb > 0.5:
                watch.mav.heartbeat_send(dialect.MAV_TYPE_GCS, dialect.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                last_hb = time.monotonic()
            msg = watch.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.1)
            if msg is not None and 0 < msg.relative_alt * 1e-3 <= INJECT_BELOW_M:
                inject(ports, msg.time_boot_ms * 1e-3)
                injected = True
        watch.close()
        launch.wait(timeout=WATCH_TIMEOUT_S)
    finally:
        stop(launch)
    assert launch.returncode == 0, (tmp / "launch.log").read_text()[-3000:]
    assert project_processes() == []
    return json.loads((tmp / "summary.json").read_text()), injected


@pytest.fixture(scope="module")
def nominal(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("nominal")
    result = run(gcs("launch", "--scenario", SCENARIO, "--summary", str(tmp / "summary.json"), "--quiet"), tmp)
    assert result.returncode == 0, result.stderr
    return json.loads((tmp / "summary.json").read_text())


def sensor_link(ports):
    return open_link(f"udpout:127.0.0.1:{ports['sensor']}", 2, 1)  # posing as the simulator


def fly_sending(tmp, nominal, send):
    """Fly with ``send(link, t_s)`` on the sensor link at INJECT_BELOW_M; check it landed like
    the nominal flight without a core fault; return the summary."""
    def inject(ports, t_s):
        link = sensor_link(ports)
        try:
            send(link, t_s)
        finally:
            link.close()

    summary, injected = launch_and_inject(tmp, inject)
    assert injected
    assert_lands_like(summary, nominal)
    return summary


def refused(summary, *reasons):
    return sum(summary["integrity"]["refused"][r] for r in reasons)


def assert_lands_like(summary, nominal):
    td, ref = summary["touchdown"], nominal["touchdown"]
    assert td is not None, summary
    assert math.hypot(td["north_m"] - ref["north_m"], td["east_m"] - ref["east_m"]) < SAME_LANDING_M, (td, ref)
    assert summary["integrity"]["core_faults"] == 0


def test_one_radar_sample_of_0_3_m_at_275_m_does_not_latch_the_flare(tmp_path, nominal):
    summary = fly_sending(tmp_path, nominal,
                          lambda link, t_s: link.mav.parafoil_radalt_send(int((t_s + 0.3) * 1e6), 0.3, 1500.0, 1))
    assert refused(summary, "radalt_inconsistent", "time_order", "time_future") >= 1


def test_one_all_nan_attitude_is_refused(tmp_path, nominal):
    summary = fly_sending(tmp_path, nominal,
                          lambda link, t_s: link.mav.attitude_quaternion_send(int(t_s * 1e3), *([math.nan] * 7)))
    assert refused(summary, "non_finite") >= 1


def test_random_but_well_formed_sensor_fields_are_refused(tmp_path, nominal):
    rng = np.random.default_rng(11)
    summary = fly_sending(tmp_path, nominal, lambda link, t_s: send_random_sensor_packets(link.mav, rng, 60))
    assert sum(summary["integrity"]["refused"].values()) >= 20


def test_one_sensor_sample_from_the_future_does_not_freeze_lockstep(tmp_path, nominal):
    def send(link, t_s):
        sample = ImuSample(t_s + 1e6, (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 1000.0)
        codec.send_imu(link.mav, sample, 0)

    summary = fly_sending(tmp_path, nominal, send)
    assert refused(summary, "time_future") >= 1


def test_truncated_datagrams_and_garbage_do_not_eat_good_messages(tmp_path, nominal):
    def inject(ports, t_s):
        link = sensor_link(ports)
        packet = link.mav.parafoil_radalt_encode(int(t_s * 1e6), 0.3, 1500.0, 1).pack(link.mav)
        for datagram in (packet[:7], b"\xfd\x09\x00", packet[:-2], b"\x00" * 40, bytes(range(256))):
            link.port.sendto(datagram, ("127.0.0.1", ports["sensor"]))
        link.close()

    summary, injected = launch_and_inject(tmp_path, inject)
    assert injected
    assert summary["touchdown"] == nominal["touchdown"]  # nothing good was lost: the same flight
    assert summary["integrity"]["bad_datagrams"] >= 3


def test_a_duplicated_and_a_replayed_can_frame_do_not_deadlock_lockstep(tmp_path, nominal):
    def inject(ports, t_s):
        bus = open_bus(CanConfig("remote", hub_channel(ports["hub"])))
        try:
            frames = []
            end = time.monotonic() + 2.0
            while len(frames) < 30 and time.monotonic() < end:
                msg = bus.recv(timeout=0.2)
                if msg is not None and msg.arbitration_id == can_codec.LINE_COMMAND.frame_id:
                    frames.append(msg)
            assert len(frames) >= 10, "no line commands seen on the hub"
            bus.send(frames[-1])  # the newest again: a duplicate
            bus.send(frames[0])   # an old one: a replay (its counter is out of sequence)
            bus.send(frames[-1])
        finally:
            bus.shutdown()

    summary, injected = launch_and_inject(tmp_path, inject)
    assert injected
    assert_lands_like(summary, nominal)
    assert summary["can"]["stale"] >= 2
