"""A campaign shot through the three real processes (issue 9, item 4, ``--hil``): the shot flown
in-process by a 1-shot ``smoke`` campaign and the same shot flown by
``simulator.campaign.hil.fly_hil`` (``parafoil-gcs launch`` with the shot's scenario file and
``--sim-campaign DIR --sim-shot K``: hub, flight software and simulator over loopback,
lockstep) land on the same touchdown; and the simulator and the launcher refuse a bad shot
naming the folder, the shot or the option. Every file lives in tmp_path; every process a test
starts is gone when it ends."""

from __future__ import annotations

import json
import math
import sys

import pytest

from links.scenario import load as load_scenario
from simulator import app as sim_app
from simulator.campaign.config import load as load_config
from simulator.campaign.hil import ShotInputError, fly_hil, load_shot, write_scenario
from simulator.campaign.runner import read_rows, run_campaign
from tests.e2e.helpers import gcs, project_processes, run

SEED = 5
SHOT = 0
AGREE_M = 3.0
"""The two touchdowns lie within this (m). The in-process link quantises as the wire does, so
they agree to the touchdown message's float32 and the row's millimetre rounding (measured: 0 m,
the same millimetres); a few metres is the issue's bound. A simulator that left out part of the
shot lands farther off: this shot without its sensor biases 5.6 m away, without its dispersed
vehicle and sensors 18 m."""


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A 1-shot smoke campaign of seed SEED flown in-process (one local worker); its folder and row."""
    out = tmp_path_factory.mktemp("hil") / "campaign"
    summary = run_campaign(load_config("smoke"), SEED, out, shots=1, workers=1, progress=False)
    assert summary["done"] == 1 and summary["errors"] == 0, summary
    return out, read_rows(out)[SHOT]


def test_a_shot_through_the_three_processes_lands_where_the_in_process_shot_did(campaign, tmp_path):
    """Through ``parafoil-mc replay DIR --shot K --hil`` (which calls ``fly_hil``)."""
    out, row = campaign
    assert row["landed"], row
    result = run([sys.executable, "-m", "simulator.campaign.cli", "replay", str(out), "--shot", str(SHOT), "--hil",
                  "--work", str(tmp_path)], tmp_path, 300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "m from its in-process touchdown" in result.stderr
    summary = json.loads(result.stdout)
    assert summary["landed"] and summary["mode"] == "lockstep", summary
    td = summary["touchdown"]
    dn, de = td["north_m"] - row["north_ned_m"], td["east_m"] - row["east_ned_m"]
    print(f"\nshot {SHOT} of smoke seed {SEED}: in-process touchdown ({row['north_ned_m']}, {row['east_ned_m']}) m NED, "
          f"HIL ({td['north_m']}, {td['east_m']}) m; difference ({dn:+.4f}, {de:+.4f}) m, "
          f"{math.hypot(dn, de):.4f} m; flight time {row['flight_s']} s in-process, {td['t_s']} s HIL")
    assert math.hypot(dn, de) <= AGREE_M
    assert abs(td["t_s"] - row["flight_s"]) <= 0.5
    sim_log = (tmp_path / "logs" / "sim.log").read_text()
    assert f"campaign smoke seed {SEED} shot {SHOT}" in sim_log  # the simulator flew the campaign's shot
    assert "changed since the campaign ran" not in sim_log
    assert load_scenario(str(tmp_path / f"shot{SHOT}.toml")).seed == row["d_world_seed"]
    assert project_processes() == []


# ---------------------------------------------------------------------------------------- bad input


def refused(result, code: int, *words: str) -> None:
    assert result.returncode == code, (result.returncode, result.stderr[-2000:])
    for word in words:
        assert word in result.stderr, (word, result.stderr[-2000:])
    assert "Traceback" not in result.stderr + result.stdout


def test_the_simulator_process_refuses_a_shot_out_of_range(campaign, tmp_path):
    out, _ = campaign
    refused(run([sys.executable, "-m", "simulator.app", "--campaign", str(out), "--shot", "1"], tmp_path, 60), 2,
            f"parafoil-sim: shot 1: the campaign in {out} has shots 0 to 0")


@pytest.mark.parametrize("case", ["missing folder", "no campaign", "no shot", "no folder", "seed", "other scenario",
                                  "negative shot"])
def test_the_simulator_refuses_a_bad_campaign_shot_at_start(case, campaign, tmp_path, capsys):
    """Through the simulator's main (in this process: each refusal comes before any link opens)."""
    out, _ = campaign
    empty = tmp_path / "empty"
    empty.mkdir()
    argv, words = {
        "missing folder": (["--campaign", str(tmp_path / "nope"), "--shot", "0"], f"{tmp_path / 'nope'}: no such campaign folder"),
        "no campaign": (["--campaign", str(empty), "--shot", "0"], f"{empty / 'campaign.json'}: no campaign here"),
        "no shot": (["--campaign", str(out)], "--campaign DIR and --shot K go together"),
        "no folder": (["--shot", "0"], "--campaign DIR and --shot K go together"),
        "seed": (["--campaign", str(out), "--shot", "0", "--seed", "3"], "--seed: a campaign shot flies its own world seed"),
        "other scenario": (["--campaign", str(out), "--shot", "0", "--scenario", "default"],
                           f"default.toml: is not the scenario of shot 0 of the campaign in {out} (differs in name, seed, "
                           "start_ned_m"),
        "negative shot": (["--campaign", str(out), "--shot", "-1"], "--shot: expected a non-negative integer, got -1"),
    }[case]
    try:
        code = sim_app.main([*argv, "--sensors", "udpout:127.0.0.1:9", "--can-channel", "ws://127.0.0.1:9/"])
    except SystemExit as exc:  # argparse
        code = exc.code
    assert code == 2
    assert words in capsys.readouterr().err


def test_the_shot_s_own_scenario_file_passes_the_simulator_s_check(campaign, tmp_path):
    out, _ = campaign
    shot = load_shot(out, SHOT)
    path = write_scenario(shot, tmp_path / "mine.toml")
    args = sim_app.build_parser().parse_args(["--campaign", str(out), "--shot", str(SHOT), "--scenario", str(path)])
    assert sim_app.campaign_shot(args).scenario == shot.scenario
    text = path.read_text().replace("[wind_table]\nversion = 1", "[wind_table]\nversion = 2")
    assert text != path.read_text()
    path.write_text(text)
    with pytest.raises(ValueError, match="differs in wind_table_version"):
        sim_app.campaign_shot(args)


def test_fly_hil_refuses_a_shot_out_of_range_before_launching(campaign, tmp_path):
    out, _ = campaign
    with pytest.raises(ShotInputError, match=f"shot 3: the campaign in {out} has shots 0 to 0"):
        fly_hil(out, 3, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_the_launcher_refuses_a_missing_campaign_folder_before_starting(tmp_path):
    refused(run(gcs("launch", "--scenario", "short", "--sim-campaign", str(tmp_path / "nope"), "--sim-shot", "0"),
                tmp_path, 60), 2, f"--sim-campaign {tmp_path / 'nope'}: no such folder")
    refused(run(gcs("launch", "--scenario", "short", "--sim-shot", "0"), tmp_path, 60), 2,
            "--sim-campaign DIR and --sim-shot K go together")
    assert project_processes() == []


def test_the_launcher_passes_the_shot_on_and_reports_the_simulator_refusing_it(campaign, tmp_path):
    """The launcher does not interpret the shot: the simulator refuses it, the launcher says so (exit 2)."""
    out, _ = campaign
    scenario = write_scenario(load_shot(out, SHOT), tmp_path / "shot.toml")
    refused(run(gcs("launch", "--scenario", str(scenario), "--sim-campaign", str(out), "--sim-shot", "4", "--quiet"),
                tmp_path, 120), 2, f"the simulator refused its input: shot 4: the campaign in {out} has shots 0 to 0")
    assert project_processes() == []
