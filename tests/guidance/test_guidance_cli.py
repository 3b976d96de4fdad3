"""parafoil-guidance: solve over a real subprocess (bad lines, exit code 2), mc, sweep."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from groundstation.guidance_tool.cli import main, parse_problem, ProblemError

ROOT = Path(__file__).resolve().parents[2]

GOOD = {"id": "a", "start": {"north_m": -500, "east_m": 900, "heading_deg": 180},
        "target": {"north_m": 0, "east_m": 0, "heading_deg": 0}, "airspeed_mps": 15, "maneuver_time_s": 300}


def _run(stdin: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "groundstation.guidance_tool.cli", *args], input=stdin, text=True,
                          capture_output=True, cwd=ROOT, timeout=120)


def _with(**changes):
    obj = json.loads(json.dumps(GOOD))
    for key, value in changes.items():
        section, _, field = key.rpartition("__")
        target = obj[section] if section else obj
        if value is None:
            target.pop(field)
        else:
            target[field] = value
    return json.dumps(obj)


def test_solve_good_and_bad_lines_in_order_with_exit_code_2():
    lines = [
        json.dumps(GOOD),
        "this is not json",
        _with(id="neg", airspeed_mps=-3),
        _with(id="nan", start__heading_deg=float("nan")),    # json.dumps writes NaN
        _with(id="missing", target__heading_deg=None),
        _with(id="typed", maneuver_time_s="300"),
        _with(id="negtime", maneuver_time_s=-1),
        _with(id="typo", airspeed_mp=15),
        json.dumps(dict(GOOD, id="b", mode="tpo", nodes=25)),
    ]
    proc = _run("\n".join(lines) + "\n", "solve", "-")
    assert proc.returncode == 2, proc.stderr
    out = [json.loads(line) for line in proc.stdout.splitlines()]
    assert [o["id"] for o in out] == ["a", None, "neg", "nan", "missing", "typed", "negtime", "typo", "b"]
    errors = {o["id"]: o["error"] for o in out if "error" in o}
    assert "not JSON" in errors[None]
    assert errors["neg"].startswith("airspeed_mps")
    assert errors["nan"].startswith("start.heading_deg")
    assert errors["missing"].startswith("target.heading_deg")
    assert errors["typed"].startswith("maneuver_time_s")
    assert errors["negtime"].startswith("maneuver_time_s")
    assert "airspeed_mp" in errors["typo"]
    for o in (out[0], out[-1]):
        assert set(o) >= {"id", "status", "solve_ms", "max_hdr_deg_s", "maneuver_time_s", "path_time_s", "params", "path"}
        assert o["status"] == "optimal"
        path = o["path"]
        assert path[0][1:] == pytest.approx([-500, 900], abs=1e-3) and path[-1][1:] == pytest.approx([0, 0], abs=1e-2)
        assert path[-1][0] == pytest.approx(o["path_time_s"], abs=1e-3)
        assert max(b[0] - a[0] for a, b in zip(path, path[1:])) <= 1.0 + 1e-9


def test_solve_all_good_exits_0_and_reads_a_file(tmp_path):
    f = tmp_path / "p.jsonl"
    f.write_text(json.dumps(GOOD) + "\n\n" + _with(id="w", maneuver_time_s=None, altitude_m=1500,
                                                     sink_rate_mps=5) + "\n")
    proc = _run("", "solve", str(f))
    assert proc.returncode == 0, proc.stderr
    assert [json.loads(x)["status"] for x in proc.stdout.splitlines()] == ["optimal", "optimal"]


def test_parse_problem_wind_zones_and_errors():
    obj = json.loads(_with(maneuver_time_s=None, altitude_m=1500, sink_rate_mps=5))
    obj["wind"] = {"table": [[0, 1, 0], [2000, 5, 2]]}
    obj["no_fly_zones"] = [{"polygon": [[0, 0], [0, 10], [10, 10]]}, {"circle": {"north_m": 1, "east_m": 2, "radius_m": 3}}]
    problem = parse_problem(obj)
    assert problem.maneuver_time == pytest.approx(300.0) and len(problem.no_fly_zones) == 2
    assert problem.start.heading_rad == pytest.approx(math.pi)
    bad = dict(obj, wind={"table": [[0, 1, 0], [0, 5, 2]]})
    with pytest.raises(ProblemError, match="wind.table"):
        parse_problem(bad)
    with pytest.raises(ProblemError, match=r"no_fly_zones\[1\].circle.radius_m"):
        parse_problem(dict(obj, no_fly_zones=[obj["no_fly_zones"][0], {"circle": {"north_m": 1, "east_m": 2, "radius_m": -3}}]))
    with pytest.raises(ProblemError, match="mode"):
        parse_problem(dict(obj, mode="fast"))


def test_a_polygon_vertex_of_a_huge_integer_is_a_bad_line_not_a_traceback():
    obj = json.loads(_with(no_fly_zones=[{"polygon": [[0, 0], [0, 10], [10, 10 ** 400]]}]))
    with pytest.raises(ProblemError, match=r"no_fly_zones\[0\].polygon\[2\].east_m: must be finite, got an integer of"):
        parse_problem(obj)
    proc = _run(json.dumps(obj) + "\n" + json.dumps(GOOD) + "\n", "solve")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    first, second = (json.loads(x) for x in proc.stdout.splitlines())
    assert first["line"] == 1 and "polygon[2].east_m" in first["error"] and second["status"] == "optimal"


def test_mc_prints_the_table(capsys):
    assert main(["mc", "--cases", "12", "--seed", "3"]) == 0
    text = capsys.readouterr().out
    for word in ("spo", "tpo", "auto", "43.2 / 15.7 / 41.1", "85.3 / 9.4 / 5.3", "p99 ms", "physical limit"):
        assert word in text


def test_sweep_writes_a_png(tmp_path, capsys):
    png = tmp_path / "sweep.png"
    assert main(["sweep", "--vary", "start.heading_deg", "--from", "0", "--to", "360", "--steps", "12",
                 "--png", str(png)]) == 0
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "spo:" in capsys.readouterr().out


def test_bad_params_file_is_rejected(tmp_path):
    f = tmp_path / "params.json"
    f.write_text(json.dumps({"tr_maxx": 0.02}))
    assert main(["--params", str(f), "mc", "--cases", "1"]) == 2
