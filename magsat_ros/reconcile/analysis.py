"""`magsat reconcile`: the joint question. Which single set of library parameters makes the model agree with every
flight observation at once, how well is each parameter pinned, which observation does each one move, what stays
unexplained (and conflicts with what), and which observation would separate two explanations that fit equally well.

``reconcile(...)`` returns a JSON-able report; ``report.format_report`` renders it.
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable, Sequence

import numpy as np

from ..core.params import Params, load_params
from . import closed_loop as CL
from . import fit as F
from .model import ReconcileModel
from .observations import ObservationSet, load_observations
from .parameters import FitParam, library_parameters, select_parameters

__all__ = ["reconcile", "explanations"]


def _groups(m: ReconcileModel) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, q in enumerate(m.fit):
        out.setdefault(q.effect, []).append(k)
    return out


def _interval(grid: np.ndarray, prof: np.ndarray, level: float, chi2_min: float) -> tuple[float, float] | None:
    """The range of the parameter where the profile is <= ``level``: its outermost grid points inside, widened to
    the crossings interpolated linearly in sqrt(chi^2 - chi^2_min) (exact for a quadratic profile)."""
    ok = np.flatnonzero(np.isfinite(prof) & (prof <= level))
    if not ok.size:
        return None
    g = np.sqrt(np.maximum(prof - chi2_min, 0.0))
    t = math.sqrt(max(level - chi2_min, 0.0))

    def cross(i: int, j: int) -> float:
        if not (0 <= j < len(grid)) or not np.isfinite(prof[j]) or g[j] <= g[i]:
            return float(grid[i])
        return float(grid[i] + (grid[j] - grid[i]) * (t - g[i]) / (g[j] - g[i]))
    return cross(int(ok[0]), int(ok[0]) - 1), cross(int(ok[-1]), int(ok[-1]) + 1)


def _conflicts(m: ReconcileModel, best: F.FitResult, level: float, starts: int, max_nfev: int) -> dict[str, Any]:
    """Each observation alone, then every pair: the ones no library set explains alone, and the pair whose joint
    best fit is worst (it cannot be explained together when its chi^2 exceeds the 2-dof quantile)."""
    n = len(m.obs.observations)
    names = [o.name for o in m.obs.observations]
    q1, q2 = F.threshold(level, 1), F.threshold(level, 2)
    alone = {}
    for i in range(n):
        r = F.subset_fit(m, [i], best.x, starts, max_nfev)
        alone[names[i]] = {"chi2": r.chi2, "explained": r.chi2 <= q1}
    pairs: list[dict[str, Any]] = []
    for i in range(n):
        for j in range(i + 1, n):
            if not (alone[names[i]]["explained"] and alone[names[j]]["explained"]):
                continue
            r = F.subset_fit(m, [i, j], best.x, starts, max_nfev)
            pairs.append({"pair": [names[i], names[j]], "chi2": r.chi2, "conflict": r.chi2 > q2})
    pairs.sort(key=lambda d: -float(d["chi2"]))
    return {"alone": alone, "pairs": pairs, "alone_threshold": q1, "pair_threshold": q2,
            "unexplained_alone": [k for k, v in alone.items() if not v["explained"]],
            "conflicting_pairs": [p["pair"] for p in pairs if p["conflict"]]}


def _verdicts(rep: dict[str, Any], level: float) -> list[dict[str, Any]]:
    """Per observation: explained by the best set (|r| <= the 1-dof quantile's root), not explained by the library
    even alone, or explained alone but in conflict with another observation (the worst pair named)."""
    z = math.sqrt(F.threshold(level, 1))
    c = rep["conflicts"]
    out = []
    for o in rep["observations"]:
        n, r = o["name"], o["reconciled_residual"]
        if abs(r) <= z:
            v, why = "explained", f"residual {r:+.2f} at the best set"
        elif n in c["unexplained_alone"]:
            v, why = "not explained by the library", (f"even alone the best chi^2 is {c['alone'][n]['chi2']:.2f} "
                                                       f"(> {c['alone_threshold']:.2f})")
        else:
            pair = next((p for p in c["pairs"] if n in p["pair"] and p["conflict"]), None)
            if pair is not None:
                other = pair["pair"][1] if pair["pair"][0] == n else pair["pair"][0]
                v, why = "not explained by the library", (f"conflicts with {other}: the pair's best chi^2 is "
                                                           f"{pair['chi2']:.2f} (> {c['pair_threshold']:.2f})")
            else:
                v, why = "strained", f"residual {r:+.2f}: explained alone and in every pair, not with all at once"
        out.append({"observation": n, "verdict": v, "why": why})
    return out


def explanations(m: ReconcileModel, best: F.FitResult, nominal: np.ndarray, J: np.ndarray, level: float,
                 starts: int, max_nfev: int, sep_sigma: float) -> list[dict[str, Any]]:
    """For every observation the nominal model misses: the effects that explain it alone (only that effect free,
    everything else nominal). If several do, each of them as the explanation within a joint set: from the best
    set, every parameter that moves this observation (its sensitivity row) is reset to nominal, then that effect's
    parameters and every parameter that does not move this observation are refitted to all observations. Whether
    they fit equally well (chi^2 within the 1-dof quantile), and the probe whose predictions differ most between
    them, in units of its accuracy."""
    z = math.sqrt(F.threshold(level, 1))
    groups = _groups(m)
    x0 = m.start()
    out = []
    for i, o in enumerate(m.obs.observations):
        if abs(nominal[i]) <= z:
            continue
        alts = []
        for g, ks in groups.items():
            r = F.fit(m, x0, free=ks, rows=[i], max_nfev=max_nfev)
            if r.chi2 <= z * z:
                alts.append(g)
        entry: dict[str, Any] = {"observation": o.name, "explained_alone_by": alts, "alternatives": []}
        if len(alts) >= 2:
            moves = [k for k in range(len(m.fit)) if abs(J[i, k]) > 1e-6]
            xb = best.x.copy()
            xb[moves] = x0[moves]
            for g in alts:
                free = sorted(set(groups[g]) | {k for k in range(len(m.fit)) if k not in moves})
                r = F.fit(m, xb, free=free, starts=starts, max_nfev=max_nfev)
                ev = m.evaluate(r.x, probes=True)
                entry["alternatives"].append({"effect": g, "chi2": r.chi2, "x": r.x.tolist(),
                                              "probes": {q.name: ev.values[q.name] for q in m.obs.probes}})
            entry["separations"] = _separations(m, entry["alternatives"], F.threshold(level, 1),
                                                F.threshold(level, len(m.obs.observations)), sep_sigma)
        out.append(entry)
    return out


def _separations(m: ReconcileModel, alts: list[dict[str, Any]], dchi2: float, admissible: float,
                 sep_sigma: float) -> list[dict[str, Any]]:
    """Pairs of alternatives: equally good when both are admissible and their chi^2 differ by <= ``dchi2``."""
    seps = []
    for a in range(len(alts)):
        for b in range(a + 1, len(alts)):
            A, B = alts[a], alts[b]
            equal = abs(A["chi2"] - B["chi2"]) <= dchi2 and max(A["chi2"], B["chi2"]) <= admissible
            best_probe, best_d = None, 0.0
            for q in m.obs.probes:
                d = abs(A["probes"][q.name] - B["probes"][q.name]) / q.accuracy
                if d > best_d:
                    best_probe, best_d = q.name, d
            seps.append({"pair": [A["effect"], B["effect"]], "equally_good": equal,
                         "chi2": [A["chi2"], B["chi2"]], "probe": best_probe, "difference_sigma": best_d,
                         "separates": best_d >= sep_sigma})
    return seps


def _flown_table(rep: dict[str, Any]) -> None:
    """The flown table: each trim-point and long-period observation, the seed's value, and what the nominal and the
    reconciled model's `magsat flight` show (their slow motion, measured from the flown definitive attitude)."""
    field = {"trim_point_deg": "trim_point_deg", "long_motion_period_days": "long_period_days"}
    fl = rep["flown"]["flights"]
    rep["flown"]["table"] = [{"observation": o["name"], "unit": o["unit"], "seed": o["seed"],
                              "nominal_model": float(fl["nominal"][field[o["observable"]]]),
                              "reconciled_model": float(fl["reconciled"][field[o["observable"]]])}
                             for o in rep["observations"] if o["observable"] in field
                             and o["epoch"] == rep["flown"]["date"]]


def _closed_loop_nominal(m: ReconcileModel, nom: Any, days: float) -> Any:
    """The nominal evaluation with the closed-loop observations' values from the closed loop at the nominal point."""
    from .model import Evaluation

    cl = CL.closed_loop_values(m, [m.nominal()], days)[0]
    values = dict(nom.values)
    res = nom.residuals.copy()
    for i, o in enumerate(m.obs.observations):
        if o.name in cl:
            values[o.name] = cl[o.name]["value"]
            res[i] = o.residual(values[o.name])
    return Evaluation(nom.params, values, res)


def _closed_loop_report(m: ReconcileModel, rep: dict[str, Any], record: list[dict[str, Any]], days: float,
                        tol: float, progress: Callable[[str], None]) -> dict[str, Any]:
    """Every parameter set the report shows (reconciled, and each alternative explanation) flown in the closed loop
    in one batched call per epoch: their closed-loop values beside the closed form's."""
    sets = [("reconciled", np.array([q["best"] for q in rep["parameters"]]))]
    for e in rep.get("explanations", []):
        for a in e.get("alternatives", []):
            sets.append((f"{e['observation']}: {a['effect']}", np.asarray(a["x"], dtype=float)))
    progress(f"closed loop: {len(sets)} parameter sets flown side by side")
    cl = CL.closed_loop_values(m, [x for _, x in sets], days)
    closed_form = [m.evaluate(x, corrected=False).values for _, x in sets]
    obs = {o.name: o for o in m.obs.observations if o.observable in CL.CLOSED_LOOP_OBSERVABLES}
    return {"days": days, "setting": "the seed's Figs. 10-11 setting: pitch loop closed, coils off, exponential "
                                     "atmosphere, the date's elliptic mean orbit, boom at each set's trim",
            "iterations": record, "converged": bool(record) and record[-1]["moved_sigma"] < tol,
            "corrections": dict(m.corrections),
            "sets": [{"label": lab, "observations": {
                n: {"closed_loop": cl[j][n]["value"], "closed_form": closed_form[j][n],
                    "closed_loop_residual": o.residual(cl[j][n]["value"]), "sense": cl[j][n]["sense"],
                    "slow_cycles": cl[j][n]["cycles"]} for n, o in obs.items()}}
                     for j, (lab, _) in enumerate(sets)]}


def reconcile(observations_path: str | None = None, effects: Sequence[str] | None = None,
              params_path: str | None = None, profiles: bool = True, analyse: bool = True,
              progress: Callable[[str], None] = lambda _m: None, traces_dir: Any = None,
              closed_loop: bool = True) -> dict[str, Any]:
    """The whole reconciliation (see the module doc). ``profiles`` / ``analyse`` off: only the best fit.
    ``traces_dir``: also fly the nominal and the reconciled model (``traces.trace_comparison``), figure there.
    ``closed_loop`` (default): the trim point and the long period from closed-loop runs (``closed_loop.refine``);
    off: from the closed forms alone."""
    t0 = time.perf_counter()
    base = load_params(params_path)
    obs = load_observations(observations_path, base)
    chosen = select_parameters(library_parameters(base), effects)
    return _run(base, obs, chosen, profiles, analyse, progress, t0, traces_dir=traces_dir, closed_loop=closed_loop)


def _run(base: Params, obs: ObservationSet, chosen: list[FitParam], profiles: bool, analyse: bool,
         progress: Callable[[str], None], t0: float, shared: ReconcileModel | None = None,
         traces_dir: Any = None, closed_loop: bool = False) -> dict[str, Any]:
    """The reconciliation of ``obs`` over ``chosen``; ``shared``: a model whose mission replay is reused (its base
    must agree with ``base`` on everything the orbit decay depends on)."""
    level = float(base["reconcile_confidence_level"])
    starts, nfev = int(base["reconcile_starts"]), int(base["reconcile_max_nfev"])
    pnfev, points = int(base["reconcile_profile_max_nfev"]), int(base["reconcile_profile_points"])
    m = ReconcileModel(base, chosen, obs, progress) if shared is None else shared.restricted(chosen, obs, base)
    progress("screening which parameters move an observation")
    moving, idle = F.screen(m)
    m = m.restricted([chosen[k] for k in moving])
    nom = m.evaluate(m.nominal(), probes=True)
    progress(f"fitting {len(m.fit)} parameters to {len(obs.observations)} observations")
    best = F.fit(m, starts=starts, max_nfev=nfev)
    cl_record: list[dict[str, Any]] = []
    if closed_loop:
        best, cl_record = CL.refine(m, best.x, float(base["reconcile_closed_loop_days"]),
                                    int(base["reconcile_closed_loop_iterations"]),
                                    float(base["reconcile_closed_loop_tolerance_sigma"]), nfev, progress)
        nom = _closed_loop_nominal(m, nom, float(base["reconcile_closed_loop_days"]))
    ev = m.evaluate(best.x, probes=True)
    n_obs = len(obs.observations)
    T = F.threshold(level, n_obs)
    rep: dict[str, Any] = {
        "observations_file": obs.path, "confidence_level": level, "chi2_threshold": T,
        "observations": [{"name": o.name, "observable": o.observable, "unit": o.unit, "seed": o.describe(),
                          "value": o.value, "range": [o.lo, o.hi] if o.kind == "interval" else None,
                          "epoch": f"{o.epoch:%Y-%m-%d}", "source": o.source,
                          "nominal": nom.values[o.name], "nominal_residual": float(nom.residuals[i]),
                          "reconciled": ev.values[o.name], "reconciled_residual": float(best.residuals[i])}
                         for i, o in enumerate(obs.observations)],
        "parameters": [{"name": q.name, "effect": q.effect, "nominal": float(m.nominal()[k]), "prior": [q.lo, q.hi],
                        "best": float(best.x[k]), "on_bound": bool(min(best.x[k] - q.lo, q.hi - best.x[k])
                                                                   <= 5e-3 * q.width), "source": q.source}
                       for k, q in enumerate(m.fit)],
        "not_moving_any_observation": [chosen[k].name for k in idle],
        "chi2_nominal": nom.chi2, "chi2_best": best.chi2, "explained": best.chi2 <= T,
        "probes": [{"name": q.name, "observable": q.observable, "unit": q.unit, "accuracy": q.accuracy,
                    "epoch": f"{q.epoch:%Y-%m-%d}", "nominal": nom.values[q.name], "reconciled": ev.values[q.name]}
                   for q in obs.probes],
        "mission_start": f"{obs.mission_start:%Y-%m-%d}",
    }
    progress("sensitivities (Jacobian over each prior width)")
    J = F.sensitivity(m, best.x)
    rep["sensitivity"] = {"rows": [o.name for o in obs.observations], "columns": [q.name for q in m.fit],
                          "d_residual_per_prior_width": J.tolist()}
    if profiles:
        q1 = F.threshold(level, 1)
        prof = []
        for k, q in enumerate(m.fit):
            progress(f"profile of {q.name} ({k + 1}/{len(m.fit)})")
            grid, pr = F.profile(m, best, k, points, pnfev)
            prof.append({"name": q.name, "grid": grid.tolist(), "chi2": pr.tolist(),
                         "admissible": _interval(grid, pr, T, best.chi2),
                         "interval": _interval(grid, pr, best.chi2 + q1, best.chi2),
                         "interval_level": best.chi2 + q1})
        rep["profiles"] = prof
    if analyse:
        progress("which observations conflict (each alone, every pair)")
        rep["conflicts"] = _conflicts(m, best, level, 0, nfev)
        progress("alternative explanations and the probes that separate them")
        rep["explanations"] = explanations(m, best, nom.residuals, J, level, 0, nfev,
                                           float(base["reconcile_separation_sigma"]))
        rep["verdicts"] = _verdicts(rep, level)
    if analyse:
        from .credibility import credibility

        progress("credibility: NRLMSIS with the day's F10.7 and Ap against the reconciled density scale")
        dates = sorted({f"{o.epoch:%Y-%m-%d}" for o in obs.observations})
        rep["credibility"] = credibility(rep, base, m.history, dates)
    if traces_dir is not None:
        from .traces import trace_comparison

        date = next((f"{o.epoch:%Y-%m-%d}" for o in obs.observations if o.observable == "trim_point_deg"), "1980-01-22")
        progress(f"flying the nominal and the reconciled model on the {date} orbit (nonlinear simulation)")
        rep["traces"] = trace_comparison(m.mission_params(base), ev.params, m.history, date,
                                         float(base["paper_trace_days"]), traces_dir)
        from .flown import FLIGHT_LABELS, flown_comparison

        progress(f"flying the nominal and the reconciled model with magsat flight on the {date} orbit")
        rep["flown"] = flown_comparison(dict(zip(FLIGHT_LABELS, (m.mission_params(base), ev.params))), m.history, date,
                                        float(base["paper_trace_days"]), int(base["seed"]), traces_dir)
        _flown_table(rep)
    if closed_loop:
        rep["closed_loop"] = _closed_loop_report(m, rep, cl_record, float(base["reconcile_closed_loop_days"]),
                                                 float(base["reconcile_closed_loop_tolerance_sigma"]), progress)
    rep["evaluations"] = m.n_eval
    rep["wall_s"] = time.perf_counter() - t0
    return rep
