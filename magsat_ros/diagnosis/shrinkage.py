"""How far the gap shrinks: the held-out arcs simulated nominal and corrected, RMS per channel with arc-bootstrap
intervals and the share of the gap above the noise floor that the correction closes; the misfit check of a model
on its own arcs; the traces behind the figures."""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from . import stats
from .baseline import ArcPlan
from .channels import CHANNELS
from .linear import general_residuals
from .model import CH, GAP_ABOVE_FLOOR, ArcRun, Diagnoser, Theta

__all__ = ["holdout_shrinkage", "misfit", "replication", "replication_between", "stationary_sd", "traces"]


def _holdout_arcs(d: Diagnoser, theta: Theta, label: str) -> tuple[list[ArcRun], list[Any]]:
    """The model at ``theta`` on the held-out arcs: its runs and their arcs on the fit channels."""
    runs = d.run_all(d.holdout, theta, [], label)
    arcs, _, _, _ = d.make_arcs(d.holdout, runs, d.fit_idx, [], struct=False)
    return runs, arcs


def holdout_shrinkage(d: Diagnoser, theta: Theta, ar: Sequence[stats.ArModel]) -> dict[str, Any]:
    """RMS per channel on the held-out arcs, nominal vs corrected, nuisance re-estimated per arc."""
    _, ab = _holdout_arcs(d, Theta(), "held-out nominal")
    after, aa = _holdout_arcs(d, theta, "held-out corrected")
    sb = general_residuals(ab, beta=np.zeros(0))
    sa = general_residuals(aa, beta=np.zeros(0))
    K = len(ab)
    C = len(d.fit_idx)
    # per arc, per channel: sum of squares and counts (physical units)
    ssb = np.zeros((K, C)); ssa = np.zeros((K, C)); cnt = np.zeros((K, C))
    for k in range(K):
        for c in range(C):
            xb = sb[k][c] * d.scale[d.fit_idx[c]]
            xa = sa[k][c] * d.scale[d.fit_idx[c]]
            ok = np.isfinite(xb) & np.isfinite(xa)
            ssb[k, c] = float(np.sum(xb[ok] ** 2)); ssa[k, c] = float(np.sum(xa[ok] ** 2)); cnt[k, c] = ok.sum()
    # noise floor: the AR model's stationary variance of the general (fully explained) residual, per channel
    floor = np.array([stationary_sd(m) * d.scale[d.fit_idx[c]] for c, m in enumerate(ar)])
    rng = np.random.default_rng(12345)
    idx = stats.block_bootstrap_indices(K, d.cfg.n_boot, rng)
    out: dict[str, Any] = {"channels": {}, "noise_floor": {}, "ci_level": d.cfg.ci_level}
    for c in range(C):
        name = d.fit_names[c]
        rb = float(np.sqrt(ssb[:, c].sum() / max(cnt[:, c].sum(), 1)))
        ra = float(np.sqrt(ssa[:, c].sum() / max(cnt[:, c].sum(), 1)))
        bb = np.sqrt(ssb[idx, c].sum(axis=1) / np.maximum(cnt[idx, c].sum(axis=1), 1))
        ba = np.sqrt(ssa[idx, c].sum(axis=1) / np.maximum(cnt[idx, c].sum(axis=1), 1))
        fl = floor[c]
        share = _closed(rb, ra, fl)
        bs = np.array([_closed(x, y, fl) for x, y in zip(bb, ba)])
        out["channels"][name] = {"rms_before": rb, "rms_after": ra,
                                 "rms_before_ci": stats.percentile_ci(bb, d.cfg.ci_level),
                                 "rms_after_ci": stats.percentile_ci(ba, d.cfg.ci_level),
                                 "gap_closed_share": share, "gap_closed_ci": stats.percentile_ci(bs, d.cfg.ci_level)}
        out["noise_floor"][name] = float(fl)
    # all fit channels together, in noise-floor units
    wb = (ssb / np.maximum(floor, 1e-300) ** 2).sum(axis=1)
    wa = (ssa / np.maximum(floor, 1e-300) ** 2).sum(axis=1)
    n_all = cnt.sum(axis=1)
    rb = math.sqrt(wb.sum() / max(n_all.sum(), 1)); ra = math.sqrt(wa.sum() / max(n_all.sum(), 1))
    bsb = np.sqrt(wb[idx].sum(axis=1) / np.maximum(n_all[idx].sum(axis=1), 1))
    bsa = np.sqrt(wa[idx].sum(axis=1) / np.maximum(n_all[idx].sum(axis=1), 1))
    bs = np.array([_closed(x, y, 1.0) for x, y in zip(bsb, bsa)])
    out["misfit_holdout"] = misfit(d, d.holdout, after, floor)
    out["replication"] = _replication_at(ab, aa, ar)
    out["_series"] = {"bin_s": d.cfg.bin_s, "channels": list(d.fit_names),
                      "before": [[sb[k][c] * d.scale[d.fit_idx[c]] for c in range(C)] for k in range(K)],
                      "after": [[sa[k][c] * d.scale[d.fit_idx[c]] for c in range(C)] for k in range(K)]}
    out["all"] = {"rms_before_noise_units": rb, "rms_after_noise_units": ra, "gap_closed_share": _closed(rb, ra, 1.0),
                  "gap_closed_ci": stats.percentile_ci(bs, d.cfg.ci_level),
                  "rms_after_noise_units_ci": stats.percentile_ci(bsa, d.cfg.ci_level)}
    return out


def replication(r_before: np.ndarray, r_after: np.ndarray) -> dict[str, Any]:
    """Does the correction found on the training arcs improve the held-out arcs? ``r_before`` / ``r_after``: the
    held-out residual of the nominal / corrected model, whitened by the noise models and nuisance-projected per arc
    (the metric of every training test), element by element the same samples.

    Out-of-sample likelihood ratio: gain = |r_before|^2 - |r_after|^2. If the flight is the nominal model plus
    noise e (unit variance after whitening) and the correction d = r_before - r_after was fitted on other data,
    gain = 2 e.d - |d|^2: mean -|d|^2, standard deviation 2 |d|. The one-sided z = gain / (2 |d|) is then normal
    with mean -|d| / 2 and unit variance, so z > z(1 - alpha) has probability at most alpha; a real effect s gains
    |s|^2 on average (z ~ |s| / 2)."""
    from scipy import stats as sst
    rb = np.asarray(r_before, dtype=float)
    ra = np.asarray(r_after, dtype=float)
    if rb.shape != ra.shape or rb.size == 0:
        return {"samples": int(min(rb.size, ra.size)), "gain": math.nan, "correction_norm": math.nan,
                "z": math.nan, "p_one_sided": math.nan}
    ok = np.isfinite(rb) & np.isfinite(ra)
    rb, ra = rb[ok], ra[ok]
    gain = float(rb @ rb - ra @ ra)
    dn = float(np.linalg.norm(rb - ra))
    z = gain / (2.0 * dn) if dn > 0.0 else 0.0
    return {"samples": int(rb.size), "gain": gain, "correction_norm": dn, "z": z,
            "p_one_sided": float(sst.norm.sf(z))}


def replication_between(d: Diagnoser, theta_before: Theta, theta_after: Theta, ar: Sequence[stats.ArModel]
                        ) -> dict[str, Any]:
    """``replication`` of the step from one fitted model to another on the held-out arcs (e.g. a second effect
    added to the first): does the change the training arcs chose also improve the arcs they did not see?"""
    _, ab = _holdout_arcs(d, theta_before, "held-out: model before")
    _, aa = _holdout_arcs(d, theta_after, "held-out: model after")
    return _replication_at(ab, aa, ar)


def _replication_at(ab: Sequence[Any], aa: Sequence[Any], ar: Sequence[stats.ArModel]) -> dict[str, Any]:
    from .model import _whitened_vector
    rb, _ = _whitened_vector(ab, ar)
    ra, _ = _whitened_vector(aa, ar)
    return replication(rb, ra)


def misfit(d: "Diagnoser", plans: Sequence[ArcPlan], runs: Sequence["ArcRun"], floor: np.ndarray) -> dict[str, Any]:
    """RMS residual of a model per fit channel over its reference level, after the per-arc nuisance fit, on the
    arcs where the model's flight logic took the flight's discrete decisions (coil firings and momentum dumps in
    the same bins: after a different decision an arc diverges for any model, the true one included, and says
    nothing about a continuous effect). Reference: the channel's noise floor, for RA, Dec and pitch at least the
    definitive attitude's specified accuracy per bin (attitude_definitive_noise_arcsec per sample at 0.1 Hz), so
    that a graph bag's exact truth odometry does not turn sub-arcsecond restart artefacts into misfit."""
    ci = CH["coil_duty"]
    same = []
    for plan, run in zip(plans, runs):
        fa = d.flight_arc(plan)
        n = run.nominal.shape[0]
        same.append(bool(np.all((np.nan_to_num(fa["coil_duty"][:n]) > 0) == (np.nan_to_num(run.nominal[:, ci]) > 0))))
    keep = [k for k, ok in enumerate(same) if ok]
    C = len(d.fit_idx)
    spec_deg = float(d.model["attitude_definitive_noise_arcsec"]) / 3600.0 / math.sqrt(max(d.cfg.bin_s / 10.0, 1.0))
    ref = np.array([max(floor[c], spec_deg if d.fit_names[c] in ("ra_deg", "dec_deg", "pitch_deg") else 0.0)
                    for c in range(C)])
    ratio = {n: math.nan for n in d.fit_names}
    if keep:
        arcs, _, _, _ = d.make_arcs([plans[k] for k in keep], [runs[k] for k in keep], d.fit_idx, [], struct=False)
        ser = general_residuals(arcs, beta=np.zeros(0))
        for c in range(C):
            x = np.concatenate([s_[c] for s_ in ser]) * d.scale[d.fit_idx[c]]
            x = x[np.isfinite(x)]
            if x.size:
                ratio[d.fit_names[c]] = float(np.sqrt(np.mean(x * x)) / max(ref[c], 1e-300))
    return {"arcs_used": len(keep), "arcs": len(plans), "rms_over_reference": ratio,
            "reference": {d.fit_names[c]: float(ref[c]) for c in range(C)}}


def _closed(rb: float, ra: float, floor: float) -> float:
    """Share of the gap above the noise floor that the correction closes: (b^2 - a^2) / (b^2 - floor^2)."""
    den = rb * rb - floor * floor
    if den <= GAP_ABOVE_FLOOR * floor * floor:
        return float("nan")        # no gap above the noise floor: nothing to close
    return float((rb * rb - ra * ra) / den)


def stationary_sd(m: stats.ArModel) -> float:
    """Standard deviation of the stationary AR process from its innovation variance (via the MA(inf) weights)."""
    p = m.order
    if p == 0:
        return math.sqrt(m.innovation_var)
    psi = np.zeros(2000)
    psi[0] = 1.0
    for j in range(1, psi.size):
        psi[j] = sum(m.phi[k] * psi[j - 1 - k] for k in range(min(p, j)))
    return math.sqrt(m.innovation_var * float(np.sum(psi ** 2)))


def traces(d: Diagnoser, theta: Theta) -> dict[str, np.ndarray]:
    """Flight, nominal and corrected channels on the held-out (else training) arcs, for the figures."""
    plans = d.holdout or d.train
    nom = d.run_all(plans, Theta(), [], "trace nominal")
    cor = d.run_all(plans, theta, [], "trace corrected")
    t, fl, a, b = [], [], [], []
    for p, rn, rc in zip(plans, nom, cor):
        fa = d.flight_arc(p)
        n = rn.nominal.shape[0]
        t.append(fa["t_s"][:n])
        fl.append(np.stack([fa[c][:n] for c in CHANNELS], axis=1))
        a.append(rn.nominal)
        b.append(rc.nominal)
    return {"t_s": np.concatenate(t), "flight": np.concatenate(fl), "nominal": np.concatenate(a),
            "corrected": np.concatenate(b), "channels": np.array(CHANNELS)}
