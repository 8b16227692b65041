"""The parametric-bootstrap test of two collinear hypotheses (diagnosis/hypothesis_test.py) on constructed gaps.

Truths: with normal gaps the studentized distance of a new draw from B draws is t(B - 1) distributed, so the true
hypothesis is rejected at the stated rate alpha (binomial band of the Monte Carlo); well separated hypotheses are
told apart; overlapping ones are "ambiguous"; a gap no hypothesis produces concludes nothing.
"""
from __future__ import annotations

import numpy as np

from magsat_ros.diagnosis.hypothesis_test import decide


def test_the_true_hypothesis_is_rejected_at_the_stated_rate():
    rng = np.random.default_rng(3)
    alpha, n, hits = 0.05, 6000, 0
    for _ in range(n):
        reps = rng.normal(30.0, 5.0, 16)
        hits += decide("x", "y", float(rng.normal(30.0, 5.0)), {"x": reps, "y": reps - 60.0}, alpha)["under_x"]["rejected"]
    assert abs(hits / n - alpha) < 3.3 * np.sqrt(alpha * (1 - alpha) / n)


def test_separated_hypotheses_are_told_apart_and_overlapping_ones_are_ambiguous():
    rng = np.random.default_rng(4)
    ux, uy = rng.normal(30.0, 5.0, 16), rng.normal(-30.0, 5.0, 16)
    assert decide("x", "y", 28.0, {"x": ux, "y": uy}, 0.01)["decision"] == "x"
    assert decide("x", "y", -27.0, {"x": ux, "y": uy}, 0.01)["decision"] == "y"
    vx, vy = rng.normal(2.0, 5.0, 16), rng.normal(-2.0, 5.0, 16)
    assert decide("x", "y", 0.5, {"x": vx, "y": vy}, 0.01)["decision"] == "ambiguous"
    out = decide("x", "y", 400.0, {"x": ux, "y": uy}, 0.01)
    assert out["decision"] is None and out["under_x"]["rejected"] and out["under_y"]["rejected"]
