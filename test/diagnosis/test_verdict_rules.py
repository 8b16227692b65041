"""The verdict's later rules on constructed inputs whose answer follows from the rule's text: the held-out
replication test against scipy's one-sample t test, its size under the null, and the beyond-prior share rule."""
from __future__ import annotations

import numpy as np
from scipy import stats as sst

from magsat_ros.diagnosis.attribution import Settings
from magsat_ros.diagnosis.pipeline import _beyond_prior_must_explain_all
from magsat_ros.diagnosis.shrinkage import replication


def test_replication_is_scipys_one_sided_t_test():
    g = np.array([3.1, 0.4, 2.2, -0.5, 1.7, 0.9])
    rep = replication(g)
    ref = sst.ttest_1samp(g, 0.0, alternative="greater")
    assert rep["arcs"] == 6
    assert abs(rep["t"] - ref.statistic) < 1e-12 and abs(rep["p_one_sided"] - ref.pvalue) < 1e-12


def test_replication_rejects_at_its_nominal_rate_under_the_null():
    """A correction fitted to noise gains nothing out of sample: per-arc gains symmetric about zero (here
    normal) are declared replicated at the 5% level in 5% of draws (binomial 99.9% band of 4,000 draws)."""
    rng = np.random.default_rng(7)
    p = np.array([replication(rng.normal(size=6))["p_one_sided"] for _ in range(4000)])
    rate = float(np.mean(p < 0.05))
    band = 3.3 * np.sqrt(0.05 * 0.95 / 4000)
    assert abs(rate - 0.05) < band


def test_replication_needs_two_arcs():
    assert np.isnan(replication(np.array([1.0]))["p_one_sided"])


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
