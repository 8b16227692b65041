"""Residual statistics against closed forms and against the nominal size of the tests under the null."""
from __future__ import annotations

import numpy as np
import pytest

from magsat_ros.diagnosis import stats
from magsat_ros.diagnosis.linear import Arc, build_system, fit_noise_models, general_residuals


def ar1(n: int, phi: float, rng: np.random.Generator) -> np.ndarray:
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1 - phi * phi)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + e[k]
    return x


def test_yule_walker_recovers_ar1_coefficient():
    rng = np.random.default_rng(1)
    m = stats.fit_ar([ar1(4000, 0.6, rng) for _ in range(5)], max_order=4)
    # Yule-Walker standard error of phi for AR(1): sqrt((1 - phi^2) / n), n = 20000 -> 0.0057; allow 4 sigma
    assert m.order >= 1
    assert abs(m.phi[0] - 0.6) < 4 * np.sqrt((1 - 0.36) / 20000)
    assert abs(m.innovation_var - 1.0) < 0.05


def test_effective_sample_size_of_ar1_matches_closed_form():
    rng = np.random.default_rng(2)
    phi, n = 0.7, 200000
    x = ar1(n, phi, rng)
    # long-run variance of the mean of AR(1): n_eff = n (1 - phi) / (1 + phi)
    expected = n * (1 - phi) / (1 + phi)
    assert stats.effective_sample_size(x, max_lag=200) == pytest.approx(expected, rel=0.1)


def test_holm_matches_hand_computation():
    # Holm (1979): sorted p (0.01, 0.02, 0.03, 0.5) x (4, 3, 2, 1) -> 0.04, 0.06, 0.06 (monotone), 0.5
    adj = stats.holm([0.03, 0.01, 0.5, 0.02])
    assert adj == pytest.approx([0.06, 0.04, 0.5, 0.06])


def _null_arcs(rng: np.random.Generator, K: int, n: int, phi: float) -> list[Arc]:
    arcs = []
    for _ in range(K):
        t = np.arange(n) * 60.0
        u = np.mod(2 * np.pi * t / 5540.0 + rng.uniform(0, 2 * np.pi), 2 * np.pi)
        resid = ar1(n, phi, rng)[:, None]
        nuis = np.ones((n, 1, 1))                       # per-arc offset (the "initial state")
        cols = np.stack([np.cos(u), np.sin(2 * u)], axis=1)[:, None, :]
        arcs.append(Arc(t, u, u, resid, nuis, cols, np.ones(n, dtype=bool)))
    return arcs


def test_prewhitened_tests_hold_their_nominal_size_on_autocorrelated_noise():
    """Under the null (AR(1) noise, phi = 0.8, no signal) the 5% test rejects ~5%; naive OLS would reject far more."""
    rng = np.random.default_rng(3)
    rej_white, rej_naive, trials = 0, 0, 300
    for _ in range(trials):
        arcs = _null_arcs(rng, 12, 120, 0.8)
        ar = fit_noise_models(general_residuals(arcs))
        s = build_system(arcs, ar, ["a", "b"])
        rej_white += s.fit([0, 1]).p_value < 0.05
        naive = build_system(arcs, None, ["a", "b"])
        rej_naive += naive.fit([0, 1]).p_model < 0.05
    # binomial(300, 0.05): mean 15, sd 3.8; allow up to 15 + 3.5 sd
    assert rej_white <= 28
    assert rej_naive > 2 * rej_white
