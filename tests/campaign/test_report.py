"""The landing-dispersion report (simulator/campaign/report.py) on synthetic campaign
directories: statistics against hand-computed values, the files' errors, the figures and
the Table-8-style Markdown for one campaign and for two side by side."""

import json
import math

import matplotlib.image
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from simulator.campaign.report import (ReportError, is_maximum, load_shots, percentile, statistics,
                                       write_report)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def shot(k, north, east, landed=True, **extra):
    row = {"shot": k, "seed": 1000 + k, "landed": landed, "north_m": north, "east_m": east,
           "miss_m": None if north is None else math.hypot(north, east)}
    row.update(extra)
    return row


def write_jsonl(directory, rows, meta=None, tail=""):
    directory.mkdir(parents=True, exist_ok=True)
    text = "".join(json.dumps(row) + "\n" for row in rows) + tail
    (directory / "shots.jsonl").write_text(text)
    if meta is not None:
        (directory / "campaign.json").write_text(json.dumps(meta))
    return directory


def write_parquet(directory, rows, meta=None):
    directory.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(rows), directory / "shots.parquet")
    if meta is not None:
        (directory / "campaign.json").write_text(json.dumps(meta))
    return directory


def along_the_mean_line():
    """Ten shots on the line from the landing point through the mean (30, 40) (|mean| = 50),
    in pairs at 1..5 m either side of it: radial distances about the mean 1,1,2,2,...,5,5 and
    misses 45..55 without 50."""
    u = np.array([0.6, 0.8])
    rows = []
    for i, r in enumerate([1, 2, 3, 4, 5]):
        for j, d in enumerate((50 + r, 50 - r)):
            north, east = d * u
            heading = [10.0, -20.0, 30.0, -40.0, 50.0, -60.0, 70.0, -80.0, 90.0, -175.0][2 * i + j]
            rows.append(shot(2 * i + j, float(north), float(east), heading_err_deg=heading,
                             backup_used=(2 * i + j) in (1, 4, 7), v_north_mps=5.0, v_east_mps=1.0,
                             ground_speed_mps=5.1, sink_mps=2.0, t_TERGUID_s=100.0 + i, plans_optimal=5,
                             solve_ms_p99=3.0 + i, frame_ms_p99=1.5, flight_s=300.0))
    return rows


def test_statistics_of_shots_along_the_line_through_the_mean(tmp_path):
    s = statistics(load_shots(write_jsonl(tmp_path / "c", along_the_mean_line())))
    assert (s["shots"], s["landed"], s["not_landed"]) == (10, 10, 0)
    assert s["mean_x_m"] == pytest.approx(30.0) and s["mean_y_m"] == pytest.approx(40.0)
    assert s["mean_offset_m"] == pytest.approx(50.0)
    # radial about the mean, sorted 1,1,2,2,3,3,4,4,5,5: rank ceil(6.827) = 7 -> 4; rank 10 -> 5
    assert s["sigma1_m"] == pytest.approx(4.0) and s["sigma3_m"] == pytest.approx(5.0)
    assert s["sigma3_is_max"] is True
    assert s["rms_radial_m"] == pytest.approx(math.sqrt(11.0))  # 2 (1 + 4 + 9 + 16 + 25) / 10
    # misses sorted 45 46 47 48 49 51 52 53 54 55: rank 5 -> 49; the 99.87 % is the largest
    assert s["cep_m"] == pytest.approx(49.0)
    assert s["p9987_m"] == pytest.approx(55.0) and s["p9987_is_max"] is True
    assert s["within_requirement_pct"] == 100.0
    # |heading error| sorted 10 20 ... 90 175: rank 5 -> 50, rank ceil(9.9) = 10 -> 175
    assert s["heading_err_p50_deg"] == 50.0 and s["heading_err_p99_deg"] == 175.0
    assert s["backup_rate_pct"] == pytest.approx(30.0)
    books = s["books"]
    assert books["submode_mean_s"] == {"TERGUID": pytest.approx(102.0)} and books["plans_total"] == {"optimal": 50.0}
    assert books["solve_ms_p99_worst"] == 7.0 and books["ground_speed_mps"] == {"p50": 5.1, "max": 5.1}


def test_statistics_of_shots_on_a_circle_about_an_offset_mean(tmp_path):
    """Four shots 5 m from the mean (30, 40): along the line to the landing point (misses 55
    and 45) and across it (misses sqrt(50^2 + 5^2) twice); 200 m away, one outside 150 m."""
    rows = [shot(0, 33.0, 44.0), shot(1, 27.0, 36.0), shot(2, 34.0, 37.0), shot(3, 26.0, 43.0)]
    s = statistics(load_shots(write_jsonl(tmp_path / "c", rows)))
    assert s["mean_offset_m"] == pytest.approx(50.0)
    assert s["sigma1_m"] == pytest.approx(5.0) and s["sigma3_m"] == pytest.approx(5.0)
    assert s["rms_radial_m"] == pytest.approx(5.0)
    assert s["cep_m"] == pytest.approx(math.sqrt(2525.0)) and s["p9987_m"] == pytest.approx(55.0)
    far = [shot(k, 200.0 + x, y) for k, (x, y) in enumerate([(-5, 0), (5, 0), (0, -5), (0, 5)])]
    far[0] = shot(0, 140.0, 0.0)  # mean now (198.75, 0)
    s = statistics(load_shots(write_jsonl(tmp_path / "far", far)))
    assert s["within_requirement_pct"] == 25.0
    assert s["heading_err_p50_deg"] is None and s["backup_rate_pct"] is None  # columns absent


def test_shots_that_did_not_land_are_left_out_of_the_accuracy_figures(tmp_path):
    rows = along_the_mean_line()
    rows += [shot(10, None, None, landed=False), shot(11, 5000.0, -3000.0, landed=False, backup_used=True)]
    s = statistics(load_shots(write_jsonl(tmp_path / "c", rows)))
    assert (s["shots"], s["landed"], s["not_landed"]) == (12, 10, 2)
    assert s["sigma1_m"] == pytest.approx(4.0) and s["cep_m"] == pytest.approx(49.0)
    assert s["mean_offset_m"] == pytest.approx(50.0) and s["within_requirement_pct"] == 100.0
    assert s["backup_rate_pct"] == pytest.approx(100.0 * 4 / 11)  # shot 10 has no value


def test_nearest_rank_percentile_and_when_it_is_the_maximum():
    values = np.arange(1, 1001, dtype=float)
    assert percentile(values, 99.87) == 999.0 and percentile(values, 50.0) == 500.0
    assert percentile(values[:769], 99.87) == 769.0 and is_maximum(769, 99.87)
    assert not is_maximum(770, 99.87) and percentile(values[:770], 99.87) == 769.0
    assert is_maximum(370, 99.73) and not is_maximum(371, 99.73)
    assert percentile([], 50.0) is None


def test_a_missing_required_column_is_named_with_the_file(tmp_path):
    rows = [{k: v for k, v in shot(k, 1.0, 2.0).items() if k != "miss_m"} for k in range(3)]
    for directory in (write_jsonl(tmp_path / "j", rows), write_parquet(tmp_path / "p", rows)):
        with pytest.raises(ReportError, match=r"shots\.(jsonl|parquet): no column 'miss_m'"):
            load_shots(directory)


def test_bad_files_are_refused_with_file_and_line(tmp_path):
    with pytest.raises(ReportError, match="no such campaign directory"):
        load_shots(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ReportError, match="no shots.parquet or shots.jsonl"):
        load_shots(tmp_path / "empty")
    bad = write_jsonl(tmp_path / "bad", [shot(0, 1.0, 1.0)], tail='{"shot": 1,\n' + json.dumps(shot(2, 1.0, 1.0)) + "\n")
    with pytest.raises(ReportError, match=r"bad/shots\.jsonl:2: not a JSON object"):
        load_shots(bad)
    twice = write_jsonl(tmp_path / "twice", [shot(0, 1.0, 1.0), shot(0, 2.0, 2.0)])
    with pytest.raises(ReportError, match="shot 0 appears more than once"):
        load_shots(twice)
    lost = write_jsonl(tmp_path / "lost", [shot(0, None, None, landed=True)])
    with pytest.raises(ReportError, match="shot 0 landed but has no finite north_m"):
        load_shots(lost)


def test_a_shot_being_appended_is_skipped_and_parquet_is_read_first(tmp_path):
    live = write_jsonl(tmp_path / "live", [shot(1, 3.0, 4.0), shot(0, 0.0, 1.0)], tail='{"shot": 2, "lan')
    table = load_shots(live)
    assert table["shot"].tolist() == [0, 1] and table["miss_m"].tolist() == [1.0, 5.0]
    assert table["landed"].dtype == bool
    write_parquet(live, [shot(k, 1.0, 0.0) for k in range(5)])
    assert load_shots(live)["shot"].tolist() == [0, 1, 2, 3, 4]


def check_png(path, min_width=300):
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[1] >= min_width and image.shape[0] >= 200
    return image


def test_a_report_of_two_campaigns_side_by_side(tmp_path):
    calm = write_parquet(tmp_path / "calm", along_the_mean_line(), meta={"config": "calm", "seed": 7, "shots": 10})
    windy_rows = [shot(k, 20.0 * math.cos(k), 120.0 * math.sin(k), heading_err_deg=5.0 * k,
                       v_north_mps=4.0, v_east_mps=float(k % 3 - 1)) for k in range(20)]
    windy_rows.append(shot(20, None, None, landed=False))
    windy = write_jsonl(tmp_path / "windy", windy_rows, meta={"config": {"name": "windy"}, "seed": 7, "shots": 21})
    out = tmp_path / "report"
    result = write_report([calm, windy], out)
    assert list(result) == ["calm", "windy"]
    assert result["calm"]["cep_m"] == pytest.approx(49.0) and result["windy"]["not_landed"] == 1
    one = check_png(out / "touchdown.png")
    check_png(out / "miss_histogram.png")
    text = (out / "report.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| calm |") or line.startswith("| windy |")]
    assert len(rows) == 7  # Table 8 style, intervals and flight books, one row each; windy against calm
    calm_row = rows[0].split(" | ")
    assert calm_row[1:9] == ["10", "10", "4.0", "5.0 (max)", "3.3", "49.0", "55.0 (max)", "30.0, 40.0 (50.0)"]
    assert rows[0].endswith("| 50.0 / 175.0 | 30.0 | 100.0 |")
    assert "| windy | 21 | 20 |" in text and "| n/a |" in text  # windy has no backup_used column
    assert "1 of 21 shots did not land" in text and "68.27 %" in text and "99.73 %" in text
    for case in ("| PID without wind | 43.1 | 132.4 |", "| LQR without wind | 25.6 | 47.8 |",
                 "| LQR with wind | 62.3 | 146.0 |"):
        assert case in text
    assert "| windy | not paired: no drawn dispersions to compare | n/a |" in text
    summary = json.loads((out / "summary.json").read_text())
    assert [c["label"] for c in summary["campaigns"]] == ["calm", "windy"]
    assert summary["campaigns"][0]["statistics"]["sigma1_m"] == pytest.approx(4.0)
    write_report([calm], tmp_path / "single", labels=["LQR calm"])
    single = check_png(tmp_path / "single" / "touchdown.png")
    assert one.shape[1] > 1.5 * single.shape[1]  # two panels side by side
    assert "| LQR calm | 10 |" in (tmp_path / "single" / "report.md").read_text()


def test_a_partial_campaign_with_only_its_jsonl_is_reported(tmp_path):
    rows = [shot(k, float(k), -float(k)) for k in range(3)] + [shot(3, None, None, landed=False)]
    partial = write_jsonl(tmp_path / "partial", rows, meta={"config": "configs/smoke.toml", "seed": 1, "shots": 20})
    result = write_report([partial, partial], tmp_path / "out")
    assert list(result) == [f"smoke ({partial})", f"smoke ({partial})'"]
    text = (tmp_path / "out" / "report.md").read_text()
    assert "| 4 of 20 (partial) | 3 |" in text
    check_png(tmp_path / "out" / "touchdown.png")
    nothing = write_jsonl(tmp_path / "nothing", [shot(0, None, None, landed=False)])
    assert write_report([nothing], tmp_path / "out2")["nothing"]["sigma1_m"] is None
    check_png(tmp_path / "out2" / "touchdown.png")
    assert "| nothing | 1 | 0 | n/a |" in (tmp_path / "out2" / "report.md").read_text()
