"""Scenario files: the shipped ones load, and malformed ones are refused naming file and key."""

import pytest

from links.scenario import SCENARIO_DIR, ScenarioError, load

BASE = (SCENARIO_DIR / "default.toml").read_text()


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
def test_shipped_scenarios_load(name):
    scn = load(name)
    assert scn.name == name and scn.start_ned_m[2] < 0


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace("seed = 1", "seed = 1\nsede = 2"), "unknown key.*sede"),
    (lambda t: t.replace("heading_deg = 40.0\n", ""), r"missing key\(s\) in \[start\]: heading_deg"),
    (lambda t: t.replace("altitude_m = 1500.0", 'altitude_m = "high"'), "start.altitude_m must be a finite number"),
    (lambda t: t.replace("altitude_m = [0.0, 3000.0]\nnorth_mps", "altitude_m = [3000.0, 0.0]\nnorth_mps", 1),
     r"\[wind_truth\] layer 1.*must increase"),
    (lambda t: t.replace("[wind_truth]\n", '[wind_truth]\nturbulence = "storm"\n'), "turbulence 'storm'"),
    (lambda t: t.replace("lat_deg = 43.6", "lat_deg = 143.6"), "lat/lon out of range"),
    (lambda t: t.replace('model = "space_rider_class"', 'model = "space_rider_class"\ndof = 5'), "vehicle.dof 5"),
    (lambda t: t + "\n[faults]\nkill_fsw_below_m = -5.0\n", r"faults.kill_fsw_below_m = -5.0 m is outside"),
    (lambda t: t + "\n[faults]\nkill_fsw = 5.0\n", r"unknown key\(s\) in \[faults\]: kill_fsw"),
])
def test_malformed_scenarios_are_refused(tmp_path, edit, words):
    path = tmp_path / "bad.toml"
    path.write_text(edit(BASE))
    with pytest.raises(ScenarioError, match=words) as info:
        load(str(path))
    assert str(path) in str(info.value)
