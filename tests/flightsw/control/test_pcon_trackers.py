"""The trackers wired into PCON (flightsw/control/heading.py, reference.py): the plan's window from
the vehicle's place on it, also in idle cycles (thesis 6.3), the backup on the PID, the selection
by ``GncConfig.tracker``; and a flight with each tracker through the real chain."""

import math

import numpy as np
import pytest

from flightsw.config import TRACKER_CODES, ConfigError, GncConfig
from flightsw.control.heading import ControlInput, HeadingControl
from flightsw.control.reference import plan_tau_now_s, plan_window, window_offsets_s
from flightsw.guidance.interface import GuidanceOutput
from flightsw.guidance.plan import Plan, time_base
from flightsw.modes.submode import Submode
from links.messages import NavState

RATE_HZ = 25.0


def turning_plan(duration_s=60.0, hdr_deg_s=3.0, start_deg=350.0) -> Plan:
    """A plan turning right at a constant rate through north, on the 25 Hz grid (unwrapped headings)."""
    t = time_base(duration_s, RATE_HZ)
    hdg = math.radians(start_deg) + math.radians(hdr_deg_s) * t
    v = 16.0
    n = np.concatenate([[0.0], np.cumsum(v * np.cos(hdg[:-1]) * np.diff(t))])
    e = np.concatenate([[0.0], np.cumsum(v * np.sin(hdg[:-1]) * np.diff(t))])
    hdr = np.full(t.size, math.radians(hdr_deg_s))
    return Plan("optimal", "tpo", duration_s, duration_s, 0.0, hdr_deg_s, t, n, e, n, e, hdg, hdr, (0.0, 0.0), {}, 1.0, 0.1)


def nav_at(t_s, heading_rad, north_m=0.0, east_m=0.0, r_rad_s=0.0):
    return NavState(t_s, True, (north_m, east_m, -600.0), (16.0 * math.cos(heading_rad), 16.0 * math.sin(heading_rad), 4.4),
                    (0.0, 0.0, heading_rad), (0.0, 0.0, r_rad_s), 600.0, "radalt", (0.0, 0.0), heading_rad)


def followed(plan, tau_s, t_plan_s):
    return GuidanceOutput(float("nan"), 0.0, (1.0, 1.0), t_plan_s, (0.0, 0.0), 0.0, 100.0, (0.0, 0.0), (), (0.0, 0.0),
                          plan, tau_s)


def test_the_window_of_a_plan_150_frames_old_starts_where_the_vehicle_is_on_it():
    plan = turning_plan()
    offsets = window_offsets_s(31, RATE_HZ)
    # the guidance cycle found the vehicle 10 s along the plan at t = 100 s; 150 frames (6 s) later
    tau = plan_tau_now_s(10.0, 100.0, 106.0)
    hdg, hdr = plan_window(plan, tau, offsets)
    k = int(round(16.0 * RATE_HZ))
    assert hdg == pytest.approx(plan.hdg_rad[k:k + 31])
    assert hdr == pytest.approx(plan.hdr_rad_s[k:k + 31])
    assert plan_tau_now_s(10.0, 100.0, 99.0) == 10.0  # a frame stamped before the cycle never goes back


def test_past_the_plan_end_the_window_holds_the_last_heading_with_zero_rate():
    plan = turning_plan(duration_s=20.0)
    hdg, hdr = plan_window(plan, 19.8, window_offsets_s(31, RATE_HZ))
    inside = 19.8 + window_offsets_s(31, RATE_HZ) <= plan.path_time_s
    assert hdr[~inside] == pytest.approx(0.0) and hdr[inside] == pytest.approx(plan.hdr_rad_s[-1])
    assert hdg[~inside] == pytest.approx(plan.hdg_rad[-1])


@pytest.mark.parametrize("code", [1, 2, 3])
def test_a_configured_tracker_flies_the_plan_and_the_pid_flies_the_backup(code):
    pcon = HeadingControl(GncConfig(tracker=code))
    assert pcon.tracker.name == TRACKER_CODES[code] and pcon.backup_tracker.name == "pid"
    plan = turning_plan()
    # on the plan, heading as planned, already turning: the command turns right with the plan
    out = pcon.update(ControlInput(nav_at(0.0, plan.hdg_rad[0], r_rad_s=math.radians(3.0)), Submode.TERGUID,
                                   followed(plan, 0.0, 0.0)))
    assert out.hdr_cmd_rad_s > 0.0 and out.command.delta_a > 0.0
    assert pcon._active is pcon.tracker
    # backup (no plan): the PID turns towards the target's bearing (target to the west, heading north)
    backup = GuidanceOutput(float("nan"), 0.0, (0.0, -500.0), 1.0, (0.0, 0.0), 0.0, 500.0, (0.0, 0.0), ())
    out = pcon.update(ControlInput(nav_at(1.0, 0.0), Submode.TERGUID, backup))
    assert out.hdr_cmd_rad_s < 0.0 and out.lines.left > out.lines.right
    assert pcon._active is pcon.backup_tracker
    # other submodes keep their own law (the heading hold of the simple guidance)
    hold = GuidanceOutput(math.radians(20.0), 0.0, None, 2.0, (0.0, 0.0), 0.0, 0.0, (0.0, 0.0), ())
    out = pcon.update(ControlInput(nav_at(2.0, 0.0), Submode.ENEMNG, hold))
    c = GncConfig()
    assert out.hdr_cmd_rad_s == pytest.approx(c.k_heading_per_s * math.sin(math.radians(20.0)))
    assert pcon._active is None


def test_the_lqr_is_the_default_pursuit_is_0_and_unknown_tracker_codes_are_refused():
    assert HeadingControl(GncConfig()).tracker.name == "lqr"
    assert HeadingControl(GncConfig(tracker=0)).tracker is None
    with pytest.raises(ConfigError, match="gnc.tracker"):
        GncConfig(tracker=4)
    with pytest.raises(ConfigError, match="gnc.tracker"):
        GncConfig.from_mapping({"tracker": 1.0})


@pytest.mark.parametrize("code", [1, 2, 3])
def test_each_tracker_lands_the_default_flight_through_the_chain(code):
    """The calm default scenario flown in-process with each tracker: it lands, near the landing
    point, with the tracker in command in TERGUID (the accuracy comparison is the campaigns')."""
    from links.scenario import load
    from simulator.campaign.inprocess import InProcessFlight
    scn = load("default")
    used = []

    def after(k, flight, truth):
        if flight.pgnc.control._active is not None:
            used.append(flight.pgnc.control._active.name)

    config = GncConfig.from_mapping({**dict(scn.gnc), "tracker": code})
    result = InProcessFlight(scn, config=config, after_frame=after).run()
    assert result.touchdown is not None and result.touchdown["miss_m"] < 150.0
    assert TRACKER_CODES[code] in used
