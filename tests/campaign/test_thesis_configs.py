"""The thesis' three Table 8 cases, and its wind case with the MPC, as shipped campaign configs
(issue 10): each holds the
dispersions of its base config (same seeds, same shots) and flies the thesis' GNC (its tracker,
SPO then TPO, Final Corrections off); each runs at smoke size here, the 1000-shot campaigns on
demand (README)."""

from __future__ import annotations


import pytest

from flightsw.config import TRACKER_CODES
from simulator.campaign.config import load
from simulator.campaign.dispersions import draw_shot
from simulator.campaign.runner import read_table, run_campaign

CASES = {"thesis_pid_calm": ("calm", "pid"), "thesis_lqr_calm": ("calm", "lqr"), "thesis_lqr_windy": ("windy", "lqr"),
         "thesis_mpc_windy": ("windy", "mpc")}
SHOTS = 1


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_thesis_case_is_its_base_campaign_with_the_thesis_gnc(name):
    base_name, tracker = CASES[name]
    config, base = load(name), load(base_name)
    assert TRACKER_CODES[config.gnc.tracker] == tracker
    assert config.gnc.guidance_fallback == 0 and config.gnc.final_corrections == 0
    assert config.gnc.opt_sol_cycles == 15  # re-plan every 6 s
    for field in ("scenario", "start", "mass", "aero", "sensors", "wind", "knowledge", "shots"):
        assert getattr(config, field) == getattr(base, field), field
    # the same seeds draw the same shots as the base campaign
    assert draw_shot(config, 0, 7).drawn == draw_shot(base, 0, 7).drawn


@pytest.mark.parametrize("name", [name if name == "thesis_mpc_windy" else pytest.param(name, marks=pytest.mark.slow)
                                  for name in sorted(CASES)])
def test_a_thesis_case_flies_at_smoke_size(tmp_path, name):
    """The MPC case in the default run; the others on demand (-m slow): their trackers land the
    default flight in tests/flightsw/control/test_pcon_trackers.py, and every case's
    configuration is checked above."""
    summary = run_campaign(load(name), 0, tmp_path / name, shots=SHOTS, workers=1, progress=False)
    rows = read_table(tmp_path / name)
    assert summary["complete"] and summary["errors"] == 0 and len(rows) == SHOTS
    assert all(r["landed"] for r in rows)
    assert all(r["t_final_s"] == 0.0 for r in rows)  # Final Corrections off: TERGUID to the flare
    assert all(r["plans_optimal"] > 0 for r in rows)
