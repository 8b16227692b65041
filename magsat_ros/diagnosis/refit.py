"""The nonlinear refit of selected effects and what is read off at its solution: the regression re-linearized
at the refitted point, a fitted effect's report entry (value, standard error, 90% interval, prior), and the test
that keeps a second effect only if the joint refit confirms it."""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from . import stats
from .attribution import Settings
from .linear import build_system, fit_noise_models, general_residuals
from .model import ArcRun, Diagnoser, Theta, _limits, _whitened_vector
from .selection import candidate_bounds

__all__ = ["nonlinear_refit", "key_bounds", "system_at", "subsystem", "current_values", "value_list",
           "interval_sigma", "noise_bootstrap", "fit_entry", "oracle_theta", "confirm_second"]


def key_bounds(d: Diagnoser, names: Sequence[str], nl_sel: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """Bounds per key for a refit: those the nonlinear selection ended with (the prior, or widened), else the
    widened prior (a second effect: credible range only)."""
    out: dict[str, tuple[float, float]] = {}
    for n in names:
        e = d.library[n]
        if e.kind != "parameter":
            continue
        lo, hi = nl_sel.get("_bounds", {}).get(n) or candidate_bounds(d, n, d.cfg.selection.prior_widen)
        out.update({k.key: (float(a), float(b)) for k, a, b in zip(e.keys, lo, hi)})
    return out


def nonlinear_refit(d: Diagnoser, theta: Theta, selected: Sequence[str], ar: Sequence[stats.ArModel],
                    bounds: Mapping[str, tuple[float, float]] | None = None
                    ) -> tuple[Theta, dict[str, Any], list[ArcRun]]:
    """scipy least_squares on the selected parameter effects; model-form amplitudes stay linear.

    Each residual evaluation simulates every training arc once, with the Jacobian's finite-difference members in
    the same batch (cached for the ``jac`` call at the same point).
    """
    keys: list[str] = []
    for n in selected:
        e = d.library[n]
        if e.kind == "parameter":
            keys += [k.key for k in e.keys]
    mf = [n for n in selected if d.library[n].kind == "model_form"]
    if not keys:
        runs = d.run_all(d.train, theta, mf, "at the fit")
        arcs, _, _, _ = d.make_arcs(d.train, runs, d.fit_idx, [], struct=False)
        r, _ = _whitened_vector(arcs, ar)
        return theta, {"method": "linear (model-form amplitude)", "nfev": 0, "cost_end": float(0.5 * r @ r),
                       "n_residuals": int(r.size)}, runs
    bounds = bounds or {}
    lo = np.array([bounds.get(k, _limits(k))[0] for k in keys])
    hi = np.array([bounds.get(k, _limits(k))[1] for k in keys])
    x0 = np.clip(np.array([theta.values.get(k, 0.0) for k in keys]), lo, hi)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray, list[ArcRun]]] = {}

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[ArcRun]]:
        key = np.asarray(x, dtype=float).tobytes()
        if key in cache:
            return cache[key]
        t = theta.copy()
        for k, v in zip(keys, x):
            t.values[k] = float(v)
        runs = d.run_all(d.train, t, keys + mf, "refit")
        arcs, _, _, _ = d.make_arcs(d.train, runs, d.fit_idx, keys, struct=False)
        r, Ss = _whitened_vector(arcs, ar)
        J = -np.concatenate(Ss, axis=0)
        cache[key] = (r, J, runs)
        return r, J, runs

    res = least_squares(lambda x: evaluate(x)[0], x0, jac=lambda x: evaluate(x)[1], bounds=(lo, hi),
                        method="trf", x_scale="jac", max_nfev=d.cfg.refit_max_nfev)
    out = theta.copy()
    for k, v in zip(keys, res.x):
        out.values[k] = float(v)
    runs_at = evaluate(res.x)[2]
    return out, {"method": "scipy.optimize.least_squares (trf), batched finite-difference Jacobian",
                 "nfev": int(res.nfev), "cost_start": float(0.5 * np.sum(evaluate(x0)[0] ** 2)),
                 "cost_end": float(res.cost), "x": {k: float(v) for k, v in zip(keys, res.x)},
                 "n_residuals": int(res.fun.size), "status": int(res.status)}, runs_at


def system_at(d: "Diagnoser", runs_fit: Sequence["ArcRun"], runs0: Sequence["ArcRun"], pids: Sequence[str]
               ) -> tuple[Any, list[stats.ArModel]]:
    """The regression at the refitted point: its nominal and nuisance, the refitted parameters' own signatures, the
    other effects' signatures from the nominal pass; noise models refitted on its general residual."""
    merged = [ArcRun(rf.nominal, rf.nuisance, {**r0.columns, **rf.columns}) for rf, r0 in zip(runs_fit, runs0)]
    arcs, labels, _, _ = d.make_arcs(d.train, merged, d.fit_idx, pids, struct=True)
    ar = fit_noise_models(general_residuals(arcs))
    return build_system(arcs, ar, labels), ar


def subsystem(sysA: Any, idx: Sequence[int]) -> Any:
    from .linear import ArcSystem
    idx = list(idx)
    return ArcSystem(sysA.G[:, idx][:, :, idx], sysA.h[:, idx], sysA.rr, sysA.rows, sysA.nuis_rank,
                     [sysA.labels[i] for i in idx])


def current_values(d: Diagnoser, theta: Theta) -> dict[str, np.ndarray]:
    out = {}
    for n, e in d.library.items():
        if e.kind == "parameter":
            out[n] = np.array([theta.values.get(k.key, k.nominal) for k in e.keys])
        else:
            out[n] = np.array([1.0 if n in theta.switches else 0.0])
    return out


def value_list(d: Diagnoser, name: str, beta: np.ndarray) -> list[float]:
    e = d.library[name]
    if e.kind == "parameter":
        return [k.nominal + float(b) for k, b in zip(e.keys, beta)]
    return [float(beta[0])]


def interval_sigma(fit: Any, system: Any, idx: Sequence[int], d: Diagnoser) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors for the reported intervals and their degrees of freedom, per parameter: the largest of the
    whitened model-based, the cluster-robust sandwich and the delete-one-arc jackknife (``linear.jackknife_cov``)
    ones; dof K - 1 (K training arcs) where an arc-clustered one is the largest (its small-sample t reference),
    the whitened fit's residual dof where the model-based one is."""
    from .linear import jackknife_cov
    cm, cc = np.diag(fit.cov_model), np.diag(fit.cov_cluster)
    cj = np.diag(jackknife_cov(system, idx))
    cj = np.where(np.isfinite(cj), cj, 0.0)
    clus = np.maximum(cc, cj)
    sig = np.sqrt(np.maximum(cm, clus))
    df = np.where(clus > cm, max(len(d.train) - 1, 1), max(int(fit.dof), 1)).astype(float)
    return sig, df


def noise_bootstrap(d: Diagnoser, theta: Theta, names: Sequence[str], ar: Sequence[stats.ArModel]
                    ) -> dict[str, dict[str, np.ndarray]]:
    """The fit's bias and spread from the flight's noise, by a parametric bootstrap of the whole estimator.

    The arcs are expected-value runs (noise off) restarted from states estimated on noisy telemetry, but the
    flight's noise also acts through the closed loop: the flight logic steers on noisy sensors, and its
    quantized, thresholded decisions do not average out. At the fitted point ``theta``, ``noise_replicates``
    flights of the training span are made as the flight was (``Diagnoser.replicates``); each is fitted like the
    flight: its arcs restarted from its own estimated states, the expected-value runs at ``theta`` from there, one
    Gauss-Newton step with the signatures and nuisance at ``theta`` and the flight fit's noise models ``ar``. The
    replicates' mean estimate is the estimator's bias at ``theta`` (bootstrap bias, Efron & Tibshirani 1993,
    ch. 10), their standard deviation its spread. Returns, per parameter effect of ``names``: bias, sd (per
    component) and n; {} when off or when none of ``names`` is a parameter effect.
    """
    n_rep = int(d.cfg.selection.noise_replicates)
    par = [n for n in names if d.library[n].kind == "parameter"]
    if n_rep < 2 or not par:
        return {}
    pids = [k.key for n in par for k in d.library[n].keys]
    runs = d.run_all(d.train, theta, pids, "interval: signatures at the fit")
    reps = d.replicates(theta, n_rep)
    nominal = [d.run_nominal([r[0][k] for r in reps], theta) for k in range(len(d.train))]
    B = np.asarray([replicate_fit(d, runs, [nominal[k][b] for k in range(len(d.train))], pids, ar, data).beta
                    for b, (_, data) in enumerate(reps)])
    out, pos = {}, 0
    for n in par:
        k = d.library[n].n_params
        out[n] = {"bias": B[:, pos:pos + k].mean(axis=0), "sd": B[:, pos:pos + k].std(axis=0, ddof=1),
                  "n": np.array([n_rep])}
        pos += k
    return out


def replicate_fit(d: Diagnoser, sig: Sequence[ArcRun], nominal: Sequence[np.ndarray], pids: Sequence[str],
                  ar: Sequence[stats.ArModel], data: Sequence[np.ndarray] | None) -> Any:
    """One Gauss-Newton step in ``pids`` on the training arcs (nuisance per arc, noise models ``ar``): the
    signatures and nuisance of ``sig`` (runs at the fit from the flight's starts), the expected-value runs
    ``nominal`` (per arc, from the data's own starts) and ``data`` (per arc, binned; None: the flight's).
    Returns the regression's ``SubFit``."""
    runs = [ArcRun(nominal[k], r.nuisance, r.columns) for k, r in enumerate(sig)]
    arcs, labels, _, _ = d.make_arcs(d.train, runs, d.fit_idx, list(pids), struct=False, data=data)
    return build_system(arcs, ar, labels).fit(list(range(len(pids))))


def fit_entry(d: Diagnoser, name: str, theta: Theta, sigma: np.ndarray | None,
               df: np.ndarray | None = None, boot: Mapping[str, np.ndarray] | None = None,
               step: np.ndarray | None = None) -> dict[str, Any]:
    """A fitted effect's report entry. ``boot`` (``noise_bootstrap``'s entry for it): the value is the estimator
    the replicates were fitted with, ``theta`` plus the Gauss-Newton ``step`` of the regression at ``theta``,
    corrected for its bias, and the standard error is the larger of ``sigma`` and the replicates' spread (times
    sqrt(1 + 1/n) for the bias estimate's own error, with n - 1 degrees of freedom)."""
    from scipy import stats as sst
    e = d.library[name]
    cur = current_values(d, theta)[name]
    sig = [float(s) for s in (sigma if sigma is not None else np.full(e.n_params, np.nan))]
    dfs = [float(x) for x in (df if df is not None else np.full(e.n_params, np.inf))]
    extra: dict[str, Any] = {}
    if boot:
        nb = int(boot["n"][0])
        sd = np.asarray(boot["sd"], dtype=float) * math.sqrt(1.0 + 1.0 / nb)
        extra = {"value_at_optimum": [float(x) for x in cur], "noise_bias": [float(x) for x in boot["bias"]],
                 "noise_sigma": [float(x) for x in sd], "noise_replicates": nb}
        cur = cur + (0.0 if step is None else np.asarray(step, dtype=float)) - np.asarray(boot["bias"], dtype=float)
        wider = [bool(np.isfinite(b) and not (b <= s)) for b, s in zip(sd, sig)]
        sig = [float(b) if w else s for b, s, w in zip(sd, sig, wider)]
        dfs = [float(nb - 1) if w else f for f, w in zip(dfs, wider)]
    zs = [float(sst.t.ppf(0.95, f)) if math.isfinite(f) else 1.6448536269514722 for f in dfs]  # two-sided 90%
    entry: dict[str, Any] = {"params": e.param_names, "value": [float(x) for x in cur], "sigma": sig,
                             "sigma_dof": dfs,
                             "ci90": [[float(c - z * s), float(c + z * s)] for c, s, z in zip(cur, sig, zs)],
                             "prior": [list(p) for p in e.priors], "title": e.title, **extra}
    if e.report == "lambda_at_perigee":
        from ..core.atmosphere import rotation_lambda
        h_p = float(d.model["orbit_perigee_altitude_km"])
        s = float(cur[0])
        lam1 = float(np.asarray(rotation_lambda(np.array([h_p]), d.model, 1.0))[0])
        entry["lambda_at_perigee"] = float(np.asarray(rotation_lambda(np.array([h_p]), d.model, s))[0])
        entry["lambda_at_perigee_sigma"] = abs(lam1 - 1.0) * sig[0]
        entry["perigee_altitude_km"] = h_p
    return entry


def oracle_theta(d: Diagnoser, truth: Mapping[str, Any]) -> Theta:
    t = Theta()
    for n, e in d.library.items():
        if e.kind == "parameter":
            for k in e.keys:
                if k.key in truth:
                    t.values[k.key] = float(truth[k.key])
        elif all(truth.get(k) == v for k, v in e.switch.items()):
            t.switches.add(n)
    return t


def confirm_second(d: "Diagnoser", sel2: Sequence[str], theta2: Theta, refit2: Mapping[str, Any],
                    runs_one: Sequence["ArcRun"], ar_one: Sequence[stats.ArModel], sys2: Any,
                    eff_idx: Mapping[str, list[int]], all_eff: Sequence[int], st: Settings) -> dict[str, Any]:
    """Is the second effect real at the nonlinear optimum? (both must hold, else the single effect stands)

    * likelihood ratio: the joint nonlinear refit must lower the whitened cost below the single-effect optimum's,
      LR = 2 (cost_single - cost_pair) in the same noise metric (the AR models the pair refit used), by more than
      the chi2(k2) quantile at 1 - alpha (k2 = the second effect's parameter count);
    * size: the second effect's fitted value (against its nominal) must differ from zero by more than its own
      standard error allows: max_i |v_i| / sigma_i above the two-sided normal quantile at alpha / k2 (Bonferroni
      over its components), sigma from the joint fit at the optimum (the larger of whitened and cluster-robust).
    The linearized partial test that proposed it uses the other effects' signatures from the nominal pass; these
    two checks use the refitted model itself.
    """
    from scipy import stats as sst
    name = sel2[1]
    k2 = len(eff_idx[name])
    arcs1, _, _, _ = d.make_arcs(d.train, runs_one, d.fit_idx, [], struct=False)
    r1, _ = _whitened_vector(arcs1, ar_one)
    cost1 = float(0.5 * r1 @ r1)
    cost2 = float(refit2.get("cost_end", math.inf))
    lr = 2.0 * (cost1 - cost2)
    lr_crit = float(sst.chi2.ppf(1.0 - st.alpha, k2))
    idx = [i for n in sel2 for i in eff_idx[n]]
    joint = subsystem(sys2, all_eff).fit(idx)
    sig = np.asarray(joint.sigma[len(eff_idx[sel2[0]]):], dtype=float)
    e = d.library[name]
    cur = current_values(d, theta2)[name]
    nominal = np.array([k.nominal for k in e.keys]) if e.kind == "parameter" else np.zeros(1)
    z = np.abs(cur - nominal) / np.maximum(sig, 1e-300)
    z_crit = float(sst.norm.ppf(1.0 - st.alpha / (2.0 * k2)))
    lo, hi = (np.array(x) for x in zip(*[b for k, b in key_bounds(d, [name], {}).items()])) \
        if e.kind == "parameter" else (np.array([-np.inf]), np.array([np.inf]))
    w = np.array([b - a for a, b in e.priors])
    on_edge = bool(np.any(np.abs(cur - lo) < 1e-3 * w) or np.any(np.abs(cur - hi) < 1e-3 * w))
    kept = bool(lr > lr_crit and float(np.max(z)) > z_crit and not on_edge)
    return {"effect": name, "cost_single": cost1, "cost_pair": cost2, "lr": lr, "lr_crit": lr_crit,
            "z_max": float(np.max(z)), "z_crit": z_crit, "on_widened_bound": on_edge, "kept": kept}
