"""``diagnose``: where the sim-to-real gap lies, which library effect causes it, how far it shrinks.

Steps (issue "Diagnose the sim-to-real gap", section 3):

1. Flight channels (``channels``) on a bin grid; the span split into training and held-out days.
2. Baseline: the nominal model restarted per arc from the flight's own state (``baseline``), every variant of one
   arc in one batched simulator call: nominal, nuisance (initial attitude) and one member per effect parameter.
3. Where: per channel, the residual's structure by band (secular, 1/rev, 2/rev, multi-day) and by orbital phase
   (argument of latitude, true anomaly), each tested against AR-prewhitened noise and with arcs as clusters.
4. Which: effects ranked by explained residual (``attribution``, the linear screening); its leading candidates
   refitted alone nonlinearly and compared by penalized likelihood, priors widened for a fit on its bound
   (``selection``, ``priors``: the verdict comes from this comparison); the chosen effect refitted with
   ``scipy.optimize.least_squares`` (each residual evaluation one batched pass over the arcs), uncertainties from
   the whitened / cluster-robust covariance at the solution.
5. How far it shrinks: held-out arcs simulated nominal vs corrected; RMS per channel with arc-bootstrap intervals
   and the share of the gap closed relative to the noise floor.
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from ..core.params import Params
from . import stats
from .attribution import Attribution, Settings, canonical_correlation, select_effects, structure_tests, verdict
from .baseline import (ArcPlan)
from .channels import (CHANNELS)
from .effects import Effect
from .flightdata import FlightData
from .priors import beyond_prior_verdict
from .model import (CH, GAP_ABOVE_FLOOR, ArcRun, Diagnoser, DiagnosisConfig, Theta,
                    _limits, _theta_after, _whitened_vector, flight_binned)
from .selection import candidate_bounds, nonlinear_selection
from .linear import (BANDS, N_PHASE_BINS, build_system, fit_noise_models, general_residuals)

__all__ = ["DiagnosisConfig", "Theta", "diagnose", "flight_binned"]


def diagnose(flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: DiagnosisConfig,
             simulate: Callable[..., Any] | None = None, progress: Callable[[str], None] | None = None,
             oracle: Mapping[str, Any] | None = None, keep_traces: bool = False) -> dict[str, Any]:
    """Run the whole diagnosis; returns the report dict (see docs/DIAGNOSIS.md for its fields)."""
    t_wall = time.perf_counter()
    d = Diagnoser(flight, model, library, cfg, simulate, progress)
    st = cfg.settings
    pids = [p for _, p in d.param_ids()]
    theta0 = Theta()
    # ---- pass 0: nominal, every signature, on the training arcs
    runs0 = d.run_all(d.train, theta0, pids, "signatures")
    arcs0, labels0, groups0, sgroups0 = d.make_arcs(d.train, runs0, d.fit_idx, pids, struct=True)
    n_eff_cols = len(pids)
    ar = fit_noise_models(general_residuals(arcs0))
    sys0 = build_system(arcs0, ar, labels0)
    eff_idx = {n: g for n, g in groups0.items()}
    struct_idx = sgroups0
    all_struct = [i for g in struct_idx.values() for i in g]
    all_eff = list(range(n_eff_cols))
    ss_struct_nom = sys0.fit(all_eff + all_struct).ss_explained - len(all_eff + all_struct)
    ss_struct_only_nom = sys0.fit(all_struct).ss_explained - len(all_struct)
    # "where" before any fit
    where_before = where_report(d, d.train, runs0)
    # which
    sys0e = _subsystem(sys0, all_eff)
    att0 = select_effects(sys0e, {n: list(range(len(g))) if False else g for n, g in eff_idx.items()}, d.library,
                          {}, st)
    theta = theta0.copy()
    refit: dict[str, Any] = {}
    # no effect unless the nonlinear comparison selects one (the screening's own pick is only its ranking)
    att = Attribution(att0.ranking, [], {}, {}, {}, [], att0.collinearity)
    sysF = sys0
    runsF = runs0
    arF = ar
    second_test: dict[str, Any] = {}
    sigma_df: dict[str, np.ndarray] = {}
    nl_sel: dict[str, Any] = {}
    if any(r.p_holm < st.alpha for r in att0.ranking):
        # the screening's leading candidates refitted alone, nonlinearly; the verdict comes from this comparison
        nl_sel = nonlinear_selection(d, att0.ranking, ar, st, cfg.selection, runs0)
    if nl_sel.get("best"):
        sel = [nl_sel["best"]]
        theta = nl_sel["_thetas"][sel[0]].copy()
        theta, refit, runs_fit = nonlinear_refit(d, theta, sel, ar, bounds=_key_bounds(d, sel, nl_sel))
        sysF, arF = _system_at(d, runs_fit, runs0, pids)
        # a second effect: tested on the residual at the refitted point, given the first (signatures of the others
        # from the nominal pass: first order in the fitted parameters)
        if st.max_effects > 1:
            attF = select_effects(_subsystem(sysF, all_eff), eff_idx, d.library, _current(d, theta),
                                  Settings(**{**st.__dict__, "max_effects": 1}), base=[i for n in sel for i in eff_idx[n]])
            extra = [n for n in attF.selected if n not in sel]
            if extra:
                share2 = next((r.share for r in attF.ranking if r.name == extra[0]), 0.0)
                if share2 < st.min_second_share:
                    extra = []     # significant but negligible: what the first effect's refit leaves is noise-like
            if extra:
                one = (theta, refit, runs_fit, sysF, arF)
                sel2 = sel + extra[:1]
                theta2 = _theta_after(d, theta, extra[:1], attF.beta)
                theta2, refit2, runs2 = nonlinear_refit(d, theta2, sel2, arF, bounds=_key_bounds(d, sel2, nl_sel))
                sysF2, arF2 = _system_at(d, runs2, runs0, pids)
                second_test = _confirm_second(d, sel2, theta2, refit2, runs_fit, arF, sysF2, eff_idx, all_eff, st)
                if second_test["kept"]:
                    sel, theta, refit, runs_fit, sysF, arF = sel2, theta2, refit2, runs2, sysF2, arF2
                else:
                    theta, refit, runs_fit, sysF, arF = one
        sysFe = _subsystem(sysF, all_eff)
        rivals = [nl_sel["rival"]] if nl_sel.get("rival") and len(sel) == 1 else []
        att = Attribution(att0.ranking, sel, {}, {}, {}, rivals, att0.collinearity)
        if len(sel) == 2:
            # two effects whose signatures are (nearly) collinear on these data: their split is not determined
            rho = canonical_correlation(sysFe, eff_idx[sel[0]], eff_idx[sel[1]])
            att.collinearity[sel[1]] = rho
            if rho > st.pair_collinearity:
                att.ambiguous_with = [sel[1]] + [n for n in att.ambiguous_with if n != sel[1]]
        idx = [i for n in sel for i in eff_idx[n]]
        joint = sysFe.fit(idx)
        pos = 0
        for n in sel:
            k = len(eff_idx[n])
            att.beta[n] = joint.beta[pos:pos + k]
            sig_j, df_j = _interval_sigma(joint, sysFe, idx, d)
            att.sigma[n] = sig_j[pos:pos + k]
            sigma_df[n] = df_j[pos:pos + k]
            others = [i for m in sel if m != n for i in eff_idx[m]]
            att.p_selected[n] = sysFe.fit(eff_idx[n], others).p_value if len(sel) > 1 else \
                next(r.p_holm for r in att0.ranking if r.name == n)
            pos += k
    base_cols = [i for n in att.selected for i in eff_idx[n]]
    remaining = structure_tests(sysF, struct_idx, base_cols, st.alpha)
    ss_struct_left = sysF.fit(all_struct, base_cols).ss_explained - len(all_struct)
    denom = max(ss_struct_nom, ss_struct_only_nom, 1e-9)
    library_share = float(np.clip(1.0 - max(ss_struct_left, 0.0) / denom, 0.0, 1.0)) if att.selected else 0.0
    v = verdict(att, remaining, library_share, d.library, st)
    alternatives: dict[str, Any] = {}
    if v["kind"] == "ambiguous":
        # each hypothesis alone, refitted from the nominal: the data fit either; the report gives both
        for n in v["effects"]:
            if n in nl_sel.get("_thetas", {}):
                t_alone = nl_sel["_thetas"][n].copy()
            else:
                r0 = next(r for r in att0.ranking if r.name == n)
                t_alone = _theta_after(d, theta0, [n], {n: r0.beta})
            t_alone, rf, runs_alone = nonlinear_refit(d, t_alone, [n], ar, bounds=_key_bounds(d, [n], nl_sel))
            sys_a, _ = _system_at(d, runs_alone, runs0, pids)
            sys_ae = _subsystem(sys_a, all_eff)
            f_a = sys_ae.fit(eff_idx[n])
            sig_a, df_a = _interval_sigma(f_a, sys_ae, eff_idx[n], d)
            alternatives[n] = {**_fit_entry(d, n, t_alone, sig_a, df_a), "refit": rf, "_theta": t_alone}
        # the better hypothesis first: the lower cost after its own nonlinear refit
        order = sorted(v["effects"], key=lambda n: alternatives[n]["refit"].get("cost_end", math.inf))
        v["effects"] = order
        v["verdict"] = f"ambiguous between {order[0]} and {order[1]}"
        theta = alternatives[order[0]].pop("_theta")
        alternatives[order[1]].pop("_theta")
        alternatives = {n: alternatives[n] for n in order}
        att.selected = [order[0]]
    # ---- how far it shrinks (held-out)
    shrink = holdout_shrinkage(d, theta, arF) if d.holdout else None
    floor_t = np.array([_stationary_sd(m) * d.scale[d.fit_idx[c]] for c, m in enumerate(arF)])
    misfit_train = _misfit(d, d.train, d.run_all(d.train, theta, [], "training corrected"), floor_t) \
        if v.get("kind") in ("single", "pair", "ambiguous") else None
    v = _lack_of_fit_check(v, misfit_train, st)
    v = beyond_prior_verdict(v, alternatives or {n: _fit_entry(d, n, theta, None) for n in att.selected}, d.library)
    oracle_shrink = None
    if oracle is not None and d.holdout:
        oracle_shrink = holdout_shrinkage(d, _oracle_theta(d, oracle), arF)
    report = {
        "flight": {"source": flight.source, "epoch_utc": d.model["epoch_utc"], "span_days": flight.t_end_s / 86400,
                   "train_days": d.t_train_s / 86400, "holdout_days": (d.t_hold_end_s - d.t_train_s) / 86400,
                   "arcs_train": len(d.train), "arcs_holdout": len(d.holdout),
                   "arcs_available": list(d.arcs_available), "arc_orbits": cfg.arc_orbits,
                   "bin_s": cfg.bin_s, "orbit_period_min": d.period_s / 60},
        "noise": {"ar_order": {d.fit_names[i]: m.order for i, m in enumerate(ar)},
                  "scale": {c: float(d.scale[CH[c]]) for c in CHANNELS}},
        "where": where_before,
        "which": {
            "ranking": [{"effect": r.name, "explained_share": r.share, "p": r.p_value, "p_holm": r.p_holm,
                         "linear_value": _value_list(d, r.name, r.beta), "linear_sigma": list(map(float, r.sigma))}
                        for r in att0.ranking],
            "selected": list(att.selected),
            "fit": alternatives or {n: _fit_entry(d, n, theta, att.sigma.get(n), sigma_df.get(n)) for n in att.selected},
            "refit": refit,
            "collinearity_with_best": att.collinearity,
            "second_effect_test": second_test,
            "nonlinear_selection": {k: v_ for k, v_ in nl_sel.items() if not k.startswith("_")},
            "misfit_training": misfit_train,
            "library_share": library_share,
            "remaining_structure": [x for x in remaining if x["significant"]][:8],
        },
        "verdict": v,
        "shrinkage": shrink,
        "oracle_shrinkage": oracle_shrink,
        "cost": {"wall_s": time.perf_counter() - t_wall, "simulator_calls": d.sims, "member_steps": d.member_steps},
    }
    if keep_traces:
        report["_traces"] = traces(d, theta)
        if shrink is not None:
            report["_traces"]["series"] = shrink["_series"]
    for sh in (shrink, oracle_shrink):
        if sh is not None:
            sh.pop("_series", None)
    return report


def _lack_of_fit_check(v: dict[str, Any], mf: Mapping[str, Any] | None, st: Settings) -> dict[str, Any]:
    """A library explanation must fit its own data: in every fit channel the corrected model's RMS residual on the
    training arcs (``_misfit``: after the per-arc nuisance fit, arcs with the flight's coil decisions) must not
    exceed ``misfit_max`` times the channel's reference level (noise floor). A "significant but small" leftover
    (the share rule) is allowed; a leftover several times the noise is not: effects that fit the structure only
    by combining signatures resembling an unmodelled one (e.g. a constant com_offset for a turning boom bend)
    leave it, and the verdict becomes "not explained by the library"."""
    if mf is None or v.get("kind") not in ("single", "pair", "ambiguous"):
        return v
    ratio = {c: r for c, r in (mf.get("rms_over_reference") or {}).items() if math.isfinite(r)}
    bad = {c: r for c, r in ratio.items() if r > st.misfit_max}
    if not bad:
        return v
    fx = list(v.get("effects", []))
    where = [f"{c} ({r:.1f} x noise)" for c, r in sorted(bad.items(), key=lambda kv: -kv[1])]
    return {"verdict": "not explained by the library", "kind": "not_explained", "where": where,
            "detail": f"the fitted {' and '.join(fx)} leave{'s' if len(fx) == 1 else ''} a residual above "
                      f"{st.misfit_max:g} x the noise floor in {', '.join(bad)} ({mf['arcs_used']} of "
                      f"{mf['arcs']} training arcs with the flight's coil decisions)",
            "partial_fit": fx, "rejected_verdict": v["verdict"]}


def _confirm_second(d: "Diagnoser", sel2: Sequence[str], theta2: Theta, refit2: Mapping[str, Any],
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
    joint = _subsystem(sys2, all_eff).fit(idx)
    sig = np.asarray(joint.sigma[len(eff_idx[sel2[0]]):], dtype=float)
    e = d.library[name]
    cur = _current(d, theta2)[name]
    nominal = np.array([k.nominal for k in e.keys]) if e.kind == "parameter" else np.zeros(1)
    z = np.abs(cur - nominal) / np.maximum(sig, 1e-300)
    z_crit = float(sst.norm.ppf(1.0 - st.alpha / (2.0 * k2)))
    lo, hi = (np.array(x) for x in zip(*[b for k, b in _key_bounds(d, [name], {}).items()])) \
        if e.kind == "parameter" else (np.array([-np.inf]), np.array([np.inf]))
    w = np.array([b - a for a, b in e.priors])
    on_edge = bool(np.any(np.abs(cur - lo) < 1e-3 * w) or np.any(np.abs(cur - hi) < 1e-3 * w))
    kept = bool(lr > lr_crit and float(np.max(z)) > z_crit and not on_edge)
    return {"effect": name, "cost_single": cost1, "cost_pair": cost2, "lr": lr, "lr_crit": lr_crit,
            "z_max": float(np.max(z)), "z_crit": z_crit, "on_widened_bound": on_edge, "kept": kept}


def _system_at(d: "Diagnoser", runs_fit: Sequence["ArcRun"], runs0: Sequence["ArcRun"], pids: Sequence[str]
               ) -> tuple[Any, list[stats.ArModel]]:
    """The regression at the refitted point: its nominal and nuisance, the refitted parameters' own signatures, the
    other effects' signatures from the nominal pass; noise models refitted on its general residual."""
    merged = [ArcRun(rf.nominal, rf.nuisance, {**r0.columns, **rf.columns}) for rf, r0 in zip(runs_fit, runs0)]
    arcs, labels, _, _ = d.make_arcs(d.train, merged, d.fit_idx, pids, struct=True)
    ar = fit_noise_models(general_residuals(arcs))
    return build_system(arcs, ar, labels), ar


def _subsystem(sysA: Any, idx: Sequence[int]) -> Any:
    from .linear import ArcSystem
    idx = list(idx)
    return ArcSystem(sysA.G[:, idx][:, :, idx], sysA.h[:, idx], sysA.rr, sysA.rows, sysA.nuis_rank,
                     [sysA.labels[i] for i in idx])


def _current(d: Diagnoser, theta: Theta) -> dict[str, np.ndarray]:
    out = {}
    for n, e in d.library.items():
        if e.kind == "parameter":
            out[n] = np.array([theta.values.get(k.key, k.nominal) for k in e.keys])
        else:
            out[n] = np.array([1.0 if n in theta.switches else 0.0])
    return out


def _value_list(d: Diagnoser, name: str, beta: np.ndarray) -> list[float]:
    e = d.library[name]
    if e.kind == "parameter":
        return [k.nominal + float(b) for k, b in zip(e.keys, beta)]
    return [float(beta[0])]


def _interval_sigma(fit: Any, system: Any, idx: Sequence[int], d: Diagnoser) -> tuple[np.ndarray, np.ndarray]:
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


def _fit_entry(d: Diagnoser, name: str, theta: Theta, sigma: np.ndarray | None,
               df: np.ndarray | None = None) -> dict[str, Any]:
    from scipy import stats as sst
    e = d.library[name]
    cur = _current(d, theta)[name]
    sig = [float(s) for s in (sigma if sigma is not None else np.full(e.n_params, np.nan))]
    dfs = [float(x) for x in (df if df is not None else np.full(e.n_params, np.inf))]
    zs = [float(sst.t.ppf(0.95, f)) if math.isfinite(f) else 1.6448536269514722 for f in dfs]  # two-sided 90%
    entry: dict[str, Any] = {"params": e.param_names, "value": [float(x) for x in cur], "sigma": sig,
                             "sigma_dof": dfs,
                             "ci90": [[float(c - z * s), float(c + z * s)] for c, s, z in zip(cur, sig, zs)],
                             "prior": [list(p) for p in e.priors], "title": e.title}
    if e.report == "lambda_at_perigee":
        from ..core.atmosphere import rotation_lambda
        h_p = float(d.model["orbit_perigee_altitude_km"])
        s = float(cur[0])
        lam1 = float(np.asarray(rotation_lambda(np.array([h_p]), d.model, 1.0))[0])
        entry["lambda_at_perigee"] = float(np.asarray(rotation_lambda(np.array([h_p]), d.model, s))[0])
        entry["lambda_at_perigee_sigma"] = abs(lam1 - 1.0) * sig[0]
        entry["perigee_altitude_km"] = h_p
    return entry


def _earth_rev_day(p: Params) -> float:
    return float(p["earth_rate_rad_s"]) * 86400.0 / (2.0 * math.pi)


def _oracle_theta(d: Diagnoser, truth: Mapping[str, Any]) -> Theta:
    t = Theta()
    for n, e in d.library.items():
        if e.kind == "parameter":
            for k in e.keys:
                if k.key in truth:
                    t.values[k.key] = float(truth[k.key])
        elif all(truth.get(k) == v for k, v in e.switch.items()):
            t.switches.add(n)
    return t


# ---------------------------------------------------------------------------------------------- nonlinear refit
def _key_bounds(d: Diagnoser, names: Sequence[str], nl_sel: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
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
        return theta, {"method": "linear (model-form amplitude)", "nfev": 0, "cost_end": float(0.5 * r @ r)}, runs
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
                 "status": int(res.status)}, runs_at


# ---------------------------------------------------------------------------------------------- where
def where_report(d: Diagnoser, plans: Sequence[ArcPlan], runs: Sequence[ArcRun]) -> dict[str, Any]:
    """Per channel: RMS, structure test, band tests, phase-bin means (argument of latitude, true anomaly)."""
    alpha = d.cfg.settings.alpha
    chans: dict[str, Any] = {}
    pvals: list[float] = []
    for c, name in enumerate(CHANNELS):
        if not np.any(np.isfinite(d.fb[name])):
            continue          # a channel these data do not hold (sensor channels without sensor telemetry)
        arcs, labels, _, sg = d.make_arcs(plans, runs, [c], [], struct=True)
        try:
            ar = fit_noise_models(general_residuals(arcs))
            sysc = build_system(arcs, ar, labels)
        except (np.linalg.LinAlgError, ValueError):
            continue
        allc = [i for g in sg.values() for i in g]
        tot = sysc.fit(allc)
        bands = {}
        for b in BANDS:
            g = sg.get(f"{name} {b}", [])
            others = [i for i in allc if i not in g and i not in sg.get(f"{name} phase-u", [])
                      and i not in sg.get(f"{name} phase-f", [])]
            f = sysc.fit(g, others)
            bands[b] = {"p": f.p_value, "share": f.ss_explained / max(sysc.ss_total, 1e-300)}
        # phase bins: cluster-robust means of the nuisance-fitted residual (physical units)
        series = general_residuals(arcs, beta=np.zeros(len(labels)))
        e = np.concatenate([s[0] for s in series]) * d.scale[c]
        u = np.concatenate([a.u_rad for a in arcs])
        fa = np.concatenate([a.f_rad for a in arcs])
        arc_id = np.concatenate([np.full(a.t_s.size, k) for k, a in enumerate(arcs)])
        rms = float(np.sqrt(np.nanmean(e ** 2))) if np.any(np.isfinite(e)) else float("nan")
        phase = {"arg_latitude": _phase_means(e, u, arc_id), "true_anomaly": _phase_means(e, fa, arc_id)}
        chans[name] = {"rms": rms, "structure_p": tot.p_value, "structure_share": tot.ss_explained /
                       max(sysc.ss_total, 1e-300), "bands": bands, "phase": phase}
        pvals.append(tot.p_value)
    names = list(chans)
    ph = stats.holm(pvals)
    for n, p in zip(names, ph):
        chans[n]["structure_p_holm"] = float(p)
        chans[n]["significant"] = bool(p < alpha)
    # Holm over the band tests and over the phase bins of every channel together
    allb = [(n, b) for n in names for b in BANDS]
    pb = stats.holm([chans[n]["bands"][b]["p"] for n, b in allb])
    for (n, b), p in zip(allb, pb):
        chans[n]["bands"][b]["p_holm"] = float(p)
        chans[n]["bands"][b]["significant"] = bool(p < alpha)
    allp = [(n, k, i) for n in names for k in ("arg_latitude", "true_anomaly")
            for i in range(len(chans[n]["phase"][k]["mean"]))]
    pp = stats.holm([chans[n]["phase"][k]["p"][i] for n, k, i in allp])
    for n in names:
        for k in ("arg_latitude", "true_anomaly"):
            chans[n]["phase"][k]["p_holm"] = [1.0] * len(chans[n]["phase"][k]["mean"])
    for (n, k, i), p in zip(allp, pp):
        chans[n]["phase"][k]["p_holm"][i] = float(p)
    return {"channels": chans, "summary": _where_summary(chans, alpha)}


def _phase_means(e: np.ndarray, ang: np.ndarray, arc_id: np.ndarray) -> dict[str, Any]:
    """Bin means with cluster-robust (arc) standard errors, t test on K - 1 degrees of freedom."""
    from scipy import stats as sst
    nb = N_PHASE_BINS
    w = 2 * np.pi / nb
    b = np.floor(np.mod(ang + w / 2, 2 * np.pi) / w).astype(int) % nb
    ok = np.isfinite(e)
    means, ses, ps = [], [], []
    K = int(arc_id.max()) + 1 if arc_id.size else 0
    for j in range(nb):
        sel = ok & (b == j)
        n = int(sel.sum())
        if n < 3 or K < 3:
            means.append(float("nan")); ses.append(float("nan")); ps.append(1.0)
            continue
        m = float(e[sel].mean())
        s_k = np.bincount(arc_id[sel], weights=e[sel] - m, minlength=K)
        var = float(np.sum(s_k ** 2)) / n ** 2 * K / max(K - 1, 1)
        se = math.sqrt(max(var, 1e-300))
        k_used = int(np.count_nonzero(np.bincount(arc_id[sel], minlength=K)))
        p = float(2 * sst.t.sf(abs(m) / se, max(k_used - 1, 1)))
        means.append(m); ses.append(se); ps.append(p)
    centres = [float(np.degrees(j * w)) for j in range(nb)]
    return {"bin_centre_deg": centres, "mean": means, "se": ses, "p": ps}


def _where_summary(chans: Mapping[str, Any], alpha: float) -> list[str]:
    lines = []
    for n, c in chans.items():
        if not c.get("significant"):
            continue
        bands = [b for b, v in c["bands"].items() if v.get("significant")]
        parts = [f"{n}: structured residual (p_holm={c['structure_p_holm']:.1e}, RMS {c['rms']:.4g})"]
        if bands:
            parts.append("bands " + ", ".join(bands))
        for k, label in (("arg_latitude", "argument of latitude"), ("true_anomaly", "true anomaly")):
            ph = c["phase"][k]
            sig = [i for i, p in enumerate(ph["p_holm"]) if p < alpha]
            if sig:
                i = max(sig, key=lambda i: abs(ph["mean"][i]))
                parts.append(f"largest at {label} {ph['bin_centre_deg'][i]:.0f} deg ({_phase_name(k, ph['bin_centre_deg'][i])})")
        lines.append("; ".join(parts))
    return lines


def _phase_name(kind: str, deg: float) -> str:
    if kind == "arg_latitude":
        d = deg % 360
        if min(abs(d - 0), abs(d - 360)) <= 30:
            return "near the ascending node"
        if abs(d - 180) <= 30:
            return "near the descending node"
        if abs(d - 90) <= 30:
            return "near the northern pole crossing"
        if abs(d - 270) <= 30:
            return "near the southern pole crossing"
        return "between node and pole"
    d = deg % 360
    if min(d, 360 - d) <= 45:
        return "near perigee"
    if abs(d - 180) <= 45:
        return "near apogee"
    return "between perigee and apogee"


# ---------------------------------------------------------------------------------------------- held-out shrinkage
def holdout_shrinkage(d: Diagnoser, theta: Theta, ar: Sequence[stats.ArModel]) -> dict[str, Any]:
    """RMS per channel on the held-out arcs, nominal vs corrected, nuisance re-estimated per arc."""
    before = d.run_all(d.holdout, Theta(), [], "held-out nominal")
    after = d.run_all(d.holdout, theta, [], "held-out corrected")
    ab, _, _, _ = d.make_arcs(d.holdout, before, d.fit_idx, [], struct=False)
    aa, _, _, _ = d.make_arcs(d.holdout, after, d.fit_idx, [], struct=False)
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
    floor = np.array([_stationary_sd(m) * d.scale[d.fit_idx[c]] for c, m in enumerate(ar)])
    rng = np.random.default_rng(12345)
    idx = stats.block_bootstrap_indices(K, d.cfg.n_boot, rng)
    out: dict[str, Any] = {"channels": {}, "noise_floor": {}, "ci_level": d.cfg.ci_level}
    shares_total_b = []
    for c in range(C):
        name = d.fit_names[c]
        def rms(ss: np.ndarray, ix: Any = slice(None)) -> Any:
            return np.sqrt(ss[ix].sum(axis=-1) / np.maximum(cnt[ix, c].sum(axis=-1), 1))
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
    out["misfit_holdout"] = _misfit(d, d.holdout, after, floor)
    out["_series"] = {"bin_s": d.cfg.bin_s, "channels": list(d.fit_names),
                      "before": [[sb[k][c] * d.scale[d.fit_idx[c]] for c in range(C)] for k in range(K)],
                      "after": [[sa[k][c] * d.scale[d.fit_idx[c]] for c in range(C)] for k in range(K)]}
    out["all"] = {"rms_before_noise_units": rb, "rms_after_noise_units": ra, "gap_closed_share": _closed(rb, ra, 1.0),
                  "gap_closed_ci": stats.percentile_ci(bs, d.cfg.ci_level),
                  "rms_after_noise_units_ci": stats.percentile_ci(bsa, d.cfg.ci_level)}
    return out


def _misfit(d: "Diagnoser", plans: Sequence[ArcPlan], runs: Sequence["ArcRun"], floor: np.ndarray) -> dict[str, Any]:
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


def _stationary_sd(m: stats.ArModel) -> float:
    """Standard deviation of the stationary AR process from its innovation variance (via the MA(inf) weights)."""
    p = m.order
    if p == 0:
        return math.sqrt(m.innovation_var)
    psi = np.zeros(2000)
    psi[0] = 1.0
    for j in range(1, psi.size):
        psi[j] = sum(m.phi[k] * psi[j - 1 - k] for k in range(min(p, j)))
    return math.sqrt(m.innovation_var * float(np.sum(psi ** 2)))


# ---------------------------------------------------------------------------------------------- traces for figures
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
