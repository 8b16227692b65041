"""The parameter file: every reference-sheet number present with its unit, and bad values refused by name."""
from __future__ import annotations

import math
import textwrap

import pytest
import yaml

from magsat_ros.core.errors import ParameterError
from magsat_ros.core.params import config_dir, load_params

# Values copied from the shared reference sheet (MAGSAT_REFERENCE.md), which cites the seed for each.
REFERENCE_VALUES = {
    "mass_kg": 179.88,
    "inertia_Ixx_kg_m2": 20.0,
    "inertia_Iyy_kg_m2": 303.4,
    "inertia_Izz_kg_m2": 300.0,
    "wheel_speed_nominal_rpm": 1500.0,
    "trim_boom_diameter_m": 0.013,
    "trim_boom_length_max_m": 12.0,
    "atmosphere_density_k_kg_m3": 5.293e-9,
    "atmosphere_scale_height_km": 62.0,
    "orbit_perigee_altitude_km": 350.0,
    "orbit_apogee_altitude_km": 560.0,
    "orbit_inclination_deg": 97.0,
    "aero_sigma_n": 0.9,
    "aero_sigma_t": 0.9,
}


def test_reference_sheet_values_are_in_the_config():
    p = load_params()
    for key, value in REFERENCE_VALUES.items():
        assert p[key] == pytest.approx(value, rel=1e-12), key
    assert p["aero_N0_m3"] == pytest.approx((0.0, 2.6490e-3, 0.7593))          # seed Eq. 8
    assert p["aero_NL_m"] == pytest.approx((0.0, 0.0, -0.0156))                # seed Eq. 9
    assert p["aero_NJ_m3_rad"][4] == pytest.approx(-0.9354)                    # seed Eq. 10, N_J22
    assert p["aero_NJ_m3_rad"][8] == pytest.approx(-0.8827)                    # seed Eq. 10, N_J33


def test_wheel_momentum_is_the_reference_3_Nms():
    p = load_params()
    h = p["wheel_inertia_kg_m2"] * p["wheel_speed_nominal_rpm"] * 2 * math.pi / 60
    assert h == pytest.approx(3.0, abs=0.03)  # ref: 3.0 N m s from 0.019 kg m^2 at 1500 rpm (rounded inputs)


def test_every_value_line_has_a_source_comment():
    import re

    text = (config_dir() / "magsat.yaml").read_text()
    value_lines = [ln for ln in text.splitlines() if re.match(r"^\s+\w+:\s+[^#\s]", ln)]
    assert len(value_lines) == len(load_params())
    for line in value_lines:
        assert "#" in line, f"no source comment: {line.strip()}"


def test_out_of_range_value_is_refused_naming_key_and_range():
    with pytest.raises(ParameterError, match=r"mass_kg: -1.0 is out of range \[50.0, 500.0\]"):
        load_params(overrides={"mass_kg": -1.0})


@pytest.mark.parametrize("key,value,fragment", [
    ("inertia_Ixx_kg_m2", "twenty", "expected a finite number"),
    ("inertia_Ixx_kg_m2", float("nan"), "expected a finite number"),
    ("aero_N0_m3", [0.0, 1.0], "expected a list of 3 numbers"),
    ("fsw_mode", "turbo", "is not one of"),
    ("coils_enabled", 1, "expected true or false"),
    ("epoch_utc", "yesterday", "not an ISO-8601"),
    ("seed", 1.5, "expected an integer"),
])
def test_bad_types_are_refused(key, value, fragment):
    with pytest.raises(ParameterError, match=fragment):
        load_params(overrides={key: value})


def test_unknown_key_in_a_scenario_file_is_named(tmp_path):
    f = tmp_path / "scenario.yaml"
    f.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            mass_kgs: 170.0
        """))
    with pytest.raises(ParameterError, match="unknown parameter 'mass_kgs'"):
        load_params(f)


def test_scenario_file_overrides_only_what_it_names(tmp_path):
    f = tmp_path / "scenario.yaml"
    yaml.safe_dump({"/**": {"ros__parameters": {"trim_boom_length_initial_m": 5.7}}}, f.open("w"))
    p = load_params(f)
    assert p["trim_boom_length_initial_m"] == 5.7
    assert p["mass_kg"] == 179.88


def test_inconsistent_orbit_is_refused():
    with pytest.raises(ParameterError, match="orbit_apogee_altitude_km"):
        load_params(overrides={"orbit_apogee_altitude_km": 300.0})


def test_not_a_parameter_file(tmp_path):
    f = tmp_path / "x.yaml"
    f.write_text("- just\n- a list\n")
    with pytest.raises(ParameterError, match="expected a ROS 2 parameter file"):
        load_params(f)
