"""The unusual paths of the submode manager and the TERGUID logic (thesis 6.2 and 6.3), each
forced by its scenario and flown lockstep through ``parafoil-gcs launch``; every assertion is on
what the flight software told the ground over MAVLink (PARAFOIL_SUBMODE_CHANGE with its
height, PARAFOIL_GUIDANCE's books), as the launcher's summary keeps it."""

import json

from tests.e2e.helpers import gcs, project_processes, run


def _launch(tmp_path, name):
    result = run(gcs("launch", "--scenario", name, "--summary", str(tmp_path / "summary.json"), "--quiet"), tmp_path)
    assert result.returncode == 0, result.stderr
    assert project_processes() == []
    summary = json.loads((tmp_path / "summary.json").read_text())
    return summary, [m["submode"] for m in summary["submodes"]], summary["guidance"]


def test_no_optimal_plan_at_1500_m_forces_terguid_at_800_m_with_the_backup(tmp_path):
    summary, modes, books = _launch(tmp_path, "forced_terguid")
    assert modes[:3] == ["HOMING", "TERGUID", "FLARE"] and "ENEMNG" not in modes
    entry = summary["submodes"][1]
    assert 780.0 < entry["height_m"] <= 800.0  # h_LimE2T, not h_ThrsE2T: no optimal plan above it
    assert books["backup_entries"] >= 1 and books["backup_recoveries"] == 0
    assert books["plan_status"] == "backup" and books["plan_method"] == "point_to_target"


def test_sub_optimal_plans_wait_for_five_failed_searches_and_the_backup_recovers(tmp_path):
    _, modes, books = _launch(tmp_path, "suboptimal_plan")
    assert modes[:2] == ["HOMING", "TERGUID"] and "FLARE" in modes
    assert books["suboptimal_accepted"] >= 1
    assert books["suboptimal_after"] >= 5  # SuboptimalTrgThrs = 5 of the scenario's [gnc]
    assert books["backup_entries"] >= 1 and books["backup_recoveries"] >= 1
    assert books["searches"] > 100


def test_a_heading_off_the_approach_at_400_m_goes_from_terguid_to_the_flare(tmp_path):
    summary, modes, _ = _launch(tmp_path, "late_turn")
    # no FINAL: the gate at 400 m said no (LANDED may come after the simulator has stopped)
    assert modes[:3] == ["HOMING", "TERGUID", "FLARE"] and "FINAL" not in modes
    assert summary["submodes"][2]["height_m"] <= 10.0
    assert summary["touchdown"]["miss_m"] < 100.0
