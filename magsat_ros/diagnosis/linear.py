"""Arc-structured linear regression of residuals on signatures, with the nuisance initial state projected out.

The data are arcs k = 1..K. On arc k the residual r_k (flight minus nominal simulation, samples x channels, each
channel divided by its noise scale) is modelled as

    r_k = N_k g_k + S_k beta + e_k

with N_k the arc's nuisance columns (sensitivity to the arc's initial state, re-estimated per arc), S_k columns
shared by all arcs (effect signatures per unit parameter, or band / phase regressors) and e_k noise with an
AR(p) structure per channel. Each channel's time series is whitened with its AR filter within the arc
(prewhitening = GLS), then N_k is projected out (Frisch-Waugh-Lovell: regressing the projected r on the projected S
gives the same beta as the full regression). Only the per-arc Gram blocks are kept:

    G_k = S~_k' S~_k,  h_k = S~_k' r~_k,  rr_k = r~_k' r~_k,  M_k = rows,

so every sub-model fit (a subset of columns) is a small solve, and cluster-robust (sandwich) covariances with
arcs as clusters come from the same blocks.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import stats
from .stats import ArModel

__all__ = ["Arc", "ArcSystem", "SubFit", "build_system", "general_residuals", "fit_noise_models",
           "band_columns", "phase_columns", "BANDS", "N_PHASE_BINS"]

BANDS = ("secular", "1/rev", "2/rev", "multi-day")
N_PHASE_BINS = 12


@dataclass
class Arc:
    """One arc of binned samples.

    resid: (n, C) flight minus nominal in noise units (NaN = gap); nuisance: (n, C, q); columns: (n, C, P)
    shared columns; t_s, u_rad (argument of latitude), f_rad (true anomaly): (n,); use: (n,) bool fit mask.
    """

    t_s: np.ndarray
    u_rad: np.ndarray
    f_rad: np.ndarray
    resid: np.ndarray
    nuisance: np.ndarray
    columns: np.ndarray
    use: np.ndarray


def _stack_whitened(arc: Arc, models: Sequence[ArModel] | None, col_idx: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whiten each channel along time, drop gaps, stack channels: (r (M,), N (M,q), S (M,P))."""
    n, C = arc.resid.shape
    cols = arc.columns if col_idx is None else arc.columns[:, :, col_idx]
    rs, ns, ss = [], [], []
    for c in range(C):
        r = np.where(arc.use, arc.resid[:, c], np.nan)
        block = np.concatenate([r[:, None], arc.nuisance[:, c, :], cols[:, c, :]], axis=1)
        if models is not None:
            block = stats.ar_filter(block, models[c]) / np.sqrt(models[c].innovation_var if models[c].innovation_var > 0 else 1.0)
        ok = np.all(np.isfinite(block), axis=1)
        block = block[ok]
        rs.append(block[:, 0])
        ns.append(block[:, 1 : 1 + arc.nuisance.shape[2]])
        ss.append(block[:, 1 + arc.nuisance.shape[2] :])
    return np.concatenate(rs), np.concatenate(ns), np.concatenate(ss)


def _project(r: np.ndarray, N: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Remove the span of N from r and S; returns (r_perp, S_perp, rank of N)."""
    if N.shape[1] == 0 or N.shape[0] == 0:
        return r, S, 0
    scale = np.linalg.norm(N, axis=0)
    keep = scale > 0
    if not np.any(keep):
        return r, S, 0
    Q, R = np.linalg.qr(N[:, keep] / scale[keep])
    d = np.abs(np.diag(R))
    Q = Q[:, d > 1e-9 * max(d.max(), 1e-300)]
    return r - Q @ (Q.T @ r), S - Q @ (Q.T @ S), Q.shape[1]


@dataclass
class SubFit:
    idx: np.ndarray
    beta: np.ndarray
    ss_resid: float
    ss_explained: float
    dof: int
    cov_model: np.ndarray
    cov_cluster: np.ndarray
    p_model: float
    p_cluster: float

    @property
    def p_value(self) -> float:
        """The more conservative of the prewhitened F test and the cluster-robust Wald test.

        The cluster-robust test needs many more arcs than tested columns; with fewer than 2 q + 1 arcs its
        covariance is rank-deficient and only the prewhitened F test is used (p_cluster is NaN then).
        """
        if not np.isfinite(self.p_cluster):
            return self.p_model
        return max(self.p_model, self.p_cluster)

    @property
    def sigma(self) -> np.ndarray:
        """Parameter standard errors: the larger of the model-based and the cluster-robust ones."""
        return np.sqrt(np.maximum(np.diag(self.cov_model), np.diag(self.cov_cluster)))


@dataclass
class ArcSystem:
    """Per-arc Gram blocks of the whitened, nuisance-projected regression."""

    G: np.ndarray          # (K, P, P)
    h: np.ndarray          # (K, P)
    rr: np.ndarray         # (K,)
    rows: np.ndarray       # (K,)
    nuis_rank: np.ndarray  # (K,)
    labels: list[str] = field(default_factory=list)

    @property
    def n_arcs(self) -> int:
        return int(self.G.shape[0])

    @property
    def ss_total(self) -> float:
        return float(self.rr.sum())

    def dof(self, n_cols: int) -> int:
        return int(self.rows.sum() - self.nuis_rank.sum() - n_cols)

    def fit(self, idx: "Sequence[int] | np.ndarray", base: "Sequence[int] | np.ndarray" = ()) -> SubFit:
        """Least squares on columns idx (+ base, reported on idx only through the partial test).

        The test is the partial F (and cluster-robust Wald) of the idx columns given the base columns.
        """
        idx = np.asarray(list(idx), dtype=int)
        base = np.asarray([b for b in base if b not in set(idx.tolist())], dtype=int)
        full = np.concatenate([base, idx]).astype(int)
        G = self.G.sum(axis=0)[np.ix_(full, full)]
        h = self.h.sum(axis=0)[full]
        beta_full = _solve(G, h)
        ss_res = self.ss_total - float(h @ beta_full)
        dof = max(self.dof(full.size), 1)
        s2 = max(ss_res, 0.0) / dof
        if base.size:
            Gb = G[: base.size, : base.size]
            hb = h[: base.size]
            ss_base = self.ss_total - float(hb @ _solve(Gb, hb))
        else:
            ss_base = self.ss_total
        ss_expl = max(ss_base - ss_res, 0.0)
        Ginv = _pinv(G)
        cov_m = s2 * Ginv
        # cluster-robust: bread Ginv, meat sum over arcs of score outer products; small-sample factor K/(K-1)
        scores = self.h[:, full] - np.einsum("kij,j->ki", self.G[np.ix_(np.arange(self.n_arcs), full, full)],
                                             beta_full)
        K = self.n_arcs
        meat = scores.T @ scores * (K / max(K - 1, 1))
        cov_c = Ginv @ meat @ Ginv
        sl = slice(base.size, full.size)
        beta = beta_full[sl]
        p_model = stats.f_test_pvalue(ss_expl, idx.size, max(ss_res, 1e-300), dof)
        p_clust = stats.wald_cluster_pvalue(beta, cov_c[sl, sl], K) if K - 1 >= 2 * idx.size else float("nan")
        return SubFit(idx, beta, ss_res, ss_expl, dof, cov_m[sl, sl], cov_c[sl, sl], p_model, p_clust)


def jackknife_cov(system: "ArcSystem", idx: "Sequence[int]") -> np.ndarray:
    """Delete-one-arc jackknife covariance of the least-squares coefficients on columns idx (CR3 in the
    cluster-robust literature: (K - 1) / K sum_k (b_(-k) - b_mean)(.)^T, b_(-k) from the Gram sums without arc k).
    Conservative with few clusters, where the plain sandwich (CR1) underestimates; used with a t(K - 1) reference.
    """
    idx = np.asarray(list(idx), dtype=int)
    K = system.n_arcs
    if K < 3 or idx.size == 0:
        return np.full((idx.size, idx.size), np.nan)
    Gs = system.G[:, idx][:, :, idx]
    hs = system.h[:, idx]
    G, h = Gs.sum(axis=0), hs.sum(axis=0)
    b = np.stack([_solve(G - Gs[k], h - hs[k]) for k in range(K)])
    d = b - b.mean(axis=0)
    return (K - 1) / K * d.T @ d


def _solve(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    if G.size == 0:
        return np.zeros(0)
    try:
        return np.linalg.solve(G, h)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(G, h, rcond=None)[0]


def _pinv(G: np.ndarray) -> np.ndarray:
    if G.size == 0:
        return np.zeros((0, 0))
    return np.linalg.pinv(G, rcond=1e-12)


def build_system(arcs: Sequence[Arc], models: Sequence[ArModel] | None, labels: Sequence[str],
                 col_idx: np.ndarray | None = None) -> ArcSystem:
    """Whiten (if models given), project the nuisance out per arc and keep the Gram blocks."""
    P = arcs[0].columns.shape[2] if col_idx is None else len(col_idx)
    K = len(arcs)
    G = np.zeros((K, P, P))
    h = np.zeros((K, P))
    rr = np.zeros(K)
    rows = np.zeros(K, dtype=int)
    qr = np.zeros(K, dtype=int)
    for k, arc in enumerate(arcs):
        r, N, S = _stack_whitened(arc, models, col_idx)
        r, S, q = _project(r, N, S)
        G[k] = S.T @ S
        h[k] = S.T @ r
        rr[k] = float(r @ r)
        rows[k] = r.size
        qr[k] = q
    lab = list(labels) if col_idx is None else [labels[i] for i in col_idx]
    return ArcSystem(G, h, rr, rows, qr, lab)


def general_residuals(arcs: Sequence[Arc], beta: np.ndarray | None = None) -> list[list[np.ndarray]]:
    """Per arc and channel, the time series left after the nuisance and ``beta`` on all columns (unwhitened).

    With beta=None the general model's own least-squares beta (over every column) is used. Used to fit the noise
    AR models on a residual from which every structured regressor has been removed (Cochrane-Orcutt).
    """
    if beta is None:
        sysu = build_system(arcs, None, [str(i) for i in range(arcs[0].columns.shape[2])])
        beta = _solve_ridge(sysu.G.sum(axis=0), sysu.h.sum(axis=0))
    out: list[list[np.ndarray]] = []
    for arc in arcs:
        n, C = arc.resid.shape
        pred = np.einsum("ncp,p->nc", arc.columns, beta)
        e = np.where(arc.use[:, None], arc.resid - pred, np.nan)
        # per-arc nuisance fit on the stacked channels (NaN rows dropped)
        ok = np.all(np.isfinite(e), axis=1)
        N = arc.nuisance[ok].reshape(-1, arc.nuisance.shape[2]) if arc.nuisance.shape[2] else None
        series = e.copy()
        if N is not None and ok.any():
            g = np.linalg.lstsq(N, e[ok].reshape(-1), rcond=None)[0]
            series[ok] = e[ok] - np.einsum("ncq,q->nc", arc.nuisance[ok], g)
        out.append([series[:, c] for c in range(C)])
    return out


def _solve_ridge(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Minimum-norm least squares (the general model's columns are collinear by construction)."""
    return np.linalg.lstsq(G, h, rcond=1e-10)[0]


def fit_noise_models(resid_series: list[list[np.ndarray]], max_order: int = 6) -> list[ArModel]:
    """One AR model per channel from the general residual's contiguous runs (gaps split the runs)."""
    C = len(resid_series[0])
    models = []
    for c in range(C):
        segs: list[np.ndarray] = []
        for arc_series in resid_series:
            x = arc_series[c]
            ok = np.isfinite(x)
            # split at gaps
            edges = np.flatnonzero(np.diff(ok.astype(int)) != 0) + 1
            for seg in np.split(np.arange(x.size), edges):
                if seg.size and ok[seg[0]]:
                    segs.append(x[seg])
        models.append(stats.fit_ar(segs, max_order))
    return models


def band_columns(t_s: np.ndarray, u_rad: np.ndarray, t0_s: float, span_s: float) -> tuple[np.ndarray, list[str]]:
    """Regressors of the four bands on one channel: (n, 9) and their band label per column.

    secular: 1 and the linear trend over the span; 1/rev: cos u, sin u; 2/rev: cos 2u, sin 2u (u = argument of
    latitude, so the harmonics are phase-locked to the orbit); multi-day: Legendre P2..P4 of time over the span
    (variations on a scale of a day or more beyond the trend).
    """
    x = 2.0 * (t_s - t0_s) / max(span_s, 1.0) - 1.0
    cols = [np.ones_like(x), x, np.cos(u_rad), np.sin(u_rad), np.cos(2 * u_rad), np.sin(2 * u_rad),
            0.5 * (3 * x**2 - 1), 0.5 * (5 * x**3 - 3 * x), (35 * x**4 - 30 * x**2 + 3) / 8.0]
    names = ["secular"] * 2 + ["1/rev"] * 2 + ["2/rev"] * 2 + ["multi-day"] * 3
    return np.stack(cols, axis=1), names


def phase_columns(angle_rad: np.ndarray, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """Indicator columns of n_bins equal bins of an orbital angle (bin 0 centred on angle 0)."""
    w = 2 * np.pi / n_bins
    b = np.floor(np.mod(angle_rad + w / 2, 2 * np.pi) / w).astype(int) % n_bins
    out = np.zeros((angle_rad.size, n_bins))
    out[np.arange(angle_rad.size), b] = 1.0
    return out
