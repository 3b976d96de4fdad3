"""Failure injection on the sensor intake (flightsw/failures.py, MAV_CMD_INJECT_FAILURE): the
commands' answers, what OFF and STUCK do to the samples, and a flight with the GPS injected
off that is, bit for bit, the flight whose simulator stopped sending GPS fixes for as long."""

import dataclasses
import math

import pytest

from flightsw.failures import BARO, GPS, OFF, OK, RADALT, STUCK, InjectedFailures
from links.mavlink.connection import dialect
from links.messages import GpsSample, ImuSample, RadaltSample

ACCEPTED, DENIED, UNSUPPORTED = dialect.MAV_RESULT_ACCEPTED, dialect.MAV_RESULT_DENIED, dialect.MAV_RESULT_UNSUPPORTED


def gps(t_s, lat=43.6):
    return GpsSample(t_s, lat, 1.37, 1000.0, (5.0, 1.0, 2.0), 3)


def test_disabled_is_denied_and_what_is_not_there_is_unsupported():
    f = InjectedFailures()
    assert f.command(GPS, OFF, 0, enabled=False)[0] == DENIED
    assert f.command(GPS, OFF, math.nan, enabled=True)[0] == DENIED
    assert f.command(GPS, OFF, 0.5, enabled=True)[0] == DENIED
    for unit, kind, instance in ((dialect.FAILURE_UNIT_SENSOR_GYRO, OFF, 0), (GPS, dialect.FAILURE_TYPE_GARBAGE, 0),
                                 (BARO, OFF, 0), (GPS, OFF, 2)):
        result, text = f.command(unit, kind, instance, enabled=True)
        assert result == UNSUPPORTED and f"unit {unit} type {kind} inst {instance}" in text
    assert f.active == {} and f.mask == 0
    assert f.gps(gps(1.0)) == gps(1.0)


def test_off_drops_stuck_freezes_the_first_sample_and_ok_clears():
    f = InjectedFailures()
    assert f.command(GPS, OFF, 0, enabled=True) == (ACCEPTED, "failure injected: GPS off")
    assert f.gps(gps(1.0)) is None and f.mask == 1 << GPS
    assert f.command(GPS, STUCK, 1, enabled=True)[0] == ACCEPTED
    assert f.gps(gps(2.0, lat=43.61)) == gps(2.0, lat=43.61)
    assert f.gps(gps(3.0, lat=43.62)) == gps(3.0, lat=43.61)  # the values of the first, its own time
    f.command(RADALT, STUCK, 0, enabled=True)
    assert f.radalt(RadaltSample(4.0, 300.0, True)) == RadaltSample(4.0, 300.0, True)
    assert f.radalt(RadaltSample(4.2, 290.0, True)) == RadaltSample(4.2, 300.0, True)
    imu = ImuSample(5.0, (0.0, 0.0, -9.8), (0.1, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 1000.0)
    f.command(BARO, STUCK, 0, enabled=True)
    f.imu(imu)
    assert f.imu(dataclasses.replace(imu, t_s=5.04, pressure_hpa=999.0)).pressure_hpa == 1000.0
    assert f.mask == (1 << GPS) | (1 << RADALT) | (1 << BARO)
    assert f.command(GPS, OK, 0, enabled=True) == (ACCEPTED, "failure injected: GPS ok")
    assert f.gps(gps(6.0, lat=43.7)) == gps(6.0, lat=43.7) and f.mask == (1 << RADALT) | (1 << BARO)
    assert f.samples_affected == 7


@pytest.mark.parametrize("off", [(120.0, 125.0)])  # (from, to) s of flight time
def test_gps_injected_off_is_the_flight_without_gps_fixes(off):
    """The simulator's ``[faults] gps_dropouts`` row and the intake's GPS OFF over the same frames
    give the flight software the same samples: the same flight, bit for bit (and not the one
    without any dropout, so the injection did something)."""
    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight

    scn = load("gps_dropout")
    clean = dataclasses.replace(scn, gps_dropouts=())
    start_k, end_k = (round(t / 0.04) for t in off)

    def inject(k, flight):
        if k in (start_k, end_k):
            assert flight.intake.failures.command(GPS, OFF if k == start_k else OK, 0, enabled=True)[0] == ACCEPTED

    dropped = InProcessFlight(dataclasses.replace(scn, gps_dropouts=((off[0], off[1] - off[0]),))).run()
    injected = InProcessFlight(clean, before_frame=inject).run()
    assert injected.touchdown == dropped.touchdown
    assert injected.touchdown != InProcessFlight(clean).run().touchdown


def test_every_answer_fits_a_statustext():
    f = InjectedFailures()
    texts = [f.command(u, k, i, enabled=e)[1] for u in (*range(9), 100, 105) for k in range(8) for i in (0, 1, 255)
             for e in (False, True)]
    assert max(map(len, texts)) <= 50
