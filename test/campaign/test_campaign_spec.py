"""Campaign spec validation: a bad spec is one clear line naming the key and the valid range or choices."""
from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from magsat_ros.campaign import SpecError, load_spec, spec_from_dict
from magsat_ros.campaign.spec import DISTRIBUTIONS
from magsat_ros.cli.main import main
from magsat_ros.core.params import load_params
from magsat_ros.core.schema import load_schema, member_override_ranges

DEFAULT_SPEC = Path(__file__).resolve().parents[2] / "config" / "campaign_default.yaml"

BASE = {"seed": 1, "members": 4, "batch_size": 2, "days": 0.01, "record_every": 60,
        "dispersions": {"inertia_Ixx_kg_m2": {"dist": "normal", "sigma": 1.0}}}


def _with(**changes: object) -> dict:
    d = copy.deepcopy(BASE)
    d.update(changes)
    return d


def test_default_spec_disperses_every_quantity_the_issue_names() -> None:
    # the dispersions a campaign must offer: inertia, density, Lambda (superrotation), boom length, sensor noise, initial attitude
    spec = load_spec(DEFAULT_SPEC)
    keys = set(spec.keys)
    assert {"inertia_Ixx_kg_m2", "atmosphere_density_scale", "atmosphere_superrotation_scale",
            "trim_boom_length_initial_m", "ir_noise_deg", "initial_roll_deg"} <= keys
    # a mean left out takes the nominal config value
    nominal = load_params()
    ixx = next(d for d in spec.dispersions if d.key == "inertia_Ixx_kg_m2")
    assert ixx.fields["mean"] == nominal["inertia_Ixx_kg_m2"]
    # the spec survives its own dict form (the results file stores it)
    assert spec_from_dict(spec.as_dict()).as_dict() == spec.as_dict()


@pytest.mark.parametrize("doc, words", [
    (_with(dispersions={"inertia_Ixx": {"dist": "normal", "sigma": 1.0}}), ["dispersions.inertia_Ixx", "unknown key"]),
    (_with(dispersions={"inertia_Ixx_kg_m2": {"dist": "gaussian", "sigma": 1.0}}),
     ["dispersions.inertia_Ixx_kg_m2.dist", "'gaussian'", str(sorted(DISTRIBUTIONS))]),
    (_with(dispersions={"inertia_Ixx_kg_m2": {"dist": "normal", "sigma": -1.0}}),
     ["dispersions.inertia_Ixx_kg_m2.sigma", "-1.0", "out of range (0.0,"]),
    (_with(dispersions={"atmosphere_density_scale": {"dist": "lognormal", "sigma_ln": 0.0}}),
     ["dispersions.atmosphere_density_scale.sigma_ln", "out of range (0.0, 5.0]"]),
    (_with(dispersions={"ir_noise_deg": {"dist": "uniform", "low": 0.08, "high": 0.03}}),
     ["dispersions.ir_noise_deg", "low (0.08) must be < high (0.03)"]),
    (_with(dispersions={"inertia_Ixx_kg_m2": {"dist": "normal", "mean": 1.0e6, "sigma": 1.0}}),
     ["dispersions.inertia_Ixx_kg_m2.mean", "out of range [1.0, 5000.0]"]),
    (_with(dispersions={"inertia_Ixx_kg_m2": {"dist": "normal", "sigma": 1.0, "width": 2}}),
     ["dispersions.inertia_Ixx_kg_m2", "unknown field 'width'", "['sigma', 'mean']"]),
    (_with(dispersions={"dynamics_substeps": {"dist": "uniform", "low": 1, "high": 3}}),
     ["dispersions.dynamics_substeps", "not a dispersible number", "is integer"]),
    (_with(dispersions={"aero_enabled": {"dist": "uniform", "low": 0, "high": 1}}),
     ["dispersions.aero_enabled", "not a dispersible number", "is bool"]),
    (_with(dispersions={"aero_N0_m3": {"dist": "normal", "sigma": 0.1}}),
     ["dispersions.aero_N0_m3", "not a dispersible number", "is array"]),
    (_with(dispersions={"inertia_Ixx_kg_m2": {"sigma": 1.0}}), ["dispersions.inertia_Ixx_kg_m2", "'dist'"]),
    (_with(dispersions={}), ["campaign.dispersions", "non-empty"]),
    (_with(members=0), ["campaign.members", "out of range [1,"]),
    (_with(members=2.5), ["campaign.members", "expected an integer"]),
    (_with(days=float("nan")), ["campaign.days", "finite number"]),
    (_with(days=500.0), ["campaign.days", "out of range (0.0, 400.0]"]),
    (_with(record_every=0), ["campaign.record_every", "out of range [1,"]),
    (_with(colour="red"), ["campaign.colour", "unknown key"]),
    ({k: v for k, v in BASE.items() if k != "seed"}, ["campaign.seed", "missing"]),
    (_with(overrides={"inertia_Ixx_kg_m2": 21.0}), ["dispersions.inertia_Ixx_kg_m2", "also fixed"]),
    (_with(overrides={"no_such_key": 1.0}), ["campaign.overrides", "no_such_key"]),
])
def test_bad_spec_names_the_key_and_the_valid_range(doc: dict, words: list[str]) -> None:
    with pytest.raises(SpecError) as exc:
        spec_from_dict({"campaign": doc})
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_dispersible_keys_are_the_schema_numbers_and_simulate_member_overrides() -> None:
    numbers = {k: s.range for k, s in load_schema().items() if s.type == "number"}
    special = member_override_ranges()
    for key in list(numbers)[:5] + list(special):
        lo, hi = (numbers.get(key) or special[key])
        d = {"dist": "uniform", "low": lo, "high": lo + 0.5 * (hi - lo)}
        spec = spec_from_dict({"campaign": _with(dispersions={key: d})})
        assert spec.keys == [key]


def test_cli_bad_spec_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"campaign": _with(dispersions={"inertia_Ixx_kg_m2":
                                                                  {"dist": "normal", "sigma": -0.5}})}))
    assert main(["campaign", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith("magsat campaign: dispersions.inertia_Ixx_kg_m2.sigma: -0.5 is out of range")
    assert main(["campaign", str(tmp_path / "missing.yaml")]) == 2
    assert "no such campaign spec" in capsys.readouterr().err


def test_campaign_layer_is_ros_free() -> None:
    import subprocess
    import sys

    code = ("import sys, magsat_ros.campaign, magsat_ros.campaign.report, magsat_ros.cli.cmd_campaign; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
