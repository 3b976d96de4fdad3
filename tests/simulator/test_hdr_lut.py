"""The delta_a -> heading-rate look-up table (simulator/hdr_lut.py, thesis Fig. 3-3): the one the
flight software ships is the vehicle file's, and PCON uses it when asked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsw.config import GncConfig
from flightsw.control import hdr_lut_data
from flightsw.control.heading import ControlInput, HeadingControl, shipped_hdr_lut
from flightsw.modes.submode import Submode
from simulator.app import main as sim_main
from simulator.dynamics import make_model
from simulator.hdr_lut import build_hdr_lut
from tests.flightsw.control.test_pcon_trackers import followed, nav_at, turning_plan


@pytest.fixture(scope="module")
def rebuilt():
    return build_hdr_lut(make_model(hdr_lut_data.VEHICLE), len(hdr_lut_data.TABLE_DELTA_A_HDR_DEG_S),
                         hdr_lut_data.DELTA_S, hdr_lut_data.RHO_KGPM3)


def test_the_shipped_table_is_the_vehicle_files(rebuilt):
    delta_a, hdr = rebuilt
    shipped = np.array(hdr_lut_data.TABLE_DELTA_A_HDR_DEG_S)
    assert shipped[:, 0] == pytest.approx(delta_a)
    assert shipped[:, 1] == pytest.approx(np.degrees(hdr), rel=1e-6, abs=1e-9)


def test_the_table_is_odd_increasing_and_reaches_the_full_turn(rebuilt):
    delta_a, hdr = rebuilt
    assert np.all(np.diff(hdr) > 0.0)                       # more deflection, faster turn
    assert hdr == pytest.approx(-hdr[::-1], abs=1e-9)       # a symmetric canopy turns alike both ways
    assert math.degrees(hdr[-1]) == pytest.approx(GncConfig().hdr_per_delta_a_deg_s, rel=0.005)
    # the steady gain is not linear: per unit deflection, near neutral differs from full by > 1 %
    assert abs(hdr[len(hdr) // 2 + 1] / delta_a[len(hdr) // 2 + 1] / hdr[-1] - 1.0) > 0.01


def test_pcon_converts_through_the_table_when_configured():
    lut = shipped_hdr_lut()
    pcon = HeadingControl(GncConfig(tracker=2, tracker_hdr=1))
    plan = turning_plan()
    tracker = pcon.tracker
    out = pcon.update(ControlInput(nav_at(0.0, plan.hdg_rad[0], r_rad_s=math.radians(3.0)), Submode.TERGUID,
                                   followed(plan, 0.0, 0.0)))
    assert tracker.params.hdr_conversion == "lut"
    # the target is the table's steady rate of the tracker's deflection (then saturated by PCON)
    assert out.hdr_cmd_rad_s == pytest.approx(lut(pcon.last_tracker_output.delta_a, np.zeros(2)), rel=1e-9)


def test_the_cli_writes_the_module_csv_and_plot(tmp_path, capsys):
    module = tmp_path / "lut.py"
    assert sim_main(["hdr-lut", "--vehicle", "space_rider_class", "--points", "5", "--write-module", str(module),
                     "--out-csv", str(tmp_path / "lut.csv"), "--out-png", str(tmp_path / "lut.png")]) == 0
    namespace: dict = {}
    exec(module.read_text(), namespace)
    assert len(namespace["TABLE_DELTA_A_HDR_DEG_S"]) == 5 and (tmp_path / "lut.png").stat().st_size > 0
    assert (tmp_path / "lut.csv").read_text().splitlines()[0] == "delta_a,hdr_deg_s"
    assert sim_main(["hdr-lut", "--vehicle", "nosuch"]) == 2
    assert sim_main(["hdr-lut", "--vehicle", "space_rider_class", "--points", "1"]) == 2
    assert "at least 2 points" in capsys.readouterr().err
