"""The parameter schema and the files generated from it: every reference-sheet number present with its unit, the
committed files equal to what the schema renders, ROS's own section matching giving each node every key it
declares, and bad values refused by name with their unit and range."""
from __future__ import annotations

import math
import textwrap

import pytest
import yaml

from magsat_ros.core.errors import ParameterError
from magsat_ros.core import schema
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


def test_every_value_line_has_a_unit_and_source_comment():
    import re

    lines = []
    for name in ("magsat.yaml", "tools.yaml"):
        text = (config_dir() / name).read_text()
        lines += [ln for ln in text.splitlines() if re.match(r"^\s+\w+:\s+[^#\s]", ln)]
    assert len(lines) == len(load_params()) == len(schema.load_schema())
    for line in lines:
        unit_source = line.split("#", 1)[1].split(":", 1)[0].strip()
        assert re.fullmatch(r"\S.*; (" + "|".join(schema.SOURCES) + ")", unit_source), line.strip()


def test_committed_files_are_what_the_schema_renders():
    """`magsat params --write` output is committed: config/magsat.yaml, config/tools.yaml, docs/PARAMETERS.md."""
    assert schema.stale_files(config_dir().parent) == []


# the unit each key-name suffix stands for (the naming rule of the project, written out independently)
SUFFIX_UNIT = [("_rev_day_km", "rev/day/km"), ("_km3_s2", "km^3/s^2"), ("_m3_rad", "m^3/rad"), ("_kg_m3", "kg/m^3"),
               ("_kg_m2", "kg m^2"), ("_m2_kg", "m^2/kg"), ("_A_m2", "A m^2"), ("_N_m2", "N/m^2"),
               ("_Nm_s", "N m s"), ("_Nms", "N m s"), ("_deg_s", "deg/s"), ("_rad_s", "rad/s"), ("_m_s", "m/s"),
               ("_1_s", "1/s"), ("_rev_day", "rev/day"), ("_rpm", "rpm"), ("_Nm", "N m"), ("_m2", "m^2"),
               ("_m3", "m^3"), ("_kg", "kg"), ("_km", "km"), ("_nT", "nT"), ("_deg", "deg"), ("_hz", "Hz"),
               ("_arcsec", "arcsec"), ("_bytes", "bytes"), ("_min", "min"), ("_s", "s"), ("_m", "m")]


def test_every_unit_matches_its_key_suffix():
    for key, spec in schema.load_schema().items():
        want = next((u for suf, u in SUFFIX_UNIT if key.endswith(suf)), None)
        if spec.type in ("choice", "bool", "utc"):
            assert spec.unit == "-", key
        elif want is not None and key != "paper_trace_days":      # days: the one key without a suffix unit
            assert spec.unit == want, key


def test_ros_section_matching_gives_each_node_every_key_it_declares():
    """ROS hands a node the `/**` section and its own `/<node>` section of a parameter file: read the committed
    file with plain yaml and check that those two sections hold every key the node declares (and that each key
    appears once in the file)."""
    doc = yaml.safe_load((config_dir() / "magsat.yaml").read_text())
    seen: list[str] = []
    for section in doc.values():
        seen += list(section["ros__parameters"])
    assert len(seen) == len(set(seen))
    for node in schema.NODES:
        visible = set(doc["/**"]["ros__parameters"]) | set(doc.get(f"/{node}", {}).get("ros__parameters", {}))
        assert set(schema.node_keys(node)) <= visible, node
    assert len(schema.node_keys("gyro")) <= 40


def test_tool_settings_are_not_in_the_nodes_file():
    nodes_file = yaml.safe_load((config_dir() / "magsat.yaml").read_text())
    keys = {k for section in nodes_file.values() for k in section["ros__parameters"]}
    assert not {k for k in keys if k.startswith(("paper_", "campaign_", "bag_substitute", "bag_replay"))}
    assert "lockstep_sched_batch" not in keys and "restart_max_per_node" not in keys


@pytest.mark.parametrize("key,value,fragment", [
    ("inertia_Ixx_kg_m2", "twenty", "expected a finite number"),
    ("inertia_Ixx_kg_m2", float("nan"), "expected a finite number"),
    ("aero_N0_m3", [0.0, 1.0], r"expected 3 numbers, each in \[-10.0, 10.0\] m\^3"),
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


def test_a_node_section_of_a_scenario_file_is_part_of_the_model(tmp_path):
    f = tmp_path / "scenario.yaml"
    f.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            trim_boom_length_initial_m: 5.7
        /gyro:
          ros__parameters:
            gyro_noise_deg_s: 0.003
        """))
    p = load_params(f)
    assert p["trim_boom_length_initial_m"] == 5.7 and p["gyro_noise_deg_s"] == 0.003
    assert p["ir_noise_deg"] == schema.load_schema()["ir_noise_deg"].default


def test_a_key_set_twice_differently_is_refused(tmp_path):
    f = tmp_path / "scenario.yaml"
    f.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            gyro_noise_deg_s: 0.001
        /gyro:
          ros__parameters:
            gyro_noise_deg_s: 0.003
        """))
    with pytest.raises(ParameterError, match="gyro_noise_deg_s is set twice"):
        load_params(f)


def test_every_schema_default_is_in_its_own_range_and_rendered_values_read_back_exactly():
    for key, spec in schema.load_schema().items():
        assert spec.check(spec.default) == spec.check(yaml.safe_load(schema.format_value(spec.default))), key
    assert yaml.safe_load(schema.format_value(1.0e-11)) == 1.0e-11       # YAML 1.1 reads a bare 1e-11 as text


def test_faults_campaigns_and_parameters_share_one_range_check():
    """The same function words every range error: a fault parameter, a campaign field and a model key."""
    from magsat_ros.campaign.errors import SpecError
    from magsat_ros.campaign.spec import spec_from_dict
    from magsat_ros.core.faults import FaultError, parse_fault

    with pytest.raises(FaultError, match=r"^fault \(gyro_drift\): rate_deg_s_per_s = 1.0 is out of range "
                                         r"\[-0.001, 0.001\]$"):
        parse_fault({"fault": "gyro_drift", "at": 0.0, "rate_deg_s_per_s": 1.0})
    with pytest.raises(SpecError, match=r"campaign.days: 0.0 is out of range \(0.0, 400.0\]"):
        spec_from_dict({"campaign": {"name": "x", "seed": 1, "members": 2, "batch_size": 1, "days": 0.0,
                                     "record_every": 1, "dispersions": {}}})
    with pytest.raises(ParameterError, match=r"^seed: -1 is out of range \[0, 4294967295\]$"):
        schema.check("seed", -1)
