"""Vehicle files: strict loading (one test per kind of error) and the derived numbers they hold."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from simulator.dynamics import make_model
from simulator.trim import fit_reduced_models
from simulator.vehicles.loader import VehicleFileError, load_vehicle, vehicle_names, vehicle_path
from simulator.vehicles.mass_model import SPACE_RIDER_CLASS, mass_properties

SHIPPED = ("heavy", "snowflake", "space_rider_class")


def _edited(tmp_path: Path, transform) -> Path:
    text = vehicle_path("snowflake").read_text()
    new = transform(text)
    assert new != text, "the edit must change the file"
    path = tmp_path / "edited.toml"
    path.write_text(new)
    return path


def _line(key: str) -> str:
    return rf"(?m)^{key} = .*$"


def test_all_shipped_vehicles_load():
    assert set(SHIPPED) <= set(vehicle_names())
    for name in SHIPPED:
        params = load_vehicle(name)
        assert params.name == name
        assert params.mass_kg > 0 and params.area_m2 > 0


def test_angles_are_converted_to_radians():
    assert load_vehicle("snowflake").rigging_angle_rad == pytest.approx(math.radians(-12.0))


@pytest.mark.parametrize("transform, message", [
    (lambda t: re.sub(_line("cm_q"), "", t), r"\[aerodynamics\] missing key 'cm_q'"),
    (lambda t: t.replace("[aerodynamics]\n", "[aerodynamics]\ncm_qq = { value = 1.0, unit = \"1\", source = \"x\" }\n"),
     r"\[aerodynamics\] unknown key 'cm_qq'"),
    (lambda t: re.sub(_line("span"), 'span = { value = 1.35, source = "x" }', t), r"\[geometry\] span: missing 'unit'"),
    (lambda t: re.sub(_line("span"), 'span = { value = 1.35, unit = "ft", source = "x" }', t),
     r"\[geometry\] span: unit 'ft' not accepted"),
    (lambda t: re.sub(_line("cd_0"), 'cd_0 = { value = nan, unit = "1", source = "x" }', t),
     r"\[aerodynamics\] cd_0: value is not finite"),
    (lambda t: re.sub(_line("cd_0"), 'cd_0 = { value = inf, unit = "1", source = "x" }', t),
     r"\[aerodynamics\] cd_0: value is not finite"),
    (lambda t: re.sub(_line("mass"), 'mass = { value = 0.0, unit = "kg", source = "x" }', t),
     r"\[mass\] mass: must be positive"),
    (lambda t: re.sub(_line("area"), 'area = { value = -1.0, unit = "m^2", source = "x" }', t),
     r"\[geometry\] area: must be positive"),
    (lambda t: re.sub(_line("span"), 'span = { value = 1.35, unit = "m", source = "" }', t),
     r"\[geometry\] span: source must be non-empty"),
    (lambda t: re.sub(_line("span"), 'span = { value = 1.35, unit = "m" }', t), r"\[geometry\] span: missing 'source'"),
    (lambda t: re.sub(_line("span"), 'span = { value = "wide", unit = "m", source = "x" }', t),
     r"\[geometry\] span: value must be a number"),
    (lambda t: re.sub(_line("span"), "span = 1.35", t), r"\[geometry\] span: must be \{"),
    (lambda t: re.sub(_line("span"), 'span = { value = 1.35, unit = "m", source = "x", note = "y" }', t),
     r"\[geometry\] span: unknown field 'note'"),
    (lambda t: t.replace("[reduced]", "[reduce]"), r"unknown top-level key 'reduce'"),
    (lambda t: re.sub(r'(?m)^description = .*$', "", t), r"missing top-level key 'description'"),
    (lambda t: t + "\n[extra\n", r"not valid TOML"),
])
def test_malformed_file_is_refused_with_file_and_key(tmp_path, transform, message):
    path = _edited(tmp_path, transform)
    with pytest.raises(VehicleFileError, match=message) as err:
        load_vehicle(path)
    assert str(path) in str(err.value)


def test_missing_section_is_refused(tmp_path):
    def drop_reduced(text: str) -> str:
        return text.split("[reduced]")[0]
    path = _edited(tmp_path, drop_reduced)
    with pytest.raises(VehicleFileError, match=r"missing section \[reduced\]"):
        load_vehicle(path)


def test_unknown_vehicle_name_is_refused():
    with pytest.raises(VehicleFileError, match="unknown vehicle 'glider'"):
        load_vehicle("glider")


def test_space_rider_mass_section_is_the_documented_mass_model():
    props = mass_properties(SPACE_RIDER_CLASS)
    params = load_vehicle("space_rider_class")
    assert params.mass_kg == pytest.approx(props.mass_kg)
    np.testing.assert_allclose(params.inertia_kgm2, props.inertia_kgm2, rtol=1e-4)
    np.testing.assert_allclose(params.r_bm_m, props.r_bm_m, atol=0.01)
    assert params.enclosed_air_volume_m3 == SPACE_RIDER_CLASS.enclosed_air_volume_m3  # its inertia is in I_t


# The canopy's share of the Space-Rider-class cd_0 (the file's cd_0 source: canopy + lines + module)
SR_LINES_CD = 0.03
SR_MODULE_CD = 0.015
CN_R_STRIP_DIVISOR = 3.0
"""Strip theory, rectangular wing in yaw: dD = q c c_d (1 - 2 r y / V) dy, N = -rho V c c_d r b^3 / 12,
hence Cn_r = N / (q S b (r b / 2V)) = -c_d / 3."""


def test_space_rider_yaw_damping_is_the_strip_theory_value_of_its_canopy():
    params = load_vehicle("space_rider_class")
    cd_canopy = params.cd_0 - SR_LINES_CD - SR_MODULE_CD + params.cd_alpha2 * params.alpha_trim_rad**2
    assert params.cn_r == pytest.approx(-cd_canopy / CN_R_STRIP_DIVISOR, abs=5e-5)


def test_space_rider_geometry_matches_the_public_figures():
    params = load_vehicle("space_rider_class")
    assert params.span_m * params.chord_m == pytest.approx(params.area_m2)
    assert params.mass_kg * 9.80665 / params.area_m2 == pytest.approx(109.0, abs=3.0)


@pytest.mark.parametrize("name", SHIPPED)
def test_reduced_section_matches_the_6dof_fit(name):
    params = load_vehicle(name)
    fit = fit_reduced_models(make_model(name))
    assert params.k_psi_rad_s == pytest.approx(fit.k_psi_rad_s, rel=0.01)
    assert params.k_phi_rad == pytest.approx(fit.k_phi_rad, rel=0.01)
    assert params.t_psi_s == pytest.approx(fit.t_psi_s, abs=0.041)
    assert params.t_phi_s == pytest.approx(fit.t_phi_s, abs=0.041)
    assert params.k_psidot_m == pytest.approx(fit.k_psidot_m, rel=0.01)
