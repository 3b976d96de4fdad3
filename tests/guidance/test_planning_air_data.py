"""The air data TERGUID and Final Corrections plan with (flightsw/guidance/interface.py
``planning_air_data``): the navigation's estimates, each where it has one, with the configured
sink as a floor beyond a band (GncConfig ``sink_plan_floor``, ``sink_plan_band_mps``; in still
air ``sink_plan_band_still_mps``)."""

import dataclasses
import math

import pytest

from flightsw.config import GncConfig
from flightsw.guidance.interface import planning_air_data, still_air
from links.messages import NavState

NAN = float("nan")
C = GncConfig()


def _nav(airspeed_sl_mps: float = NAN, sink_sl_mps: float = NAN, sink_rough_mps: float = NAN) -> NavState:
    return NavState(0.0, True, (0.0, 0.0, -500.0), (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 500.0,
                    "radalt", (0.0, 0.0), 0.0, airspeed_sl_mps=airspeed_sl_mps, sink_sl_mps=sink_sl_mps,
                    sink_rough_mps=sink_rough_mps)


def test_without_estimates_or_with_nav_air_data_off_the_configured_values_are_used():
    assert planning_air_data(C, _nav()) == (C.airspeed_mps, C.sink_mps)
    off = dataclasses.replace(C, nav_air_data=0)
    assert planning_air_data(off, _nav(15.0, 5.5)) == (C.airspeed_mps, C.sink_mps)


def test_each_estimate_is_taken_where_the_navigation_has_one():
    # the pass-through navigation: a sink, no airspeed
    assert planning_air_data(C, _nav(sink_sl_mps=5.5)) == (C.airspeed_mps, 5.5)
    assert planning_air_data(C, _nav(airspeed_sl_mps=15.0)) == (15.0, C.sink_mps)
    for bad in (NAN, 0.0, -1.0, math.inf):
        assert planning_air_data(C, _nav(bad, bad)) == (C.airspeed_mps, C.sink_mps)


@pytest.mark.parametrize("estimate, planned", [
    (C.sink_mps - 0.8, C.sink_mps),                          # slower: the configured floor
    (C.sink_mps + C.sink_plan_band_mps - 0.01, C.sink_mps),  # faster, within the band: still the floor
    (C.sink_mps + C.sink_plan_band_mps + 0.01, C.sink_mps + C.sink_plan_band_mps + 0.01),  # beyond it
    (C.sink_mps + 1.2, C.sink_mps + 1.2),
])
def test_the_configured_sink_is_a_floor_beyond_a_band(estimate, planned):
    assert planning_air_data(C, _nav(sink_sl_mps=estimate))[1] == pytest.approx(planned)


def test_without_the_floor_the_estimate_is_taken_as_it_is():
    free = dataclasses.replace(C, sink_plan_floor=0)
    assert planning_air_data(free, _nav(sink_sl_mps=C.sink_mps - 0.8))[1] == pytest.approx(C.sink_mps - 0.8)
    assert planning_air_data(free, _nav(sink_sl_mps=C.sink_mps + 0.1))[1] == pytest.approx(C.sink_mps + 0.1)


@pytest.mark.parametrize("rough, threshold, still", [
    (0.2, 0.35, True),     # the receiver's noise: still air
    (0.6, 0.35, False),    # vertical gusts
    (NAN, 0.35, False),    # no roughness known
    (0.2, 0.0, False),     # off
])
def test_still_air_is_a_roughness_below_the_threshold(rough, threshold, still):
    config = dataclasses.replace(C, sink_still_air_rms_mps=threshold)
    assert still_air(config, _nav(sink_sl_mps=C.sink_mps - 0.8, sink_rough_mps=rough)) is still
    # the plans keep their floor whatever the air
    assert planning_air_data(config, _nav(sink_sl_mps=C.sink_mps - 0.8, sink_rough_mps=rough))[1] == C.sink_mps


@pytest.mark.parametrize("rough, planned", [
    (0.2, C.sink_mps + 0.15),   # still air: the band is sink_plan_band_still_mps (0), the estimate
    (0.6, C.sink_mps),          # gusty air: within sink_plan_band_mps, the floor
    (NAN, C.sink_mps),          # no roughness known: the gusty-air band
])
def test_in_still_air_a_slightly_faster_sink_is_planned_for(rough, planned):
    nav = _nav(sink_sl_mps=C.sink_mps + 0.15, sink_rough_mps=rough)
    assert planning_air_data(C, nav)[1] == pytest.approx(planned)
    # the floor stays: a slower canopy in still air is still planned at the configured sink
    assert planning_air_data(C, _nav(sink_sl_mps=C.sink_mps - 0.3, sink_rough_mps=rough))[1] == C.sink_mps
    # the band of still air is a parameter: as wide as the other, no difference
    wide = dataclasses.replace(C, sink_plan_band_still_mps=C.sink_plan_band_mps)
    assert planning_air_data(wide, nav)[1] == pytest.approx(C.sink_mps)
