"""`parafoil-sim envelope`: the command domain PNG and CSV, argument errors."""

from __future__ import annotations

import csv

import pytest

from simulator.envelope import CSV_FIELDS, envelope_grid, main
from simulator.dynamics import make_model


def test_envelope_writes_png_and_csv(tmp_path, capsys):
    png, out = tmp_path / "env.png", tmp_path / "env.csv"
    assert main(["--vehicle", "space_rider_class", "--out-png", str(png), "--out-csv", str(out),
                 "--ds-steps", "2", "--da-steps", "3"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader(out.open()))
    assert tuple(rows[0].keys()) == CSV_FIELDS
    assert len(rows) == 3 + 1  # delta_s 0: three delta_a; delta_s 1: no stroke left, one point
    right = [r for r in rows if float(r["delta_s"]) == 0.0 and float(r["delta_a"]) == 1.0][0]
    assert 5.0 < float(right["heading_rate_deg_s"]) < 10.0
    assert "space_rider_class" in capsys.readouterr().out


def test_envelope_is_symmetric_and_braking_steepens_the_glide():
    points = envelope_grid(make_model("snowflake"), ds_steps=2, da_steps=3)
    by_key = {(p.delta_s, p.delta_a): p for p in points}
    assert by_key[(0.0, 1.0)].heading_rate_deg_s == pytest.approx(-by_key[(0.0, -1.0)].heading_rate_deg_s, rel=1e-6)
    assert by_key[(0.0, 1.0)].fpa_deg < by_key[(0.0, 0.0)].fpa_deg  # turning costs height


def test_unknown_vehicle_is_an_error_exit(capsys):
    assert main(["--vehicle", "glider"]) == 2
    assert "unknown vehicle" in capsys.readouterr().err


def test_help_and_missing_vehicle():
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2
