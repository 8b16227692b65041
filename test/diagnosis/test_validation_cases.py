"""The blind validation's case generator and scoring, checked against the issue's specification (no simulation).

Truths: the case mix the issue asks for (>= 20 nulls and >= 15 out-of-library cases in 120), epochs within the
mission (November 1979 to May 1980), spans of 1-5 days, magnitudes up to 1.5 times the prior's edge; the
definition of "confidently wrong" (a named effect not in the truth, no ambiguity flag).
"""
from __future__ import annotations

import json

from magsat_ros.diagnosis.effects import load_effects
from magsat_ros.diagnosis.validation import OUT_OF_LIBRARY, _confidently_wrong, make_cases, read_results, score

LIB = load_effects()


def test_case_mix_epochs_spans_and_magnitudes():
    cases = make_cases(120, 9001, LIB)
    kinds = [c["kind"] for c in cases]
    assert kinds.count("null") >= 20 and kinds.count("out_of_library") >= 15 and kinds.count("pair") >= 6
    assert all("1979-11-01" <= c["epoch_utc"] <= "1980-05-31T23:59:59" for c in cases)
    assert all(1.0 <= c["days"] <= 5.0 for c in cases)
    beyond = 0
    for c in cases:
        if c["kind"] != "single" or LIB[c["label"]].kind != "parameter":
            continue
        assert 0.02 <= c["amplitude_fraction"] <= 1.5
        (key, val), = c["truth"].items()
        k = next(k for k in LIB[c["label"]].keys if k.key == key)
        beyond += not (k.prior[0] <= val <= k.prior[1])
    assert beyond >= 2                                   # some magnitudes lie beyond the prior
    assert len({c["label"] for c in cases if c["kind"] == "out_of_library"}) >= 8
    assert {"ool_inertia_Iyy", "ool_srp_cp_offset_x", "ool_gyro_bias_drift", "ool_ir_pitch_bias_step",
            "ool_wheel_friction_step"} <= set(OUT_OF_LIBRARY)


def test_time_varying_cases_carry_their_faults():
    c = next(c for c in make_cases(120, 9001, LIB) if c["label"] == "ool_ir_pitch_bias_step")
    (f,) = c["faults"]
    assert f["fault"] == "ir_bias" and abs(f["at"] - 0.3 * c["days"] * 86400.0) < 1e-3


def test_confidently_wrong_definition():
    r = {"kind": "single", "label": "srp", "verdict_kind": "single", "named": ["com_offset"]}
    assert _confidently_wrong(r)
    assert not _confidently_wrong({**r, "verdict_kind": "ambiguous"})
    assert not _confidently_wrong({**r, "named": ["srp"]})
    assert _confidently_wrong({"kind": "null", "label": "none", "verdict_kind": "single", "named": ["srp"]})
    assert not _confidently_wrong({"kind": "pair", "label": "srp+igrf", "verdict_kind": "single", "named": ["igrf"]})
    # a pair's member flagged as not separated from another effect on this flight is not named with confidence
    pair = {"kind": "pair", "label": "aero_boom_root_offset+ir_pitch_bias", "verdict_kind": "pair",
            "named": ["ir_pitch_bias", "aero_boom_linear"]}
    assert _confidently_wrong(pair)
    assert not _confidently_wrong({**pair, "unseparated": {"aero_boom_linear": "aero_boom_root_offset"}})
    assert _confidently_wrong({**pair, "named": ["srp", "aero_boom_linear"],
                               "unseparated": {"aero_boom_linear": "aero_boom_root_offset"}})


def test_results_file_survives_a_truncated_last_line(tmp_path):
    p = tmp_path / "r.jsonl"
    p.write_text(json.dumps({"seed": 1}) + "\n" + '{"seed": 2, "lab')
    assert read_results(p) == [{"seed": 1}]


def test_top1_where_the_true_model_fits_leaves_out_only_cases_the_oracle_cannot_follow():
    def case(seed, label, pred, snr, oracle_rms):
        return {"seed": seed, "kind": "single", "label": label, "predicted": pred, "verdict": f"effect {pred}",
                "verdict_kind": "single", "named": [pred], "selected": [pred], "snr": snr,
                "oracle_rms_after_noise_units": oracle_rms, "shrinkage": 0.9, "oracle_shrinkage": 0.9}
    res = [case(1, "srp", "srp", 5.0, 1.0), case(2, "srp", "srp", 9.0, 1.4),
           case(3, "igrf", "not explained", 30.0, 40.0),       # the true model leaves 40 noise units: cannot follow
           case(4, "igrf", "srp", 3.0, 1.2),                   # a miss where the truth fits: counted in both
           case(5, "srp", "none", 0.3, 9.0)]                   # below SNR 2: in neither
    rep = score(res, load_effects(), truth_fit_max=1.5)
    assert rep["top1_at_snr_ge_2"] == 2 / 4
    assert rep["truth_does_not_fit_at_snr_ge_2"] == [3]
    assert rep["top1_at_snr_ge_2_where_truth_fits"] == 2 / 3


def test_follow_up_experiments_are_scored_by_their_new_verdict():
    """An ambiguous case the experiment resolves to the truth counts as top-1 after it, one it leaves ambiguous
    keeps its first verdict (a miss), one resolved to the other effect is a wrong effect; cases without a
    follow-up keep theirs; a sweep without follow-ups has no follow-up figures."""
    def case(seed, label, verdict, kind, pred, exp=None):
        r = {"seed": seed, "kind": "single", "label": label, "predicted": pred, "verdict": verdict,
             "verdict_kind": kind, "named": [pred], "selected": [pred], "snr": 10.0,
             "oracle_rms_after_noise_units": 1.0, "shrinkage": 0.9, "oracle_shrinkage": 0.9}
        if exp is not None:
            r["experiment"] = exp
        return r
    amb = "ambiguous between aero_boom_root_offset and aero_boom_linear"
    res = [case(1, "aero_boom_linear", amb, "ambiguous", "aero_boom_root_offset",
                {"resolvable": True, "verdict_kind": "single", "predicted": "aero_boom_linear"}),
           case(2, "aero_boom_linear", amb, "ambiguous", "aero_boom_root_offset",
                {"resolvable": True, "verdict_kind": "ambiguous", "predicted": "aero_boom_root_offset"}),
           case(3, "aero_boom_root_offset", amb, "ambiguous", "aero_boom_root_offset",
                {"resolvable": True, "verdict_kind": "single", "predicted": "aero_boom_linear"}),
           case(4, "aero_boom_linear", amb, "ambiguous", "aero_boom_root_offset", {"resolvable": False}),
           case(5, "srp", "effect srp", "single", "srp")]
    rep = score(res, LIB)
    assert rep["top1_at_snr_ge_2"] == 2 / 5                    # cases 3 and 5 (3's first pick is its truth)
    assert rep["follow_up"] == {"ambiguous_cases": 4, "experiment_resolvable": 3, "resolved_to_truth": 1,
                                "still_ambiguous": 1, "other_verdict": 1, "wrong_after_experiment": 1}
    assert rep["top1_at_snr_ge_2_after_experiment"] == 2 / 5  # 1 and 5 (3 is now wrong; 2 and 4 stay misses)
    assert "follow_up" not in score(res[4:], LIB)
