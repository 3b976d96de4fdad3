"""The energy hold before TERGUID (GncConfig ``terguid_excess_max_m``): ENEMNG orbits while the
energy excess is large, and gives way where its orbit would cross a no-fly zone (the simple
law's ``orbit_clear``, PMNG's ``energy_held``), so that TERGUID's zone-aware plans take over."""

import math

from flightsw.config import GncConfig
from flightsw.guidance.interface import GuidanceInput
from flightsw.guidance.problem import PolygonZone
from flightsw.guidance.simple import LOITER_BEHIND_AIM_RADII, SimpleGuidance
from flightsw.modes.submode import ModeInput, Submode, SubmodeManager, energy_held
from links.messages import NavState
from links.wind_table import NO_TABLE

C = GncConfig()


def nav(h_m, north_m, east_m=0.0):
    return NavState(0.0, True, (north_m, east_m, -h_m), (15.0, 0.0, 4.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), h_m,
                    "radalt", (0.0, 0.0), 0.0, (0.0, 0.0))


def square(north_m, east_m, half_m=40.0):
    return PolygonZone(((north_m - half_m, east_m - half_m), (north_m - half_m, east_m + half_m),
                        (north_m + half_m, east_m + half_m), (north_m + half_m, east_m - half_m)))


def orbit(zones=()):
    """The simple law in ENEMNG at 1200 m on its orbit (no wind, approach heading north: the
    orbit's centre lies south of the landing point)."""
    centre_n = -LOITER_BEHIND_AIM_RADII * C.plan_radius_m
    radius = C.airspeed_mps / math.radians(C.hdr_loiter_deg_s)
    out = SimpleGuidance(C).update(GuidanceInput(nav(1200.0, centre_n + radius), Submode.ENEMNG, 0.0, NO_TABLE,
                                                 0.0, tuple(zones)))
    return out, centre_n, radius


def test_the_orbit_says_whether_it_keeps_out_of_the_zones():
    out, centre_n, radius = orbit()
    assert out.energy_excess_m > C.terguid_excess_max_m and out.orbit_clear  # no zone: clear
    assert math.isfinite(out.hdg_cmd_rad)  # on the orbit, flying it
    on_it, _, _ = orbit([square(centre_n - radius, 0.0)])  # across the orbit's far side
    assert not on_it.orbit_clear
    inside, _, _ = orbit([square(centre_n, 0.0)])  # inside the circle, touching no part of it
    assert inside.orbit_clear
    far, _, _ = orbit([square(centre_n - 3.0 * radius, 0.0)])
    assert far.orbit_clear


def test_the_hold_lasts_while_the_excess_is_large_and_the_orbit_is_clear():
    assert energy_held(C, 2500.0, True)
    assert not energy_held(C, 1400.0, True)  # down to the limit
    assert not energy_held(C, 2500.0, False)  # the orbit would cross a zone
    assert not energy_held(GncConfig(terguid_excess_max_m=0.0), 2500.0, True)  # off: the thesis' exit

    def fly(orbit_clear):
        m = SubmodeManager(C)
        m.submode = Submode.ENEMNG
        for _ in range(C.transition_confirm_frames):
            mode = m.update(ModeInput(nav(1300.0, 0.0), 0.0, 2500.0, 0.0, True, orbit_clear=orbit_clear))
        return mode

    assert fly(True) == Submode.ENEMNG
    assert fly(False) == Submode.TERGUID  # an optimal plan below h_ThrsE2T, no hold
