"""In-process flights (simulator/campaign/inprocess.py): the real cores and the real world,
lockstep, through the in-process link. Replays, core faults and hostile packets."""

import math
from dataclasses import replace

import numpy as np
import pytest

from links.mavlink import codec
from links.mavlink.connection import dialect
from links.messages import ImuSample
from links.scenario import load
from simulator.campaign.inprocess import InProcessFlight
from tests.e2e.helpers import send_random_sensor_packets


def fly(before_frame=None, scenario="default", seed=None):
    return InProcessFlight(load(scenario), seed=seed, before_frame=before_frame).run()


@pytest.fixture(scope="module")
def nominal():
    return fly()


def test_the_default_flight_lands_and_replays_bit_for_bit(nominal):
    assert nominal.touchdown is not None and nominal.touchdown["miss_m"] < 100.0
    # from 1500 m the energy hold (terguid_excess_max_m) orbits in ENEMNG before TERGUID
    assert [name for _, name in nominal.submodes][:3] == ["HOMING", "ENEMNG", "TERGUID"]
    again = fly()
    assert again.touchdown == nominal.touchdown and again.submodes == nominal.submodes
    assert again.frames == nominal.frames
    # a cycle is taken up in its slot, every 10th frame from frame 10 on (frames 0 .. frames - 1)
    assert nominal.books["tasks"]["pgui"]["runs"] == (nominal.frames - 1) // 10
    assert nominal.books["tasks"]["pgui"]["slot_misses"] == 0


def once_at(frame, action):
    """A before_frame hook that runs ``action(flight)`` once, at ``frame``."""
    def hook(k, flight):
        if k == frame:
            action(flight)
    return hook


def break_once(obj, name, make_bad):
    """Replace ``obj.name`` so that its next call misbehaves (``make_bad(original, *args)``), then heals."""
    original = getattr(obj, name)

    def broken(*args, **kwargs):
        setattr(obj, name, original)
        return make_bad(original, *args, **kwargs)

    setattr(obj, name, broken)


def raise_(original, *args, **kwargs):
    raise ZeroDivisionError("injected")


def nan_state(original, *args, **kwargs):
    nav = original(*args, **kwargs)
    return replace(nav, pos_ned_m=(math.nan, math.nan, math.nan), height_agl_m=math.nan)


def test_raising_cores_and_a_nan_navigation_state_do_not_end_the_flight(nominal):
    hooks = [
        once_at(2000, lambda f: break_once(f.pgnc.control, "update", raise_)),
        once_at(3000, lambda f: break_once(f.pgnc.nav, "update", nan_state)),
        once_at(4000, lambda f: break_once(f.pgnc.terminal, "update", raise_)),
        once_at(5000, lambda f: break_once(f.pgnc.modes, "update", raise_)),
    ]
    result = fly(lambda k, f: [h(k, f) for h in hooks])
    faults = {name: t["faults"] for name, t in result.books["tasks"].items() if t["faults"]}
    assert faults == {"pnav": 1, "pmng": 1, "pgui": 1, "pcon": 1}   # the I/O rows have no links here
    assert result.frames >= nominal.frames - 25 * 10  # the flight went on to the ground
    assert result.touchdown is not None
    td, ref = result.touchdown, nominal.touchdown
    # four one-frame faults shift the re-plans' timing, so the touchdown moves by tens of metres
    # (34.9 m with the slack below h_final_m, 2026-12-18), not by a lost flight's hundreds
    assert math.hypot(td["north_m"] - ref["north_m"], td["east_m"] - ref["east_m"]) < 50.0


def inject(frame, send):
    """Send extra packets on the sensor link just before frame ``frame``'s samples."""
    return once_at(frame, lambda f: send(f.link))


def radalt_spike(link):
    link.mav.parafoil_radalt_send(0, 0.3, 1500.0, 1)  # time 0: also out of order


def nan_attitude(link):
    link.mav.attitude_quaternion_send(0, *([math.nan] * 7))


def future_sample(link):
    s = ImuSample(1e6, (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 1000.0)
    codec.send_imu(link.mav, s, 0)


def truncated(link):
    datagram = dialect.MAVLink_parafoil_radalt_message(0, 0.3, 1500.0, 1).pack(dialect.MAVLink(None, 2, 1))
    for piece in (datagram[:9], b"\xfd\x01\x02", datagram[:-3]):
        link.write(piece)


@pytest.fixture(scope="module")
def nominal_short():
    return fly(scenario="short")


@pytest.mark.parametrize("packet", [radalt_spike, nan_attitude, future_sample, truncated])
def test_one_bad_packet_is_refused_and_the_flight_is_the_nominal_one(nominal_short, packet):
    frame = nominal_short.frames - int(275.0 / 4.4 * 25)  # about 275 m up, as over the links (tests/e2e)
    result = fly(inject(frame, packet), scenario="short")
    assert result.touchdown == nominal_short.touchdown  # the packet changed nothing
    refused = sum(result.integrity["refused"].values()) + result.integrity["bad_datagrams"]
    assert refused >= 1


def test_random_well_formed_sensor_fields_do_not_crash_the_flight(nominal):
    rng = np.random.default_rng(7)

    def fuzz(link):
        send_random_sensor_packets(link.mav, rng, 40, time_scale_us=1e3)

    result = fly(lambda k, f: fuzz(f.link) if k % 500 == 250 else None)
    assert result.touchdown is not None
    td, ref = result.touchdown, nominal.touchdown
    assert math.hypot(td["north_m"] - ref["north_m"], td["east_m"] - ref["east_m"]) < 10.0
    assert sum(result.integrity["refused"].values()) > 100
