"""Statistics of residuals: autocorrelation-aware noise models, significance tests, multiple-testing control.

Residual samples are organised in *arcs* (contiguous spans of one to two orbits on which the initial state is
re-estimated). Serial correlation is handled two ways, and the diagnoser uses the more conservative:

* prewhitening with an autoregressive model AR(p) per channel (Yule-Walker, order by BIC; Box, Jenkins & Reinsel,
  *Time Series Analysis*, ch. 3 and 7), applied within each arc, after which ordinary F tests hold;
* cluster-robust (sandwich) covariances with arcs as clusters (Liang & Zeger 1986; Cameron & Miller 2015), referred
  to an F(q, K - 1) distribution for K arcs.

Multiple testing is controlled with Holm's step-down procedure (Holm 1979) over every test of one family.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, stats

__all__ = ["ArModel", "fit_ar", "ar_filter", "holm", "effective_sample_size", "robust_sigma",
           "f_test_pvalue", "wald_cluster_pvalue", "block_bootstrap_indices", "percentile_ci"]


@dataclass(frozen=True)
class ArModel:
    """x_t = sum_k phi_k x_{t-k} + e_t, var(e) = innovation_var."""

    phi: np.ndarray
    innovation_var: float

    @property
    def order(self) -> int:
        return int(self.phi.size)

    def variance_inflation(self) -> float:
        """Long-run variance of the mean over the innovation variance: 1 / (1 - sum phi)^2 (Box et al. 3.4)."""
        s = 1.0 - float(np.sum(self.phi))
        return 1.0 / max(s * s, 1e-12)


def _autocov(segments: list[np.ndarray], max_lag: int) -> tuple[np.ndarray, int]:
    """Pooled biased autocovariance over segments (each demeaned), lags 0..max_lag."""
    acov = np.zeros(max_lag + 1)
    n_tot = 0
    for x in segments:
        x = np.asarray(x, dtype=float)
        x = x[np.isfinite(x)]
        n = x.size
        if n <= max_lag + 1:
            continue
        x = x - x.mean()
        for k in range(max_lag + 1):
            acov[k] += float(np.dot(x[: n - k], x[k:]))
        n_tot += n
    if n_tot == 0:
        return acov, 0
    return acov / n_tot, n_tot


def fit_ar(segments: list[np.ndarray], max_order: int = 6) -> ArModel:
    """Yule-Walker AR fit over several segments, order 0..max_order chosen by BIC.

    Coefficients are clipped to a stationary model (all roots outside the unit circle, checked numerically) so the
    whitening filter never amplifies a smooth signal without bound.
    """
    acov, n = _autocov(segments, max_order)
    if n == 0 or acov[0] <= 0.0:
        return ArModel(np.zeros(0), float(acov[0]) if n else 1.0)
    best = ArModel(np.zeros(0), float(acov[0]))
    best_bic = n * np.log(acov[0])
    for p in range(1, max_order + 1):
        r = acov[: p + 1]
        try:
            phi = linalg.solve_toeplitz(r[:p], r[1 : p + 1])
        except (linalg.LinAlgError, ValueError):
            break
        var = float(r[0] - np.dot(phi, r[1 : p + 1]))
        if var <= 0.0:
            break
        roots = np.roots(np.concatenate([[1.0], -phi]))
        if np.any(np.abs(roots) >= 0.995):
            break
        bic = n * np.log(var) + p * np.log(n)
        if bic < best_bic:
            best, best_bic = ArModel(phi, var), bic
    return best


def ar_filter(x: np.ndarray, model: ArModel) -> np.ndarray:
    """Whiten along axis 0: e_t = x_t - sum phi_k x_{t-k}; the first p rows are dropped (no history).

    ``x`` may be 1-D or 2-D (columns filtered alike, e.g. a residual and its regressors).
    """
    x = np.asarray(x, dtype=float)
    p = model.order
    if p == 0:
        return x.copy()
    if x.shape[0] <= p:
        return x[:0].copy()
    out = x[p:].copy()
    for k, ph in enumerate(model.phi, start=1):
        out -= ph * x[p - k : x.shape[0] - k]
    return out


def holm(pvalues: "np.ndarray | list[float]") -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (step-down, monotone; Holm 1979)."""
    p = np.asarray(pvalues, dtype=float)
    m = p.size
    if m == 0:
        return p
    order = np.argsort(p)
    adj = np.empty(m)
    running = 0.0
    for rank, idx in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[idx]))
        adj[idx] = running
    return adj


def effective_sample_size(x: np.ndarray, max_lag: int | None = None) -> float:
    """n_eff = n / (1 + 2 sum_k rho_k), the sum truncated at the first non-positive rho (Geyer's initial sequence)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    n = x.size
    if n < 4:
        return float(n)
    x = x - x.mean()
    var = float(np.dot(x, x)) / n
    if var == 0.0:
        return float(n)
    max_lag = min(n // 3, max_lag or 500)
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[: max_lag + 1] / n / var
    s = 0.0
    for k in range(1, max_lag + 1):
        if ac[k] <= 0.0:
            break
        s += ac[k]
    return float(n / (1.0 + 2.0 * s))


def robust_sigma(x: np.ndarray) -> float:
    """White-noise sigma from first differences, robust to outliers and smooth signals: MAD(diff) * 1.4826 / sqrt 2."""
    x = np.asarray(x, dtype=float)
    d = np.diff(x[np.isfinite(x)])
    if d.size < 2:
        return float("nan")
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def f_test_pvalue(ss_explained: float, q: int, ss_resid: float, dof: int) -> float:
    """p-value of adding q regressors that explain ss_explained, with ss_resid on dof residual degrees of freedom."""
    if q <= 0 or dof <= 0 or ss_resid <= 0.0:
        return 1.0
    f = (ss_explained / q) / (ss_resid / dof)
    return float(stats.f.sf(f, q, dof))


def wald_cluster_pvalue(beta: np.ndarray, cov: np.ndarray, n_clusters: int) -> float:
    """Wald test of beta = 0 with a cluster-robust covariance, F(q, G - 1) reference (Cameron & Miller 2015)."""
    q = beta.size
    if n_clusters - 1 < 1 or q == 0:
        return 1.0
    try:
        w = float(beta @ np.linalg.solve(cov, beta))
    except np.linalg.LinAlgError:
        w = float(beta @ np.linalg.pinv(cov) @ beta)
    return float(stats.f.sf(w / q, q, n_clusters - 1))


def block_bootstrap_indices(n_blocks: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """(n_boot, n_blocks) indices resampling whole blocks (arcs) with replacement (Kunsch 1989)."""
    return rng.integers(0, n_blocks, size=(n_boot, n_blocks))


def percentile_ci(samples: np.ndarray, level: float = 0.9) -> tuple[float, float]:
    lo = (1.0 - level) / 2.0
    s = np.asarray(samples, dtype=float)
    s = s[np.isfinite(s)]
    if s.size == 0:
        return (float("nan"), float("nan"))
    return (float(np.quantile(s, lo)), float(np.quantile(s, 1.0 - lo)))
