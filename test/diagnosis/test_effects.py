"""The effect library against the config files it must agree with."""
from __future__ import annotations

import pytest

from magsat_ros.core.errors import ParameterError
from magsat_ros.core.params import load_params
from magsat_ros.core.schema import load_schema
from magsat_ros.diagnosis.effects import load_effects, nominal_params, parse_effects_arg

# the library must hold at least these
REQUIRED = {"superrotation", "inertia_Ixz", "density_scale", "nrlmsis", "aero_boom_linear", "aero_boom_root_offset",
            "com_offset", "residual_dipole", "coil_gain_error", "ir_roll_bias", "ir_pitch_bias", "gyro_bias",
            "wheel_friction", "srp", "panel_aero", "igrf"}


def test_library_holds_every_required_effect_with_a_source():
    lib = load_effects()
    assert REQUIRED <= set(lib)
    assert all(e.source and e.separate_with for e in lib.values())


def test_every_effect_is_off_in_the_nominal_model_and_its_prior_is_inside_the_limits():
    lib = load_effects()
    nom = nominal_params()
    lim = {k: s.range for k, s in load_schema().items() if s.type == "number"}
    for e in lib.values():
        if e.kind == "parameter":
            for k in e.keys:
                assert nom[k.key] == k.nominal, k.key
                lo, hi = lim[k.key]
                assert lo <= k.prior[0] < k.prior[1] <= hi, k.key
        else:
            for key, on in e.switch.items():
                assert nom[key] != on, key


def test_nominal_model_is_the_prelaunch_model():
    nom = nominal_params()
    full = load_params()
    assert nom["magnetic_model"] == "dipole" and nom["aero_model"] == "coefficient"
    assert nom["atmosphere_density_model"] == "exponential" and nom["atmosphere_superrotation_scale"] == 0.0
    assert full["atmosphere_superrotation_scale"] == 1.0      # magsat.yaml itself keeps the seed's Eq. 1


def test_effects_argument_parsing_and_errors():
    lib = load_effects()
    assert parse_effects_arg("superrotation=1.2,igrf=1", lib) == {"atmosphere_superrotation_scale": 1.2,
                                                                  "magnetic_model": "igrf"}
    assert parse_effects_arg("inertia_Iyz_kg_m2=1.5", lib) == {"inertia_Iyz_kg_m2": 1.5}
    with pytest.raises(ParameterError, match="out of range"):
        parse_effects_arg("superrotation=9", lib)
    with pytest.raises(ParameterError, match="several keys"):
        parse_effects_arg("com_offset=0.01", lib)
    with pytest.raises(ParameterError, match="unknown parameter"):
        parse_effects_arg("warp_drive=1", lib)
