"""Issue 10 item 7: the symmetric deflection schedule of the terminal phase, the pre-flare and the
flare, and the line mixing within the stroke (flightsw/control/heading.py, links/deflection.py)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings, strategies as st

from flightsw.config import ConfigError, GncConfig
from flightsw.control.heading import ControlInput, HeadingControl, in_preflare, symmetric_deflection
from flightsw.guidance.interface import GuidanceOutput
from flightsw.modes.submode import Submode
from links.messages import NavState

SCHEDULE = GncConfig(delta_s_cruise=0.05, delta_s_terminal=0.15, delta_s_flare=0.9)


def nav(height_m: float, heading_rad: float = 0.0) -> NavState:
    return NavState(100.0, True, (-500.0, 300.0, -height_m), (16.0, 0.0, 4.4), (0.0, 0.0, heading_rad), (0.0, 0.0, 0.0),
                    height_m, "radalt", (0.0, 0.0), heading_rad)


def hold(hdg_cmd_rad: float) -> GuidanceOutput:
    """A heading-hold guidance output (no target, no plan): PCON's heading loop."""
    return GuidanceOutput(hdg_cmd_rad, 0.0, None, 100.0, (0.0, 0.0), 0.0, 0.0, (0.0, 0.0), ())


@pytest.mark.parametrize("submode, expected", [
    (Submode.ENEMNG, 0.05), (Submode.TERGUID, 0.15), (Submode.FINAL, 0.15), (Submode.FLARE, 0.9)])
def test_each_submode_flies_its_symmetric_deflection(submode, expected):
    assert symmetric_deflection(SCHEDULE, submode) == expected
    out = HeadingControl(SCHEDULE).update(ControlInput(nav(600.0), submode, hold(0.0)))
    assert out.command.delta_s == expected
    assert min(out.lines.left, out.lines.right) == pytest.approx(expected)


def test_the_flare_pulls_both_lines_and_does_not_steer():
    out = HeadingControl(SCHEDULE).update(ControlInput(nav(5.0), Submode.FLARE, hold(math.radians(90.0))))
    assert out.command.delta_a == 0.0 and out.lines.left == out.lines.right == 0.9


def test_the_preflare_limits_steering_below_its_height_and_only_there():
    config = GncConfig(h_preflare_m=25.0, preflare_delta_a_max=0.2)
    hard_right = hold(math.radians(90.0))  # a 90 deg heading error: a full turn is asked
    pcon = HeadingControl(config)
    above = pcon.update(ControlInput(nav(30.0), Submode.FINAL, hard_right))
    below = pcon.update(ControlInput(nav(20.0), Submode.FINAL, hard_right))
    assert above.command.delta_a > 0.2
    assert below.command.delta_a == pytest.approx(0.2)
    assert in_preflare(config, Submode.TERGUID, 20.0) and not in_preflare(config, Submode.ENEMNG, 20.0)
    # off by default: the same command passes at 20 m
    assert HeadingControl(GncConfig()).update(ControlInput(nav(20.0), Submode.FINAL, hard_right)).command.delta_a > 0.2


@pytest.mark.parametrize("bad", [{"h_preflare_m": 5.0}, {"h_preflare_m": 10.0}, {"preflare_delta_a_max": 1.5},
                                 {"delta_s_terminal": -0.1}, {"delta_s_terminal": 1.2}])
def test_a_bad_schedule_is_refused_with_its_key(bad):
    with pytest.raises(ConfigError, match=next(iter(bad))):
        GncConfig(**bad)


@settings(max_examples=200, deadline=None)
@given(delta_s=st.floats(0.0, 1.0), hdg_cmd=st.floats(-10.0, 10.0), heading=st.floats(-10.0, 10.0),
       height=st.floats(0.0, 2000.0), submode=st.sampled_from(list(Submode)),
       preflare=st.sampled_from([0.0, 20.0, 60.0]), limit=st.floats(0.0, 1.0))
def test_the_lines_stay_within_the_stroke_and_steering_keeps_priority(delta_s, hdg_cmd, heading, height, submode,
                                                                      preflare, limit):
    config = dataclasses.replace(GncConfig(), delta_s_terminal=delta_s, delta_s_cruise=delta_s,
                                 h_preflare_m=preflare, preflare_delta_a_max=limit)
    out = HeadingControl(config).update(ControlInput(nav(height, heading), submode, hold(hdg_cmd)))
    for line in (out.lines.left, out.lines.right):
        assert 0.0 <= line <= 1.0 and math.isfinite(line)
    # the mixer gives steering first: the asymmetric part is the command's, the symmetric part what is left
    assert out.lines.right - out.lines.left == pytest.approx(out.command.delta_a, abs=1e-12)
    if in_preflare(config, submode, height):
        assert abs(out.command.delta_a) <= limit + 1e-12
