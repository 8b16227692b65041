"""The verdict's later rules on constructed inputs whose answer follows from the rule's text: the held-out
replication test's size and power against their closed forms, the beyond-prior share rule, and the rule that
effects separated only by a manoeuvre the flight lacks are not named apart."""
from __future__ import annotations

import numpy as np
from scipy import stats as sst

from magsat_ros.diagnosis.attribution import Settings
from magsat_ros.diagnosis.pipeline import _beyond_prior_must_explain_all
from magsat_ros.diagnosis.shrinkage import replication


def test_replication_size_under_the_null_matches_its_closed_form():
    """Flight = nominal + white noise, a correction d fitted elsewhere: z = (2 e.d - |d|^2) / (2 |d|) is
    N(-|d|/2, 1), so the rate of "replicated" at 5% is sf(1.645 + |d|/2) (binomial 99.9% band of 4,000 draws)."""
    rng = np.random.default_rng(7)
    n = 3000
    d = rng.normal(size=n)
    d *= 1.0 / np.linalg.norm(d)          # |d| = 1
    hits = 0
    for _ in range(4000):
        e = rng.normal(size=n)
        hits += replication(e, e - d)["p_one_sided"] < 0.05
    expected = float(sst.norm.sf(sst.norm.isf(0.05) + 0.5))
    band = 3.3 * np.sqrt(expected * (1 - expected) / 4000)
    assert abs(hits / 4000 - expected) < band
    assert expected < 0.05                # the test is conservative for any correction fitted to noise


def test_replication_power_for_a_real_effect_matches_its_closed_form():
    """A real effect s, corrected exactly: gain = |s|^2 + 2 e.s, z = |s| / 2 + N(0, 1); with |s| = 6 the rate of
    "replicated" at 5% is sf(1.645 - 3)."""
    rng = np.random.default_rng(8)
    n = 3000
    s_ = rng.normal(size=n)
    s_ *= 6.0 / np.linalg.norm(s_)
    hits = 0
    for _ in range(2000):
        e = rng.normal(size=n)
        hits += replication(s_ + e, e)["p_one_sided"] < 0.05
    expected = float(sst.norm.sf(sst.norm.isf(0.05) - 3.0))
    assert abs(hits / 2000 - expected) < 3.3 * np.sqrt(expected * (1 - expected) / 2000)


def test_replication_needs_matching_samples():
    assert np.isnan(replication(np.ones(3), np.ones(4))["p_one_sided"])


def _v(share_left_groups=("wheel_rpm phase-u",)):
    v = {"verdict": "effect com_offset, beyond its prior", "kind": "single", "effects": ["com_offset"],
         "beyond_prior": {"com_offset": {"com_offset_x_m": {"value": 0.05, "prior": [-0.03, 0.03]}}},
         "prior_detail": "com_offset_x_m = 0.05 (prior [-0.03, 0.03])"}
    remaining = [{"group": g, "significant": True} for g in share_left_groups]
    return v, remaining


def test_a_fit_beyond_its_prior_must_explain_nearly_all_structure():
    st = Settings(min_library_share_beyond_prior=0.95)
    v, rem = _v()
    out = _beyond_prior_must_explain_all(v, rem, 0.80, st)          # 20% of the structure left: rejected
    assert out["kind"] == "not_explained" and out["rejected_verdict"] == v["verdict"]
    assert out["partial_fit"] == ["com_offset"]
    assert _beyond_prior_must_explain_all(v, rem, 0.9997, st) is v  # a true effect beyond its prior: kept
    assert _beyond_prior_must_explain_all(v, [], 0.5, st) is v      # no significant structure left: kept
    inside = {**v, "beyond_prior": None}
    assert _beyond_prior_must_explain_all(inside, rem, 0.80, st) is inside   # within its prior: the 70% rule


def test_a_setting_outside_its_range_is_one_line_naming_it():
    import pytest

    from magsat_ros.core.errors import ParameterError
    with pytest.raises(ParameterError, match=r"replication_alpha = 1.5 is outside its valid range \[1e-09, 0.5\]"):
        Settings.from_mapping({"replication_alpha": 1.5})
    with pytest.raises(ParameterError, match="second_tries = 0"):
        Settings.from_mapping({"second_tries": 0})
    with pytest.raises(ParameterError, match=r"one_boom_length_span_m = -1.0 is outside its valid range \[0, 10\]"):
        Settings.from_mapping({"one_boom_length_span_m": -1.0})
    assert Settings.from_mapping({"replication_alpha": 0.05}).replication_alpha == 0.05


def test_a_comparison_setting_outside_its_range_is_one_line_naming_its_key():
    import pytest

    from magsat_ros.core.errors import ParameterError
    from magsat_ros.diagnosis.model import SelectionSettings
    with pytest.raises(ParameterError, match=r"select_candidates = 0 is outside its valid range \[1, 16\]"):
        SelectionSettings.from_mapping({"select_candidates": 0})
    with pytest.raises(ParameterError, match="prior_widen = 0.5"):
        SelectionSettings.from_mapping({"prior_widen": 0.5})
    assert SelectionSettings.from_mapping({"select_candidates": 6}).candidates == 6


def _held_out(before: np.ndarray, after: np.ndarray) -> dict:
    return {"replication": replication(before, after)}


def test_an_ambiguity_the_held_out_arcs_resolve_names_the_hypothesis_that_replicates():
    """Held-out residual s + e (|s| = 6). X corrects s exactly (z ~ 3 + N(0, 1)); Y's correction d_y (|d_y| = 6)
    is orthogonal to s, so it only adds its own misfit (z ~ -3 + N(0, 1)). The held-out arcs name X, whichever
    hypothesis the training comparison put first; a Y that also carries over (0.9 s) leaves the ambiguity."""
    from magsat_ros.diagnosis.pipeline import held_out_choice
    rng = np.random.default_rng(11)
    n = 3000
    s_ = rng.normal(size=n)
    s_ *= 6.0 / np.linalg.norm(s_)
    d_y = rng.normal(size=n)
    d_y -= (d_y @ s_) / (s_ @ s_) * s_
    d_y *= 6.0 / np.linalg.norm(d_y)
    e = rng.normal(size=n)
    x_fig, y_fig = _held_out(s_ + e, e), _held_out(s_ + e, s_ + e - d_y)
    st = Settings()
    for order, figs in ((["inertia_Ixz", "com_offset"], [y_fig, x_fig]), (["com_offset", "inertia_Ixz"], [x_fig, y_fig])):
        v = {"verdict": f"ambiguous between {order[0]} and {order[1]}", "kind": "ambiguous", "effects": order}
        keep, v1 = held_out_choice(v, figs, st)
        assert order[keep] == "com_offset"
        assert v1["verdict"] == "effect com_offset" and v1["rejected_verdict"] == v["verdict"]
    both = [x_fig, _held_out(s_ + e, 0.1 * s_ + e)]
    neither = [y_fig, _held_out(s_ + e, s_ + e + d_y)]
    v = {"verdict": "ambiguous between com_offset and inertia_Ixz", "kind": "ambiguous",
         "effects": ["com_offset", "inertia_Ixz"]}
    assert held_out_choice(v, both, st) is None
    assert held_out_choice(v, neither, st) is None


def test_boom_laws_are_not_named_apart_on_a_flight_at_one_boom_length():
    """The library tags both boom-length laws ``separated_by: boom_steps``: on a flight whose boom length spans
    less than ``one_boom_length_span_m`` each has the other as its unseparated alternative; with boom steps, or
    for an effect without the tag, there is none; an effect left out of the diagnosis is no alternative."""
    from magsat_ros.diagnosis.effects import load_effects
    from magsat_ros.diagnosis.pipeline import unseparated_sibling
    lib = load_effects()
    st = Settings.from_mapping({})
    assert st.one_boom_length_span_m == 0.5
    assert unseparated_sibling("aero_boom_linear", lib, 0.0, st) == "aero_boom_root_offset"
    assert unseparated_sibling("aero_boom_root_offset", lib, 0.49, st) == "aero_boom_linear"
    assert unseparated_sibling("aero_boom_root_offset", lib, 0.5, st) is None       # boom steps separate them
    assert unseparated_sibling("com_offset", lib, 0.0, st) is None
    assert unseparated_sibling("aero_boom_linear", {n: e for n, e in lib.items() if n != "aero_boom_root_offset"},
                               0.0, st) is None


def test_an_unknown_separating_manoeuvre_is_one_line_naming_it(tmp_path):
    import pytest
    import yaml

    from magsat_ros.core.errors import ParameterError
    from magsat_ros.diagnosis.effects import effects_config_path, load_effects
    doc = yaml.safe_load(effects_config_path().read_text(encoding="utf-8"))
    doc["effects"]["aero_boom_linear"]["separated_by"] = "wheel_steps"
    f = tmp_path / "effects.yaml"
    f.write_text(yaml.safe_dump(doc), encoding="utf-8")
    with pytest.raises(ParameterError, match="effect 'aero_boom_linear': separated_by must be one of boom_steps, "
                                             "got 'wheel_steps'"):
        load_effects(f)
