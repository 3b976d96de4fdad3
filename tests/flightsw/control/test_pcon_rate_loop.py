"""PCON's heading-rate loop for the pursuit and heading-hold laws (GncConfig.k_hdr_rate):
``delta_a = (hdr_cmd + k (hdr_cmd - hdr)) / K`` with the measured heading rate."""

from __future__ import annotations

import math

import pytest

from flightsw.config import GncConfig
from flightsw.control.heading import ControlInput, HeadingControl
from flightsw.guidance.interface import GuidanceOutput
from flightsw.modes.submode import Submode
from links.messages import NavState


def nav(r_deg_s: float) -> NavState:
    return NavState(100.0, True, (-500.0, 300.0, -600.0), (16.0, 0.0, 4.4), (0.0, 0.0, 0.0),
                    (0.0, 0.0, math.radians(r_deg_s)), 600.0, "radalt", (0.0, 0.0), 0.0)


HOLD_10_DEG_RIGHT = GuidanceOutput(math.radians(10.0), 0.0, None, 100.0, (0.0, 0.0), 0.0, 0.0, (0.0, 0.0), ())


@pytest.mark.parametrize("k", [0.5, 1.0, 3.0])
def test_the_rate_loop_adds_k_times_the_rate_error(k):
    c = GncConfig(k_hdr_rate=k)
    open_loop = HeadingControl(GncConfig(k_hdr_rate=0.0)).update(ControlInput(nav(0.3), Submode.ENEMNG, HOLD_10_DEG_RIGHT))
    out = HeadingControl(c).update(ControlInput(nav(0.3), Submode.ENEMNG, HOLD_10_DEG_RIGHT))
    hdr_cmd = out.hdr_cmd_rad_s
    assert hdr_cmd == pytest.approx(open_loop.hdr_cmd_rad_s)  # the loop acts after the law, not on it
    expected = (hdr_cmd + k * (hdr_cmd - math.radians(0.3))) / math.radians(c.hdr_per_delta_a_deg_s)
    assert out.command.delta_a == pytest.approx(min(1.0, expected), rel=1e-12)  # saturated at full stroke
    assert out.command.delta_a > open_loop.command.delta_a  # turning slower than asked: more deflection


def test_a_rate_above_the_command_takes_deflection_off():
    out = HeadingControl(GncConfig(k_hdr_rate=1.0)).update(ControlInput(nav(5.0), Submode.ENEMNG, HOLD_10_DEG_RIGHT))
    assert out.command.delta_a < out.hdr_cmd_rad_s / math.radians(GncConfig().hdr_per_delta_a_deg_s)
