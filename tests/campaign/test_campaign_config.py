"""Campaign configs (simulator/campaign/config.py): the shipped ones load, bad ones are refused
with the file and the key named, before any shot flies."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from flightsw.config import GncConfig
from links.scenario import SCENARIO_DIR
from simulator.campaign import cli
from simulator.campaign.config import CONFIG_DIR, CampaignConfigError, load

SMOKE = (CONFIG_DIR / "smoke.toml").read_text()


def test_the_shipped_configs_load_with_what_they_say():
    calm, windy, smoke = load("calm"), load("windy"), load("smoke")
    assert calm.wind.speed_max_mps == 0.0 and calm.knowledge.max_mps == 0.0
    assert windy.wind.speed_max_mps == 12.0 and windy.knowledge.max_mps == 5.0  # the thesis' wind case
    assert -windy.scenario.start_ned_m[2] == 1500.0  # a terminal-phase start
    assert smoke.shots == 20 and 600.0 <= -smoke.scenario.start_ned_m[2] <= 800.0
    assert smoke.scenario.start_ned_m[0] == -600.0  # the [start] override of the default scenario's -1000 m
    assert load(CONFIG_DIR / "smoke.toml").sha256 == smoke.sha256  # by stem or by path, the same file


def write(tmp_path: Path, text: str, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_gnc_and_vehicle_can_be_chosen(tmp_path):
    path = write(tmp_path, 'scenario = "short"\nvehicle = "snowflake"\ndof = 4\n[gnc]\nh_final_m = 250.0\n')
    config = load(path)
    assert config.gnc == GncConfig(h_final_m=250.0)
    assert config.vehicle.name == "snowflake" and config.scenario.dof == 4 and config.scenario.model == "snowflake"
    assert config.name == "c" and config.shots == 1000  # the defaults


def test_a_relative_scenario_path_is_read_beside_the_config(tmp_path):
    shutil.copy(SCENARIO_DIR / "short.toml", tmp_path / "mine.toml")
    folder = tmp_path / "configs"
    folder.mkdir()
    config = load(write(folder, 'scenario = "../mine.toml"\n'))
    assert config.scenario.path.resolve() == (tmp_path / "mine.toml").resolve()


BAD = {
    "unknown top-level key": ('shotz = 3\n', "shotz"),
    "unknown table": ('[wnd]\nspeed_max_mps = 3.0\n', "[wnd]"),
    "unknown key in a table": ('[wind]\nspeed_maximum_mps = 3.0\n', "speed_maximum_mps"),
    "wrong type": ('[wind]\nspeed_max_mps = "fast"\n', "wind.speed_max_mps"),
    "boolean for a number": ('[start]\nnorth_sigma_m = true\n', "start.north_sigma_m"),
    "min above max": ('[wind]\nspeed_min_mps = 8.0\nspeed_max_mps = 4.0\n', "wind.speed_min_mps"),
    "fraction min above max": ('[wind]\nground_fraction_min = 0.9\nground_fraction_max = 0.5\n', "wind.ground_fraction_min"),
    "negative sigma": ('[start]\nnorth_sigma_m = -1.0\n', "start.north_sigma_m"),
    "negative bias sigma": ('[sensors]\ngyro_bias_sigma_deg_s = -0.1\n', "sensors.gyro_bias_sigma_deg_s"),
    "negative knowledge error": ('[knowledge_error]\nmax_mps = -1.0\n', "knowledge_error.max_mps"),
    "relative sigma that flips signs": ('[aerodynamics]\nsigma_rel = 0.4\n', "aerodynamics.sigma_rel"),
    "probability above one": ('[wind]\nshear_probability = 1.5\n', "wind.shear_probability"),
    "unknown turbulence level": ('[wind]\nturbulence = ["gale"]\nturbulence_weights = [1.0]\n', "wind.turbulence[0]"),
    "weights not one per level": ('[wind]\nturbulence = ["none", "light"]\nturbulence_weights = [1.0]\n',
                                  "wind.turbulence_weights"),
    "zero shots": ('shots = 0\n', "shots"),
    "negative shots": ('shots = -5\n', "shots"),
    "start below the ground at 3 sigma": ('[start]\naltitude_m = 100.0\naltitude_sigma_m = 40.0\n',
                                          "start.altitude_sigma_m"),
    "table faster than the uplink allows": ('[wind]\nspeed_max_mps = 58.0\n[knowledge_error]\nmax_mps = 5.0\n',
                                            "knowledge_error.max_mps"),
    "table with too many layers": ('[knowledge_error]\nspacing_m = 1.0\n', "knowledge_error.spacing_m"),
    "unknown gnc key": ('[gnc]\nh_finale_m = 300.0\n', "h_finale_m"),
    "bad gnc value": ('[gnc]\nh_final_m = -3.0\n', "gnc.h_final_m"),
    "unknown scenario": ('scenario = "nowhere"\n', "scenario"),
    "unknown vehicle": ('vehicle = "zeppelin"\n', "vehicle"),
    "bad dof": ('dof = 5\n', "dof"),
    "unknown fault row": ('[faults]\ngps_dropout = [[1.0, 2.0]]\n', "gps_dropout"),
    "process fault in a campaign": ('[faults]\nfsw_stalls = [[1.0, 2.0]]\n', "fsw_stalls"),
    "bad fault row": ('[faults]\ngps_jumps = [[1.0, 2.0]]\n', "faults.gps_jumps[0]"),
    "base scenario that kills a process": ('scenario = "fsw_restart"\n', "kill_fsw_below_m"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_config_is_refused_naming_the_file_and_the_key(tmp_path, case):
    text, key = BAD[case]
    base = '' if text.startswith("scenario =") else 'scenario = "default"\n'
    top, tables = (text, "") if not text.startswith("[") else ("", text)
    path = write(tmp_path, base + top + tables)
    with pytest.raises(CampaignConfigError) as info:
        load(path)
    assert str(path) in str(info.value) and key in str(info.value), str(info.value)


def test_a_campaign_flies_its_base_scenarios_sensor_faults_or_its_own(tmp_path):
    base = load(write(tmp_path, 'scenario = "gps_dropout"\n'))
    assert base.scenario.gps_dropouts == ((120.0, 5.0), (200.0, 5.0))
    own = load(write(tmp_path, 'scenario = "gps_dropout"\n[faults]\ngps_dropouts = [[60.0, 2.0]]\n'
                               'radalt_spikes = [[250.0, 3.0]]\n'))
    assert own.scenario.gps_dropouts == ((60.0, 2.0),) and own.scenario.radalt_spikes == ((250.0, 3.0),)
    assert load(write(tmp_path, 'scenario = "lossy_links"\n')).scenario.sensor_link_faults.loss == 0.2


def test_a_missing_scenario_and_bad_toml_are_refused(tmp_path):
    with pytest.raises(CampaignConfigError, match="missing key scenario"):
        load(write(tmp_path, 'shots = 3\n'))
    with pytest.raises(CampaignConfigError, match="not valid TOML"):
        load(write(tmp_path, 'shots = = 3\n', "broken.toml"))
    with pytest.raises(CampaignConfigError, match="unknown campaign config 'gusty'.*calm, smoke, thesis_lqr_calm, thesis_lqr_windy, thesis_mpc_windy, thesis_pid_calm, windy"):
        load("gusty")


def test_a_folder_named_like_a_shipped_config_does_not_hide_it(tmp_path, monkeypatch):
    (tmp_path / "windy").mkdir()  # e.g. the output of an earlier `parafoil-mc run --out windy`
    monkeypatch.chdir(tmp_path)
    config = load("windy")
    assert config.path.name == "windy.toml" and config.path.is_file()


def test_the_cli_refuses_a_bad_config_before_any_shot_flies(tmp_path, capsys):
    path = write(tmp_path, SMOKE.replace("[aerodynamics]\nsigma_rel = 0.05", "[aerodynamics]\nsigma_rel = -0.05"))
    out = tmp_path / "campaign"
    assert cli.main(["run", "--config", str(path), "--out", str(out)]) == 2
    assert f"parafoil-mc: {path}: aerodynamics.sigma_rel = -0.05" in capsys.readouterr().err
    assert not out.exists()  # refused before the folder (or any shot) was made
