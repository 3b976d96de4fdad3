"""How well a campaign's figures are known (simulator/campaign/uncertainty.py): bootstrap
intervals that hold the figure and narrow with more shots, the pairing of two campaigns flown
on the same draws, and the paired difference that resolves what the separate intervals cannot;
then the same in a written report and its summary.json."""

import json
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from simulator.campaign import uncertainty
from simulator.campaign.report import nearest_rank, percentile, statistics, write_report
from tests.campaign.test_report import write_jsonl


def campaign(n, seed=0, scale=1.0, wind=2.0, shift_x=0.0):
    """A synthetic campaign table of ``n`` landed shots: touchdowns from a normal spread of 60 m
    per axis (times ``scale``, plus ``shift_x`` along the approach), headings, and one drawn
    dispersion column ``d_wind`` (the same for every shot unless ``wind`` varies)."""
    rng = np.random.default_rng(seed)
    x = scale * rng.normal(0.0, 60.0, n) + shift_x
    y = scale * rng.normal(0.0, 60.0, n)
    rows = [{"shot": k, "seed": 3, "landed": True, "north_m": float(x[k]), "east_m": float(y[k]),
             "miss_m": float(math.hypot(x[k], y[k])), "heading_err_deg": float(rng.normal(0.0, 20.0)),
             "d_wind": wind, "d_turbulence": "light"} for k in range(n)]
    return rows


def table(rows):
    columns = {name: np.array([row[name] for row in rows]) for name in rows[0]}
    columns["landed"] = columns["landed"].astype(bool)
    return columns


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e4, 1e4, allow_nan=False), min_size=1, max_size=50),
       st.sampled_from([50.0, 68.27, 99.0, 99.73]))
def test_the_resampled_percentile_is_the_reports_nearest_rank(values, q):
    ordered = np.sort(np.array(values))
    assert nearest_rank(ordered, q) == percentile(values, q)
    with_nan = np.sort(np.array(values + [math.nan, math.nan]))
    assert uncertainty._nearest_rank_finite(with_nan[None, :], q)[0] == percentile(values, q)


def test_intervals_hold_the_figure_narrow_with_more_shots_and_are_reproducible():
    few, many = table(campaign(40)), table(campaign(800, seed=1))
    small, large = uncertainty.figure_intervals(few), uncertainty.figure_intervals(many)
    assert small == uncertainty.figure_intervals(few)  # seeded: the same report every time
    stats = statistics(few)
    for key, _ in uncertainty.FIGURES:
        low, high = small[key]
        assert low <= stats[key] <= high, key
    for key in ("sigma1_m", "cep_m", "heading_err_p50_deg"):
        width_small = small[key][1] - small[key][0]
        width_large = large[key][1] - large[key][0]
        assert width_large < 0.5 * width_small, key  # about 1/sqrt(20) of it
    # the true 1-sigma radius of a 60 m circular normal spread: 60 sqrt(-2 ln(1 - 0.6827)) = 90.9 m
    assert large["sigma1_m"][0] < 90.9 < large["sigma1_m"][1]
    assert uncertainty.figure_intervals(few, resamples=0)["sigma1_m"] is None


def test_the_paired_difference_resolves_what_the_separate_intervals_cannot():
    """Campaign b lands every shot 8 % further from the mean point than a: the two 1-sigma
    intervals overlap, the paired one is 8 % of a's 1-sigma, narrow and clear of 0."""
    a, b = table(campaign(60)), table(campaign(60, scale=1.08))
    ia, ib = uncertainty.figure_intervals(a), uncertainty.figure_intervals(b)
    assert ia["sigma1_m"][1] > ib["sigma1_m"][0]  # the separate intervals overlap
    pair = uncertainty.pairing(a, b)
    assert pair.paired and "60 shots in common, the same draws, 60 landed in both" in pair.reason
    diff = uncertainty.paired_differences(a, b, pair)["sigma1_m"]
    assert math.isclose(diff["delta"], 0.08 * diff["a"], rel_tol=1e-9)
    low, high = diff["interval"]
    assert 0.0 < low <= diff["delta"] <= high and diff["resolved"]
    # the same campaign against itself: zero, with a zero-width interval, not resolved
    same = uncertainty.paired_differences(a, a, uncertainty.pairing(a, a))
    assert all(d["delta"] == 0.0 and d["interval"] == (0.0, 0.0) and not d["resolved"] for d in same.values())
    # a 3-sigma below 371 shots is the largest radial distance: never called resolved
    assert not uncertainty.paired_differences(a, b, pair)["sigma3_m"]["resolved"]


def test_only_the_same_draws_are_paired_and_the_reason_is_given():
    a = table(campaign(20))
    other_wind = table(campaign(20, wind=3.0))
    pair = uncertainty.pairing(a, other_wind)
    assert not pair.paired and pair.reason == "the draws differ (d_wind of shot 0)"
    assert uncertainty.paired_differences(a, other_wind, pair) == {}
    moved = table([dict(row, seed=4) for row in campaign(20)])
    assert uncertainty.pairing(a, moved).reason == "no shot in common (seed and shot index)"
    bare = table([{k: v for k, v in row.items() if not k.startswith("d_")} for row in campaign(20)])
    assert uncertainty.pairing(a, bare).reason == "the two tables draw different dispersions"
    assert uncertainty.pairing(bare, bare).reason == "no drawn dispersions to compare"
    # shots that did not land in one of the two are left out of the pairing
    rows = campaign(20)
    rows[3] = dict(rows[3], landed=False)
    partial = uncertainty.pairing(a, table(rows))
    assert partial.paired and partial.rows_a.size == 19 and 3 not in partial.rows_a


def test_a_report_gives_the_intervals_and_the_shot_for_shot_differences(tmp_path):
    a = write_jsonl(tmp_path / "a", campaign(60), meta={"config": "windy", "seed": 3, "shots": 60})
    b = write_jsonl(tmp_path / "b", campaign(60, scale=1.08), meta={"config": "windy_b", "seed": 3, "shots": 60})
    c = write_jsonl(tmp_path / "c", campaign(60, wind=5.0), meta={"config": "other", "seed": 3, "shots": 60})
    write_report([a, b, c], tmp_path / "out")
    text = (tmp_path / "out" / "report.md").read_text()
    assert "## How well the figures are known" in text and "## Shot for shot against windy" in text
    row_b = next(line for line in text.splitlines() if line.startswith("| windy_b | 60 shots in common"))
    sigma1_cell = row_b.split(" | ")[2]
    assert sigma1_cell.startswith("**+") and sigma1_cell.endswith("]**")  # resolved, bold
    assert "| other | not paired: the draws differ (d_wind of shot 0) | n/a |" in text
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    first, second, third = summary["campaigns"]
    assert "against_first" not in first and len(first["intervals"]["sigma1_m"]) == 2
    assert second["against_first"]["paired"] and second["against_first"]["differences"]["sigma1_m"]["resolved"]
    assert third["against_first"] == {"paired": False, "reason": "the draws differ (d_wind of shot 0)",
                                      "differences": {}}
    write_report([a, b], tmp_path / "none", resamples=0)
    section = (tmp_path / "none" / "report.md").read_text().split("## How well the figures are known")[1]
    section = section.split("## Flight books")[0]
    assert "No intervals (`--bootstrap 0`)." in section and " [" not in section
    assert "| windy_b | 60 shots in common, the same draws, 60 landed in both | +" in section
