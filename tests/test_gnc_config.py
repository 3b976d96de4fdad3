"""GncConfig: its vehicle knowledge against the trim of the vehicle it is meant for, and the
configuration reaching the GNC from a scenario's [gnc] table and from a --gnc file."""

from __future__ import annotations

import math
import re
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from flightsw.config import ConfigError, GncConfig
from groundstation.launcher import free_port, free_ports
from links.can.bus import hub_channel
from links.scenario import SCENARIO_DIR, ScenarioError, gnc_toml, load
from simulator.dynamics import make_model
from simulator.trim import SEA_LEVEL_RHO_KGPM3, turn_trim

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = "space_rider_class"
"""The vehicle the defaults are meant for: the model of every shipped scenario."""

# Tolerances (relative) of the config's vehicle knowledge against the 6DOF trim at delta_s = 0,
# sea level, still air. The defaults are the trim rounded for the config: 0.5 % on the glide and
# the turn rate (16.40 / 4.37 / 6.8 against 16.399 / 4.375 / 6.806), 1 % on the turn-sink
# factor, as the vehicle file's [reduced] k_psidot is held to its fit (test_vehicle_files.py).
GLIDE_REL = 0.005
TURN_RATE_REL = 0.005
TURN_SINK_REL = 0.01


@pytest.fixture(scope="module")
def trim():
    model = make_model(VEHICLE)
    glide = model.glide_trim(0.0, SEA_LEVEL_RHO_KGPM3)
    full_turn = turn_trim(model, 0.0, 1.0, SEA_LEVEL_RHO_KGPM3)
    return glide, full_turn


def test_the_shipped_scenarios_fly_the_vehicle_the_defaults_are_meant_for():
    assert {load(p.stem).model for p in SCENARIO_DIR.glob("*.toml")} == {VEHICLE}


def test_airspeed_and_sink_are_the_glide_trim(trim):
    glide, _ = trim
    c = GncConfig()
    # airspeed_mps is the horizontal airspeed V cos(gamma) (16.40 m/s), not V along the path (16.97)
    assert c.airspeed_mps == pytest.approx(glide.horizontal_airspeed_mps, rel=GLIDE_REL)
    assert c.sink_mps == pytest.approx(glide.sink_mps, rel=GLIDE_REL)


def test_turn_rate_at_full_deflection_is_the_turn_trim(trim):
    _, full_turn = trim
    c = GncConfig()
    full_rate_deg_s = math.degrees(full_turn.heading_rate_rad_s)
    assert c.hdr_per_delta_a_deg_s == pytest.approx(full_rate_deg_s, rel=TURN_RATE_REL)
    # the heading-rate command never asks for more than the lines give, the planner for less
    assert c.hdr_max_deg_s <= full_rate_deg_s * (1 + TURN_RATE_REL)
    assert c.hdr_plan_deg_s < full_rate_deg_s and c.hdr_loiter_deg_s < full_rate_deg_s


def test_turn_sink_factor_is_the_extra_sink_of_the_full_turn(trim):
    glide, full_turn = trim
    k_psidot_m = (full_turn.sink_mps - glide.sink_mps) / full_turn.heading_rate_rad_s  # thesis eq. 50
    assert k_psidot_m == pytest.approx(3.494, abs=0.005)  # the vehicle file's [reduced] k_psidot
    assert GncConfig().sink_per_hdr_m == pytest.approx(k_psidot_m, rel=TURN_SINK_REL)


def test_heading_model_time_constant_is_the_vehicle_files_fit():
    """The trackers' first-order model (gain hdr_per_delta_a_deg_s, time constant t_hdr_s) is the
    vehicle file's [reduced] fit of its 6DOF model (held to the model by test_vehicle_files.py)."""
    from simulator.vehicles.loader import load_vehicle
    vehicle = load_vehicle(VEHICLE)
    assert GncConfig().t_hdr_s == pytest.approx(vehicle.t_psi_s, rel=0.01)
    assert GncConfig().hdr_per_delta_a_deg_s == pytest.approx(math.degrees(vehicle.k_psi_rad_s), rel=TURN_RATE_REL)


def _scenario(tmp_path: Path, gnc: str, base: str = "short") -> Path:
    path = tmp_path / "with_gnc.toml"
    path.write_text((SCENARIO_DIR / f"{base}.toml").read_text() + "\n[gnc]\n" + gnc)
    return path


def test_a_scenario_gnc_table_is_kept_as_numbers_and_written_as_a_gnc_file(tmp_path):
    scn = load(str(_scenario(tmp_path, "h_final_m = 350\nlookahead_s = 7.5\nopt_sol_cycles = 12\n")))
    assert scn.gnc == (("h_final_m", 350), ("lookahead_s", 7.5), ("opt_sol_cycles", 12))
    gnc_file = tmp_path / "gnc.toml"
    gnc_file.write_text(gnc_toml(scn))
    config = GncConfig.from_toml(gnc_file)
    assert (config.h_final_m, config.lookahead_s, config.opt_sol_cycles) == (350.0, 7.5, 12)
    assert load("default").gnc == ()


@pytest.mark.parametrize("gnc, words", [
    ('h_final_m = "low"\n', r"gnc.h_final_m must be a number, got 'low'"),
    ("h_final_m = true\n", "gnc.h_final_m must be a number"),
    ("h_final_m = nan\n", "gnc.h_final_m must be a finite number"),
    ('"h final" = 3\n', "gnc key 'h final' is not a parameter name"),
    ("[gnc.deeper]\nx = 1\n", "gnc.deeper must be a number"),
])
def test_the_scenario_refuses_a_gnc_table_that_is_not_plain_numbers(tmp_path, gnc, words):
    path = _scenario(tmp_path, gnc)
    with pytest.raises(ScenarioError, match=words) as info:
        load(str(path))
    assert str(path) in str(info.value)


@pytest.mark.parametrize("text, words", [
    ("h_finall_m = 350\n", r"gnc: unknown key\(s\) h_finall_m"),
    ("opt_sol_cycles = 12.5\n", "gnc.opt_sol_cycles: expected an integer, got 12.5"),
    ("sink_mps = -1.0\n", "gnc.sink_mps: must be positive, got -1.0"),
    ("airspeed_mps = true\n", "gnc.airspeed_mps: expected a finite number, got True"),
    ("terminal_time_margin_low = 0.9\n", r"gnc.terminal_time_margin \+ gnc.terminal_time_margin_low: must be below 1"),
    ("[gnc]\nh_final_m = 350\n", "table.*gnc.*top level"),
    ("h_final_m = \n", "not valid TOML"),
])
def test_a_gnc_file_is_strict_and_names_the_file_and_key(tmp_path, text, words):
    path = tmp_path / "gnc.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=words) as info:
        GncConfig.from_toml(path)
    assert str(path) in str(info.value)


def test_a_huge_integer_in_a_gnc_file_is_refused_with_a_message(tmp_path):
    path = tmp_path / "gnc.toml"
    path.write_text("airspeed_mps = 1" + "0" * 400 + "\n")
    with pytest.raises(ConfigError, match="gnc.airspeed_mps: expected a finite number, got an integer of"):
        GncConfig.from_toml(path)


def test_the_in_process_flight_flies_the_scenario_gnc_table(tmp_path):
    from simulator.campaign.inprocess import InProcessFlight

    scn = load(str(_scenario(tmp_path, "h_final_m = 350.0\n")))
    flight = InProcessFlight(scn)
    assert flight.config.h_final_m == 350.0 and flight.config == GncConfig(h_final_m=350.0)
    assert InProcessFlight(scn, config=GncConfig()).config == GncConfig()  # a config given wins
    typo = load(str(_scenario(tmp_path, "h_finall_m = 1.0\n")))
    with pytest.raises(ConfigError, match=r"gnc: unknown key\(s\) h_finall_m") as info:
        InProcessFlight(typo)
    assert str(info.value).startswith(f"{typo.path}: gnc")


@pytest.mark.parametrize("text, words", [
    ("airspeed_mps = -1.0\n", "gnc.airspeed_mps: must be positive, got -1.0"),
    ("h_finall_m = 350\n", r"gnc: unknown key\(s\) h_finall_m"),
    (b"h_final_m = 3\xff\n", r":1: not UTF-8 text \(byte 0xff\)"),
])
def test_parafoil_fsw_refuses_a_bad_gnc_file_before_it_opens_a_link(tmp_path, text, words):
    path = tmp_path / "gnc.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    # free ports and no CAN hub: had the file been taken, the process would stop at the bus
    sensors, ground = free_ports(2)
    links = ["--sensors", f"udpin:127.0.0.1:{sensors}", "--ground", f"udpin:127.0.0.1:{ground}",
             "--can-channel", hub_channel(free_port(socket.SOCK_STREAM))]
    result = subprocess.run([sys.executable, "-m", "flightsw.app", "--gnc", str(path), *links], capture_output=True,
                            text=True, cwd=tmp_path, timeout=60)
    assert result.returncode == 2
    assert result.stderr.startswith(f"parafoil-fsw: {path}") and "Traceback" not in result.stderr
    assert re.search(words, result.stderr), result.stderr
