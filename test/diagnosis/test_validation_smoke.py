"""A small fixed subset of the blind validation: flight -> bag -> diagnose blind -> compare with the manifest.

Truths: the labels the flights were made with (kept out of the bag), the documented verdict classes, and for the
super-rotation case the value it was made with (King-Hele scale 1, seed Eq. 1).
"""
from __future__ import annotations

import pytest

from magsat_ros.diagnosis.validation import SMOKE_CASES, validate

DAYS = 0.75


def _case(label, truth, seed):
    kind = "null" if label == "none" else "out_of_library" if label.startswith("ool") else "single"
    return {"label": label, "truth": truth, "seed": seed, "kind": kind, "effects": [label] if kind == "single" else []}


@pytest.fixture(scope="module")
def results():
    """The seven cases, two at a time (``validate``'s process pool: the machine's two cores)."""
    rep = validate(0, 0, days=DAYS, cases=[_case(lab, tr, s) for lab, tr, s in SMOKE_CASES], jobs=2)
    return {r["label"]: r for r in rep["results"]}


def test_true_null_is_no_significant_gap(results):
    assert results["none"]["verdict"] == "no significant gap"


def test_superrotation_is_named_fitted_and_shrinks_like_the_oracle(results):
    r = results["superrotation"]
    assert r["predicted"] == "superrotation"
    (e,) = r["param_errors"]
    assert e["covered"] and abs(e["error"]) < 0.05          # scale 1 +- 5% (prior width 2)
    assert r["shrinkage"] > 0.8 * r["oracle_shrinkage"]


def test_sensor_bias_is_top1(results):
    r = results["ir_pitch_bias"]
    assert r["predicted"] == "ir_pitch_bias"
    assert abs(r["param_errors"][0]["error"]) < 0.01          # deg, of 0.2 deg


def test_gyro_bias_is_named_not_ambiguous_with_the_ir_pitch_bias(results):
    """The sensor telemetry breaks the superposition degeneracy: a gyro bias is named alone (docs/DIAGNOSIS.md 6)."""
    r = results["gyro_bias"]
    assert r["verdict"] == "effect gyro_bias"
    assert abs(r["param_errors"][0]["error"]) < 5e-5          # deg/s, of 8e-4 deg/s


@pytest.mark.parametrize("label", ["ool_inertia_Iyz", "ool_thermal_boom_bend", "ool_ir_sun_interference"])
def test_out_of_library_effect_is_flagged(results, label):
    assert results[label]["verdict"] == "not explained by the library"
