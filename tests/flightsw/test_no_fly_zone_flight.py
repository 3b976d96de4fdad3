"""The no_fly_zone scenario flown in-process (the campaign's lockstep link, the real cores):
with its fence uplinked no direct-method plan and not the flown path crosses the zone; without
the fence the same flight plans and flies straight through it (the zone is in the way)."""

import dataclasses

import numpy as np
import pytest

from flightsw.guidance.problem import PolygonZone
from flightsw.guidance.zones import crosses_any_zone
from links import scenario as scenario_mod
from simulator.campaign.inprocess import InProcessFlight


def _fly(scn):
    """Every distinct plan TERGUID put in force, and the true track (NE m, one point per 0.2 s)."""
    plans, track = [], []

    def after(k, flight, truth):
        terminal = flight.pgnc.terminal
        if terminal.plan is not None and (not plans or plans[-1] is not terminal.plan):
            plans.append(terminal.plan)
        if k % 5 == 0:
            track.append(truth.pos_ned_m[:2])

    result = InProcessFlight(scn, after_frame=after).run()
    return result, plans, np.array(track)


@pytest.fixture(scope="module")
def flights():
    """The flight with its fence, and the same flight without it. The energy hold gives way
    where its orbit would cross a zone (``orbit_clear``), as it does here, so the flight with the
    fence flies the thesis' ENEMNG exit; the comparison flies it too (``terguid_excess_max_m =
    0``), or it would orbit on the zone's far side instead of planning through it."""
    scn = scenario_mod.load("no_fly_zone")
    zone = PolygonZone(scn.no_fly_zones_ne_m[0])
    unfenced = dataclasses.replace(scn, no_fly_zones_ne_m=(), gnc=(*scn.gnc, ("terguid_excess_max_m", 0)))
    return zone, _fly(scn), _fly(unfenced)


def test_with_the_fence_no_plan_and_not_the_flight_crosses_the_zone(flights):
    zone, (result, plans, track), _ = flights
    assert result.touchdown is not None and result.touchdown["miss_m"] < 150.0
    assert [m for _, m in result.submodes][:2] == ["HOMING", "TERGUID"]  # no hold: the orbit would cross
    assert len(plans) > 20
    crossing = [k for k, p in enumerate(plans) if crosses_any_zone(p.north_m, p.east_m, [zone])]
    assert crossing == []
    assert not crosses_any_zone(track[:, 0], track[:, 1], [zone])
    # the Point-to-Target backup ignores the zones: it may take over only in the last seconds,
    # for the plan lost over the flare (backup_from is (t_s, height_m))
    assert not result.backup_used or result.backup_from[1] < 50.0


def test_without_the_fence_the_same_flight_goes_through_the_zone(flights):
    zone, _, (result, plans, track) = flights
    assert result.touchdown is not None
    assert crosses_any_zone(plans[0].north_m, plans[0].east_m, [zone])
    assert crosses_any_zone(track[:, 0], track[:, 1], [zone])


def test_waypoint_acquisition_goes_round_a_zone_across_its_leg():
    """The deployment flight's leg to WP1 runs east along 1.5 km north; a zone across it: the
    simple law's straight leg goes round by its corners, and the flight still lands."""
    scn = scenario_mod.load("deployment")
    zone = ((1200.0, -3500.0), (1200.0, -2500.0), (1800.0, -2500.0), (1800.0, -3500.0))
    with_zone = dataclasses.replace(scn, no_fly_zones_ne_m=(zone,))
    result, _, track = _fly(with_zone)
    assert result.touchdown is not None and result.touchdown["miss_m"] < 150.0
    assert not crosses_any_zone(track[:, 0], track[:, 1], [PolygonZone(zone)])
    assert [m for _, m in result.submodes][:3] == ["DEPLOY", "WPACQ", "LOITER"]
