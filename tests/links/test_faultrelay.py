"""The fault relay's plan (links/faultrelay.py): seeded, each fault does what it says, and the
settings are checked; the relay itself between two loopback sockets; the simulator's lockstep
re-send timer."""

import socket

import numpy as np
import pytest

from links.faultrelay import FaultError, FaultPlan, LinkFaults, UdpRelay
from simulator.app import LOCKSTEP_RESEND_FACTOR, LOCKSTEP_RESEND_MAX_S, LOCKSTEP_RESEND_MIN_S, ResendTimer

N = 4000


def run_plan(faults, seed=1, n=N):
    plan = FaultPlan(faults, np.random.default_rng(seed))
    out = [plan.apply(k.to_bytes(4, "little"), float(k)) for k in range(n)]
    return plan, out


def test_loss_and_duplication_happen_at_their_rates_and_replay_from_the_seed():
    plan, out = run_plan(LinkFaults(loss=0.2, duplicate=0.1))
    assert plan.counts["lost"] == pytest.approx(0.2 * N, rel=0.1)
    assert plan.counts["duplicated"] == pytest.approx(0.1 * 0.8 * N, rel=0.15)
    assert plan.counts["out"] == sum(len(o) for o in out) == N - plan.counts["lost"] + plan.counts["duplicated"]
    assert run_plan(LinkFaults(loss=0.2, duplicate=0.1))[1] == out
    assert run_plan(LinkFaults(loss=0.2, duplicate=0.1), seed=2)[1] != out


def test_reordering_swaps_neighbours_corruption_flips_one_bit_latency_delays():
    _, out = run_plan(LinkFaults(reorder=0.3))
    sent = [int.from_bytes(d, "little") for o in out for _, d in o]
    assert sorted(sent) == list(range(N - 1)) or sorted(sent) == list(range(N))  # nothing lost (one may be held)
    assert sent != sorted(sent) and all(abs(a - b) <= 2 for a, b in zip(sent, sorted(sent)))
    _, out = run_plan(LinkFaults(corrupt=1.0), n=200)
    flips = [bin(int.from_bytes(d, "little") ^ k).count("1") for k, o in enumerate(out) for _, d in o]
    assert flips == [1] * 200
    _, out = run_plan(LinkFaults(latency_s=0.25), n=3)
    assert [o[0][0] for o in out] == [0.25, 1.25, 2.25]


@pytest.mark.parametrize("settings, words", [({"loss": 1.5}, "loss = 1.5 is outside"),
                                             ({"latency_s": -1.0}, "latency_s = -1.0"),
                                             ({"corrupt": float("nan")}, "corrupt = nan")])
def test_fault_settings_out_of_range_are_refused(settings, words):
    with pytest.raises(FaultError, match=words):
        LinkFaults(**settings)


def test_the_relay_forwards_both_ways_to_each_sender_apart():
    target = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    target.bind(("127.0.0.1", 0))
    front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    front.bind(("127.0.0.1", 0))
    port = front.getsockname()[1]
    front.close()
    relay = UdpRelay(port, target.getsockname()[1], LinkFaults(), LinkFaults(), seed=0)
    relay.start()
    senders = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    try:
        target.settimeout(2.0)
        for k, sock in enumerate(senders):
            sock.settimeout(2.0)
            sock.sendto(b"ping%d" % k, ("127.0.0.1", port))
            data, via = target.recvfrom(100)
            assert data == b"ping%d" % k
            target.sendto(b"pong%d" % k, via)
            assert sock.recvfrom(100)[0] == b"pong%d" % k
    finally:
        relay.stop()
        for sock in (target, *senders):
            sock.close()


def test_the_resend_timer_follows_the_answer_time_within_its_bounds():
    timer = ResendTimer()
    assert timer.timeout_s == LOCKSTEP_RESEND_MAX_S
    for _ in range(200):
        timer.answered(0.001)
    assert timer.timeout_s == pytest.approx(max(LOCKSTEP_RESEND_MIN_S, LOCKSTEP_RESEND_FACTOR * 0.001), rel=0.05)
    for _ in range(200):
        timer.answered(1.0)
    assert timer.timeout_s == LOCKSTEP_RESEND_MAX_S
