"""Arc regression: nuisance projection against the full joint least squares (Frisch-Waugh-Lovell), calibrated errors."""
from __future__ import annotations

import numpy as np

from magsat_ros.diagnosis.linear import Arc, band_columns, build_system, phase_columns


def _arcs(rng, beta, K=8, n=150, C=2, q=3, noise=1.0):
    arcs = []
    for _ in range(K):
        t = np.arange(n) * 60.0
        u = np.mod(2 * np.pi * t / 5540.0 + rng.uniform(0, 6.3), 2 * np.pi)
        N = rng.normal(size=(n, C, q)) + np.linspace(0, 1, n)[:, None, None]
        S = np.stack([np.cos(u)[:, None] * [1.0, 0.5], (t / t[-1])[:, None] * [0.3, 1.0]], axis=2)
        g = rng.normal(size=q) * 5
        r = N @ g + S @ beta + noise * rng.normal(size=(n, C))
        arcs.append(Arc(t, u, u, r, N, S, np.ones(n, dtype=bool)))
    return arcs


def test_projected_fit_equals_full_joint_least_squares():
    rng = np.random.default_rng(4)
    arcs = _arcs(rng, np.array([0.7, -1.2]))
    s = build_system(arcs, None, ["a", "b"])
    beta = s.fit([0, 1]).beta
    # the full design: per-arc nuisance blocks (block diagonal) plus the shared columns
    K, q = len(arcs), arcs[0].nuisance.shape[2]
    rows = []
    ys = []
    for k, a in enumerate(arcs):
        n, C, _ = a.nuisance.shape
        blk = np.zeros((n * C, K * q))
        blk[:, k * q:(k + 1) * q] = a.nuisance.reshape(n * C, q)
        rows.append(np.hstack([blk, a.columns.reshape(n * C, -1)]))
        ys.append(a.resid.reshape(-1))
    full = np.linalg.lstsq(np.vstack(rows), np.concatenate(ys), rcond=None)[0]
    np.testing.assert_allclose(beta, full[-2:], rtol=1e-9, atol=1e-12)


def test_parameter_errors_are_calibrated():
    """z = (beta_hat - beta) / sigma over repetitions has unit spread (the stated sigma is honest)."""
    rng = np.random.default_rng(5)
    truth = np.array([0.3, -0.2])
    z = []
    for _ in range(120):
        s = build_system(_arcs(rng, truth, K=10), None, ["a", "b"])
        f = s.fit([0, 1])
        z.append((f.beta - truth) / f.sigma)
    z = np.array(z)
    # the larger of model and cluster sigma: spread at most 1 (conservative), not much below it
    assert 0.6 < z.std() < 1.15
    assert abs(z.mean()) < 0.2


def test_band_and_phase_regressors():
    t = np.linspace(0, 86400, 1441)
    u = np.mod(2 * np.pi * t / 5540.0, 2 * np.pi)
    X, names = band_columns(t, u, 0.0, 86400.0)
    assert names.count("1/rev") == 2 and names.count("multi-day") == 3
    # Legendre P2..P4 are orthogonal on [-1, 1] to the constant and the trend (closed form, uniform grid)
    G = X[:, [0, 1, 6, 7, 8]].T @ X[:, [0, 1, 6, 7, 8]] / t.size
    assert np.max(np.abs(G - np.diag(np.diag(G)))) < 2e-3
    P = phase_columns(u)
    assert np.all(P.sum(axis=1) == 1)          # every sample in exactly one bin
    assert P[0, 0] == 1                        # u = 0 (ascending node) is in the bin centred on 0
