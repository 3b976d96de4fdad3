"""Campaigns flown for real (simulator/campaign/runner.py, shot.py, cli.py): a 20-shot smoke
campaign on two local workers, the same table on one worker and on a Dask cluster, a resumed
campaign, replays, and the folder's guard against another campaign."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from simulator.campaign import cli
from simulator.campaign.config import load
from simulator.campaign.dispersions import draw_shot
from simulator.campaign.runner import read_rows, read_table, run_campaign
from simulator.campaign.shot import (
    PLAN_COLUMNS,
    SUBMODE_COLUMNS,
    TIMING_COLUMNS,
    deterministic,
    differences,
    shot_row,
)
from tests.e2e.helpers import ENV

SEED = 7
SMOKE = load("smoke")
MC = [sys.executable, "-m", "simulator.campaign.cli"]


def mc(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([*MC, *args], capture_output=True, text=True, timeout=timeout, env=ENV)


def table(rows) -> list[dict]:
    """Rows sorted by shot, timing columns left out (what must not depend on the workers)."""
    rows = rows.values() if isinstance(rows, dict) else rows
    return [deterministic(r) for r in sorted(rows, key=lambda r: r["shot"])]


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The 20-shot smoke campaign, seed 7, on two local workers, through the command line."""
    out = tmp_path_factory.mktemp("smoke") / "campaign"
    result = mc("run", "--config", "smoke", "--seed", str(SEED), "--out", str(out), "--workers", "2")
    assert result.returncode == 0, result.stderr
    return out, result


def test_a_smoke_campaign_on_two_workers_writes_its_table_summary_and_report(smoke):
    out, result = smoke
    rows = read_rows(out)
    assert sorted(rows) == list(range(20))
    stored = read_table(out)
    assert [r["shot"] for r in stored] == list(range(20))  # the Parquet table, sorted by shot
    assert stored == [rows[i] for i in range(20)]  # holds exactly the rows written as they finished
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads(result.stdout) == summary
    assert summary["done"] == 20 and summary["complete"] and summary["errors"] == 0
    assert summary["landed"] == sum(r["landed"] for r in stored) >= 18
    assert summary["statistics"]["landed"] == summary["landed"]  # the report's figures, in the summary
    assert summary["shots_per_min"] > 0
    assert "shot/s" in result.stderr or "s/shot" in result.stderr  # the progress bar, on stderr
    campaign = json.loads((out / "campaign.json").read_text())
    assert campaign["seed"] == SEED and campaign["shots"] == 20 and campaign["config"] == "smoke"
    assert (out / "config.toml").read_text() == SMOKE.text

    report = mc("report", str(out))
    assert report.returncode == 0, report.stderr
    folder = out / "report"
    assert "| smoke | 20 |" in (folder / "report.md").read_text()
    for png in ("touchdown.png", "miss_histogram.png"):
        assert (folder / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((folder / "summary.json").read_text())["campaigns"][0]["statistics"]["shots"] == 20


def test_every_row_is_consistent_with_itself(smoke):
    """The row's columns agree with each other (frames, rotations, velocities, times)."""
    out, _ = smoke
    for row in read_table(out):
        assert row["error"] == "" and row["seed"] == SEED
        assert set(SUBMODE_COLUMNS + PLAN_COLUMNS + TIMING_COLUMNS) <= set(row)
        if not row["landed"]:
            continue
        approach = row["d_approach_heading_deg"]
        assert row["miss_m"] == pytest.approx(math.hypot(row["north_ned_m"], row["east_ned_m"]), abs=1e-3)
        assert math.hypot(row["north_m"], row["east_m"]) == pytest.approx(row["miss_m"], abs=2e-3)  # a rotation
        a = math.radians(approach)
        assert row["north_m"] == pytest.approx(row["north_ned_m"] * math.cos(a) + row["east_ned_m"] * math.sin(a),
                                               abs=1e-3)
        assert math.hypot(row["v_north_mps"], row["v_east_mps"]) == pytest.approx(row["ground_speed_mps"], abs=2e-3)
        # the ground track's angle in the landing-point frame is the heading error
        track = math.degrees(math.atan2(row["v_east_mps"], row["v_north_mps"]))
        assert (track - row["heading_err_deg"] + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=0.05)
        assert -180.0 <= row["heading_err_deg"] < 180.0
        assert sum(row[c] for c in SUBMODE_COLUMNS) == pytest.approx(row["flight_s"], abs=0.05)
        assert row["t_terguid_s"] > 0.0 and sum(row[c] for c in PLAN_COLUMNS) > 0
        assert abs(row["frames"] - 25.0 * row["flight_s"]) <= 2
        assert row["backup_used"] == (row["backup_from_height_m"] is not None)


def test_a_failed_flight_is_a_row_with_the_same_columns(smoke):
    out, _ = smoke
    failed = shot_row(draw_shot(SMOKE, SEED, 3), None, "RuntimeError: boom")
    assert list(failed) == list(read_rows(out)[3])
    assert failed["landed"] is False and failed["error"] == "RuntimeError: boom" and failed["miss_m"] is None


def test_the_same_seed_gives_the_same_table_on_one_worker(smoke, tmp_path):
    out, _ = smoke
    summary = run_campaign(SMOKE, SEED, tmp_path / "one", shots=3, workers=1, progress=False)
    assert summary["complete"] and summary["shots_flown"] == 3
    assert table(read_table(tmp_path / "one")) == table(read_table(out))[:3]


def test_the_same_seed_gives_the_same_table_on_a_dask_cluster(smoke, tmp_path):
    from dask.distributed import LocalCluster

    out, _ = smoke
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        summary = run_campaign(SMOKE, SEED, tmp_path / "dask", shots=4, scheduler=cluster.scheduler_address,
                               progress=False)
    assert summary["complete"] and summary["shots_flown"] == 4
    assert table(read_table(tmp_path / "dask")) == table(read_table(out))[:4]


def test_an_interrupted_campaign_resumes_to_the_uninterrupted_table(smoke, tmp_path):
    out, _ = smoke
    folder = tmp_path / "resumed"
    argv = [*MC, "run", "--config", "smoke", "--seed", str(SEED), "--shots", "5", "--out", str(folder),
            "--workers", "2", "--no-progress"]
    # started the way a background job without job control starts (``nohup parafoil-mc run ... &``,
    # ``bash .ci/run &``): SIGINT ignored, which Python leaves ignored unless the campaign handles it
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        deadline = time.monotonic() + 240
        lines = folder / "shots.jsonl"
        while not (lines.exists() and lines.read_bytes().count(b"\n") >= 2):
            assert proc.poll() is None and time.monotonic() < deadline, "the campaign ended before 2 shots"
            time.sleep(0.2)
        os.kill(proc.pid, signal.SIGINT)  # Ctrl-C
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "interrupted after" in stderr and "rerun the same command to resume" in stderr
    partial = read_rows(folder)
    assert 2 <= len(partial) < 5
    assert table(read_table(folder)) == table(partial)  # a valid partial result
    assert json.loads((folder / "summary.json").read_text())["complete"] is False
    reference = table(read_table(out))[:5]
    assert table(partial) == [reference[i] for i in sorted(partial)]

    again = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=ENV)
    assert again.returncode == 0, again.stderr
    summary = json.loads(again.stdout)
    assert summary["complete"] and summary["shots_flown"] == 5 - len(partial)  # the done ones were skipped
    assert table(read_table(folder)) == reference


def test_a_replayed_shot_reproduces_its_row_exactly_with_its_recording(smoke, tmp_path):
    out, _ = smoke
    rrd = tmp_path / "shot5.rrd"
    result = mc("replay", str(out), "--shot", "5", "--rrd", str(rrd))
    assert result.returncode == 0, result.stderr
    assert deterministic(json.loads(result.stdout)) == deterministic(read_rows(out)[5])
    assert "equals the stored row exactly" in result.stderr
    schema = RrdReader(rrd).store().schema()
    entities = {col.entity_path for col in schema.component_columns()}
    assert {"/truth/position", "/truth/path", "/truth/wind", "/truth/altitude_m", "/fsw/nav/position",
            "/fsw/nav/path", "/fsw/nav/wind", "/fsw/modes/submode", "/fsw/modes/submode_name",
            "/fsw/guidance/planned_path", "/landing/point", "/landing/approach", "/campaign/row"} <= entities
    assert "sim_time" in {col.name for col in schema.index_columns()}


def test_rows_that_differ_are_told_apart_by_column(smoke):
    out, _ = smoke
    row = read_rows(out)[2]
    assert differences(row, dict(row)) == []
    assert differences(row, {**row, "wall_s": row["wall_s"] + 1.0}) == []  # timing is not compared
    assert differences(row, {**row, "miss_m": row["miss_m"] + 1e-9}) == ["miss_m"]
    assert differences(row, {**row, "landed": 1}) == ["landed"]  # a value of another type
    assert differences(row, {k: v for k, v in row.items() if k != "d_mass_rel"}) == ["d_mass_rel"]


def test_a_finished_campaign_run_again_flies_nothing(smoke, capsys):
    out, _ = smoke
    before = (out / "shots.jsonl").read_bytes()
    assert cli.main(["run", "--config", "smoke", "--seed", str(SEED), "--out", str(out), "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["shots_flown"] == 0
    assert (out / "shots.jsonl").read_bytes() == before


def test_a_folder_of_another_campaign_and_bad_arguments_are_refused(smoke, tmp_path, capsys):
    out, _ = smoke
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert cli.main(["run", "--config", "smoke", "--seed", str(SEED + 1), "--out", str(out)]) == 2
    assert f"{out / 'campaign.json'}: holds the campaign of seed {SEED}" in capsys.readouterr().err
    assert cli.main(["run", "--config", "calm", "--seed", str(SEED), "--out", str(out)]) == 2
    assert "holds a campaign of another config" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before  # left as it was
    for argv, message in ((["replay", str(tmp_path / "none"), "--shot", "1"], "no such campaign folder"),
                          (["report", str(tmp_path / "none")], "no such campaign folder"),
                          (["replay", str(tmp_path), "--shot", "1"], "no campaign here"),
                          (["replay", str(out), "--shot", "20"], "has shots 0 to 19"),
                          (["report", str(out), "--out", str(out)], "is a campaign folder"),
                          (["replay", str(out), "--shot", "1", "--hil", "--work", str(out / "shots.jsonl")],
                           "is a file, expected a folder")):
        assert cli.main(argv) == 2, argv
        assert message in capsys.readouterr().err
    for argv in (["run", "--config", "smoke", "--out", str(out), "--shots", "0"],
                 ["run", "--config", "smoke", "--out", str(out), "--workers", "-1"],
                 ["replay", str(out)]):
        with pytest.raises(SystemExit) as info:
            cli.main(argv)
        assert info.value.code == 2 and "parafoil-mc" in capsys.readouterr().err


def test_the_console_script_is_installed():
    script = Path(sys.executable).parent / "parafoil-mc"
    result = subprocess.run([str(script), "run", "--help"], capture_output=True, text=True, timeout=60, env=ENV)
    assert result.returncode == 0 and "--scheduler" in result.stdout


def test_a_worker_that_fails_under_a_shot_is_a_worker_error_naming_the_shot():
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    from simulator.campaign.runner import WorkerError, _result

    done = Future()
    done.set_result({"shot": 4})
    assert _result(done, 4) == {"shot": 4}
    broken = Future()
    broken.set_exception(BrokenProcessPool("a child process terminated abruptly"))
    with pytest.raises(WorkerError, match="shot 4: the worker failed .BrokenProcessPool"):
        _result(broken, 4)
