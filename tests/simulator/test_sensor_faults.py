"""The simulator's sensor faults (scenario ``[faults]``: links/scenario.py FAULT_ROWS,
applied in simulator/world.py, the same World the HIL simulator flies) and what the flight
software's checks make of them, on the ``sensor_faults`` scenario flown in-process: the 3 s,
400 m GPS glitch is refused fix by fix and the navigation never follows it, the radar's 3 m
spike is refused (no flare at 300 m), and the flight lands within the 150 m requirement."""

import math

from links.scenario import load
from simulator.campaign.inprocess import InProcessFlight
from links.deflection import NEUTRAL
from simulator.world import World

GLITCH_NAV_ERROR_MAX_M = 20.0


def test_each_fault_changes_what_its_sensor_reports_when_it_says():
    scn = load("sensor_faults")
    world = World(scn)
    (start, length, north, _), = scn.gps_jumps
    (spike_t, _), = scn.radalt_spikes
    (bias_t, _, _, bias_z), = scn.gyro_bias_steps
    gps_off, spikes, gyro_off = [], [], []
    while world.t_s < spike_t + 20.0:
        truth = world.truth()
        s = world.samples(truth)
        t = world.t_s
        if s.gps is not None:  # the north offset of the fix from the truth, in metres (1 deg ~ 111.1 km)
            north_m = (s.gps.lat_deg - scn.landing_point.lat_deg) * 111_132.0 - truth.pos_ned_m[0]
            gps_off.append((t, north_m))
        spikes.append((t, s.radalt.height_agl_m - (-truth.pos_ned_m[2]), s.radalt.valid))
        gyro_off.append((t, s.imu.omega_body_rad_s[2] - truth.omega_body_rad_s[2]))
        world.step(NEUTRAL)
    glitch = [off for t, off in gps_off if start <= t < start + length]
    clean = [off for t, off in gps_off if not start - 1.0 <= t < start + length + 1.0]
    assert len(glitch) == round(length * 5) and min(glitch) > north - 30.0 and max(abs(o) for o in clean) < 30.0
    spiked = [t for t, _, _ in spikes if spike_t <= t < spike_t + world.dt_s]
    assert len(spiked) == 1 and [t for t, err, _ in spikes if abs(err) > 50.0] == spiked
    (inv_start, inv_len), = scn.radalt_invalid
    assert {round(t, 2) for t, _, valid in spikes if not valid} == {
        round(t, 2) for t, _, _ in spikes if inv_start <= t < inv_start + inv_len}
    before = [w for t, w in gyro_off if t < bias_t]
    after = [w for t, w in gyro_off if t >= bias_t]
    assert abs(sum(before) / len(before)) < math.radians(0.1)
    assert abs(sum(after) / len(after) - math.radians(bias_z)) < math.radians(0.1)


def test_the_sensor_faults_flight_refuses_the_glitch_and_the_spike_and_lands():
    scn = load("sensor_faults")
    (start, length, _, _), = scn.gps_jumps
    errors = []

    def after(k, flight, truth):
        out = flight.last_outputs
        if out is not None and start <= flight.world.t_s <= start + length + 1.0:
            errors.append(math.hypot(out.nav.pos_ned_m[0] - truth.pos_ned_m[0],
                                     out.nav.pos_ned_m[1] - truth.pos_ned_m[1]))

    flight = InProcessFlight(scn, after_frame=after)
    result = flight.run()
    refused = flight.intake.check.refused
    assert refused["gps_jump"] == round(length * 5)  # every glitched fix (5 Hz), and no true one
    assert refused["radalt_inconsistent"] == 1
    assert max(errors) < GLITCH_NAV_ERROR_MAX_M
    assert [name for _, name in result.submodes].count("FLARE") == 1
    assert result.touchdown["miss_m"] < 150.0
