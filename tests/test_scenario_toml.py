"""links.scenario.to_toml: the text it writes loads back to an equal Scenario, exactly (floats
by repr), for the shipped scenarios, one with every optional field, and dispersed campaign
shots (the scenario a ``--hil`` flight uploads)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import fields, replace

import pytest

from links.scenario import SCENARIO_DIR, Scenario, ScenarioError, load, to_toml
from links.wind_table import WindLayer
from simulator.campaign.config import load as load_config
from simulator.campaign.dispersions import draw_shot


def round_trip(scn: Scenario, tmp_path, name: str = "written.toml") -> Scenario:
    path = tmp_path / name
    path.write_text(to_toml(scn), encoding="utf-8")
    return load(str(path))


def assert_same(back: Scenario, scn: Scenario) -> None:
    """Equal but for the path, field by field (a failure names the field), and the [gnc]
    numbers keep their types (an int written as 350.0 would still compare equal)."""
    for f in fields(Scenario):
        if f.name != "path":
            assert getattr(back, f.name) == getattr(scn, f.name), f.name
    assert [type(v) for _, v in back.gnc] == [type(v) for _, v in scn.gnc]
    assert back == replace(scn, path=back.path)


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
def test_shipped_scenarios_round_trip(name, tmp_path):
    scn = load(name)
    assert_same(round_trip(scn, tmp_path), scn)


def test_every_optional_field_and_awkward_values_round_trip(tmp_path):
    base = load("windy")
    scn = replace(
        base, name='odd "name" \\ with\ttab', description="line one\nline two: é, ✓, \x7f",
        realtime_duration_s=12.345678901234567, seed=2**63 - 1, dof=4, turbulence="moderate", shear=False,
        start_ned_m=(0.1 + 0.2, -1e-7, -(1000.0 / 3.0)), start_heading_deg=-0.0,
        truth_north_mps=tuple(v + 1.0 / 3.0 for v in base.truth_north_mps),
        wind_table=tuple(WindLayer(l.altitude_m, l.wind_north_mps + math.pi, l.wind_east_mps - 1e-300)
                         for l in base.wind_table),
        wind_table_version=4294967295, kill_fsw_below_m=987.5, kill_hub_below_m=0.5,
        gnc=(("h_final_m", 350.0), ("recompute_cycles", 15), ("tiny", 5e-324), ("big", 1e16)))
    back = round_trip(scn, tmp_path)
    assert_same(back, scn)
    assert math.copysign(1.0, back.start_heading_deg) == -1.0  # -0.0 stays -0.0


def test_the_text_is_toml_with_the_loader_s_layout(tmp_path):
    scn = replace(load("default"), gnc=(("h_final_m", 350.0),))
    data = tomllib.loads(to_toml(scn))
    assert data["start"]["altitude_m"] == -scn.start_ned_m[2]
    assert data["landing_point"]["ground_wind_from_deg"] == scn.landing_point.approach_heading_deg
    assert data["gnc"] == {"h_final_m": 350.0}
    assert "gnc" not in tomllib.loads(to_toml(load("default")))  # no [gnc] table when there is none


def test_a_changed_value_does_not_compare_equal(tmp_path):
    """The check can fail: a scenario one ulp off in one wind layer is another scenario."""
    scn = load("windy")
    back = round_trip(scn, tmp_path)
    layer = scn.wind_table[1]
    other = replace(scn, wind_table=(scn.wind_table[0], replace(layer, wind_east_mps=math.nextafter(
        layer.wind_east_mps, math.inf)), *scn.wind_table[2:]))
    with pytest.raises(AssertionError, match="wind_table"):
        assert_same(back, other)


def test_a_gnc_key_that_is_no_name_is_refused():
    with pytest.raises(ScenarioError, match="gnc key 'a b'"):
        to_toml(replace(load("default"), gnc=(("a b", 1.0),)))


@pytest.mark.parametrize("index", [0, 1, 7])
def test_dispersed_campaign_shots_round_trip(index, tmp_path):
    config = load_config("smoke")
    shot = draw_shot(config, 3, index)
    scn = replace(shot.scenario, gnc=config.gnc_table)
    assert_same(round_trip(scn, tmp_path), scn)
