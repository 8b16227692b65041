"""Which effect, beyond the linear range: the leading candidates refitted alone and compared by their likelihood.

The linear screening (``attribution.rank_effects``) ranks the library by the residual each signature explains at
the nominal point. A strong effect is no longer linear at the library's finite-difference step, so its linear
value and rank can mislead (a more flexible effect may absorb it to first order). Here the ``k`` leading candidates
of the screening are each refitted alone, nonlinearly, and the verdict comes from this comparison:

* **Refit**: projected Levenberg-Marquardt on the whitened, nuisance-projected residual (the same metric as the
  screening: the AR noise models of the nominal pass, the per-arc initial state projected out). Every iteration
  re-linearizes at the current point: one batched ``simulate`` call per arc carries, for every candidate still
  moving, its model at the trial point, the nuisance members and one finite-difference member per parameter.
  Model-form switches (no continuous parameter) are evaluated once, switched on.
* **Priors**: a candidate is first fitted within its prior. One that ends on a prior bound is refitted with the
  bound widened to ``prior_widen`` times the prior's width (centred on the prior); if it ends inside the widened
  range it is a candidate "beyond its prior"; on the widened bound it is not credible and drops out.
* **Comparison**: a penalized cost (BIC), ``2 cost + k ln n`` (``n`` whitened residuals, ``k`` parameters), plus
  ``ambiguity_lr`` for a fit beyond its prior (it must beat the fits within their priors by more than the
  ambiguity gap). BIC rather than AIC: the candidates are not nested (one to three parameters), and BIC's penalty
  grows with the data, so a more flexible effect does not win on the noise it can follow (it is consistent: the
  true model is chosen with probability -> 1). A candidate must also be significant against the nominal model:
  its likelihood ratio 2 (cost_nominal - cost) above chi2(k) at 1 - alpha / m (Bonferroni over the m candidates).
* **Ambiguity**: the next credible, significant candidate within ``ambiguity_lr`` of the best penalized cost, or
  whose likelihood ratio to the best is below ``ambiguity_lr`` (the data fit both alike; only the parameter
  penalty separates them), and within its own prior (or beyond it only if the best is too), is the rival:
  "ambiguous between X and Y".
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from . import stats
from .baseline import NUISANCE_KEYS, ArcPlan, run_arc_members
from .model import SelectionSettings

if TYPE_CHECKING:
    from .model import ArcRun, Diagnoser, Theta

__all__ = ["Candidate", "SelectionSettings", "arc_robust_lr", "candidate_bounds", "choose", "nonlinear_selection",
           "penalized_cost", "vuong_z"]


@dataclass
class Candidate:
    name: str
    keys: list[str]
    k: int
    theta: "Theta"
    prior_lo: np.ndarray
    prior_hi: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    hard_lo: np.ndarray
    hard_hi: np.ndarray
    cost: float = math.inf
    r: np.ndarray | None = None
    J: np.ndarray | None = None
    lam: float = 1e-3
    done: bool = False
    fails: int = 0
    widened: bool = False
    nfev: int = 0
    credible: bool = True
    history: list[float] = field(default_factory=list)
    rows: tuple[int, ...] = ()        # whitened residuals per arc (r is their concatenation)

    @property
    def x(self) -> np.ndarray:
        return np.array([self.theta.values[k] for k in self.keys])

    def at_bound(self, tol: float = 1e-3) -> bool:
        """On a bound of the current fit that is not a valid-range limit of the key (config/schema.yaml: a fit at
        the edge of the physically valid range is constrained by it, not by the prior)."""
        w = np.maximum(self.prior_hi - self.prior_lo, 1e-300)
        x = self.x
        lo_hit = (np.abs(x - self.lo) < tol * w) & (self.lo > self.hard_lo)
        hi_hit = (np.abs(x - self.hi) < tol * w) & (self.hi < self.hard_hi)
        return bool(np.any(lo_hit) or np.any(hi_hit))

    @property
    def beyond_prior(self) -> bool:
        x = self.x
        return bool(np.any(x < self.prior_lo) or np.any(x > self.prior_hi))


def candidate_bounds(d: "Diagnoser", name: str, widen: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of a parameter effect's keys: its prior, or (``widen``) that many prior widths centred on it; both
    within the keys' valid ranges (config/schema.yaml)."""
    from .model import _limits
    e = d.library[name]
    lo, hi = [], []
    for k in e.keys:
        a, b = k.prior
        if widen is not None:
            m = 0.5 * (widen - 1.0) * (b - a)
            a, b = a - m, b + m
        la, lb = _limits(k.key)
        lo.append(max(a, la))
        hi.append(min(b, lb))
    return np.array(lo), np.array(hi)


def _members(d: "Diagnoser", theta: "Theta", keys: Sequence[str]) -> tuple[list[dict[str, float]], list[tuple]]:
    """Model at theta, nuisance members, one finite-difference member per key; with their (key, step) labels."""
    base = d._theta_members(theta)
    members = [dict(base)]
    for key, dlt in NUISANCE_KEYS:
        m = dict(base)
        m[key] = dlt
        members.append(m)
    labels = []
    for pid in keys:
        m, lab = d.fd_member(pid, theta, base)
        members.append(m)
        labels.append(lab)
    return members, labels


def _run_batched(d: "Diagnoser", plans: Sequence[ArcPlan], items: Sequence[tuple["Theta", list[str]]]
                 ) -> list[list["ArcRun"]]:
    """Every item (theta, keys) on every arc: one simulator call per arc for all items without a call-wide
    switch, one call per arc for each item with one. Returns runs[item][arc]."""
    from .model import ArcRun
    q = len(NUISANCE_KEYS)
    out: list[list[Any]] = [[] for _ in items]
    shared = [i for i, (t, _) in enumerate(items) if not d._global(t)]
    own = [i for i in range(len(items)) if i not in shared]
    n_steps = lambda a: int(round((a.t1_s - a.t0_s) / float(d.model["control_period_s"])))  # noqa: E731
    for arc in plans:
        groups = ([shared] if shared else []) + [[i] for i in own]
        for grp in groups:
            members, layout = [], []
            for i in grp:
                m, lab = _members(d, items[i][0], items[i][1])
                layout.append((i, len(members), lab))
                members += m
            g = d._global(items[grp[0]][0])
            res = run_arc_members(d.simulate, d.sim_model, arc, members, d.cfg.record_every, g, d.env_cache)
            d.sims += 1
            d.member_steps += len(members) * n_steps(arc)
            for i, s0, lab in layout:
                nom = res[s0]
                nuis = np.stack([(res[s0 + 1 + j] - nom) / NUISANCE_KEYS[j][1] for j in range(q)], axis=2)
                cols = {pid: (res[s0 + 1 + q + j] - nom) / st for j, (pid, st) in enumerate(lab)}
                out[i].append(ArcRun(nom, nuis, cols))
    return out


def _whitened(d: "Diagnoser", plans: Sequence[ArcPlan], runs: Sequence["ArcRun"], keys: Sequence[str],
              ar: Sequence[stats.ArModel]) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    from .model import _whitened_vector
    arcs, _, _, _ = d.make_arcs(plans, runs, d.fit_idx, list(keys), struct=False)
    r, Ss = _whitened_vector(arcs, ar)
    J = -np.concatenate(Ss, axis=0) if keys else np.zeros((r.size, 0))
    return r, J, tuple(int(S.shape[0]) for S in Ss)


def _evaluate(d: "Diagnoser", plans: Sequence[ArcPlan], ar: Sequence[stats.ArModel],
              items: Sequence[tuple["Theta", list[str]]]) -> list[tuple[np.ndarray, np.ndarray, tuple[int, ...]]]:
    runs = _run_batched(d, plans, items)
    return [_whitened(d, plans, runs[i], items[i][1], ar) for i in range(len(items))]


def _lm_step(c: Candidate) -> np.ndarray:
    """Projected Levenberg-Marquardt trial point (Marquardt scaling by the diagonal of J'J)."""
    assert c.J is not None and c.r is not None   # set by the candidate's last evaluation
    JTJ = c.J.T @ c.J
    g = c.J.T @ c.r
    dg = np.diag(JTJ).copy()
    dg = np.where(dg > 0, dg, 1.0)
    dx = -np.linalg.lstsq(JTJ + c.lam * np.diag(dg), g, rcond=None)[0]
    return np.clip(c.x + dx, c.lo, c.hi)


def _iterate(d: "Diagnoser", plans: Sequence[ArcPlan], ar: Sequence[stats.ArModel], cands: Sequence[Candidate],
             max_iter: int) -> None:
    """Lockstep iterations: every moving candidate's trial point evaluated in the same batched passes."""
    for _ in range(max_iter):
        trials = []
        for c in cands:
            if c.done or not c.keys:
                continue
            xt = _lm_step(c)
            w = np.maximum(c.prior_hi - c.prior_lo, 1e-300)
            if np.all(np.abs(xt - c.x) < 1e-4 * w):
                c.done = True
                continue
            trials.append((c, xt))
        if not trials:
            return
        items = []
        for c, xt in trials:
            t = c.theta.copy()
            t.values.update({k: float(v) for k, v in zip(c.keys, xt)})
            items.append((t, c.keys))
        for (c, _), (t, _), (r, J, rows) in zip(trials, items, _evaluate(d, plans, ar, items)):
            c.nfev += 1
            cost = float(0.5 * r @ r)
            if cost < c.cost:
                gain = c.cost - cost
                c.theta, c.r, c.J, c.cost, c.rows = t, r, J, cost, rows
                c.lam = max(c.lam / 4.0, 1e-7)
                c.history.append(cost)
                if gain < 0.05:              # below a twentieth of a unit of the likelihood ratio: converged
                    c.done = True
            else:
                c.lam *= 8.0
                c.fails += 1
                if c.fails >= 3:
                    c.done = True


def penalized_cost(cost: float, k: int, n: int, beyond_prior: bool, ambiguity_lr: float) -> float:
    """The comparison's criterion: BIC, 2 cost + k ln n (n whitened residuals), plus ``ambiguity_lr`` for a fit
    beyond its prior."""
    return 2.0 * cost + k * math.log(max(n, 2)) + (ambiguity_lr if beyond_prior else 0.0)


def _arc_costs(c: Candidate) -> list[float]:
    """Half the whitened sum of squares per arc of the comparison, at the candidate's end point."""
    if c.r is None or not c.rows or sum(c.rows) != c.r.size:
        return []
    edges = np.cumsum((0,) + tuple(c.rows))
    return [float(0.5 * c.r[a:b] @ c.r[a:b]) for a, b in zip(edges[:-1], edges[1:])]


def arc_robust_lr(best_costs: Sequence[float], other_costs: Sequence[float]) -> float:
    """The likelihood ratio in favour of the best without the arc that favours it most: sum_k d_k - max_k d_k,
    d_k = 2 (cost_other,k - cost_best,k) per arc of the comparison. The noise model whitens within an arc; what it
    misses (a stretch of the flight the model does not follow) is common to one arc's residuals, so a preference
    must not rest on one arc. +inf when it cannot be formed (fewer than two arcs, or not the same arcs)."""
    if len(best_costs) < 2 or len(best_costs) != len(other_costs):
        return math.inf
    dk = 2.0 * (np.asarray(other_costs, dtype=float) - np.asarray(best_costs, dtype=float))
    return float(np.sum(dk) - np.max(dk))


def vuong_z(r_best: np.ndarray | None, r_other: np.ndarray | None) -> float:
    """Vuong's statistic for two non-nested fits of the same data: z = sum_i d_i / (sqrt(n) sd(d_i)), d_i =
    r_other,i^2 - r_best,i^2 the per-residual contributions to the likelihood ratio 2 (cost_other - cost_best)
    (whitened residuals at each fit's optimum, the same residuals in the same order). Under "both fit alike" z is
    standard normal. +inf when it cannot be formed (missing or different residual sets); 0 when the two fits
    are identical."""
    if r_best is None or r_other is None or len(r_best) != len(r_other) or len(r_best) < 2:
        return math.inf
    d = np.asarray(r_other, dtype=float) ** 2 - np.asarray(r_best, dtype=float) ** 2
    sd = float(np.std(d, ddof=1))
    if not sd > 0.0:
        return 0.0 if not np.any(d) else math.inf
    return float(np.sum(d) / (math.sqrt(d.size) * sd))


def choose(table: Sequence[Mapping[str, Any]], ambiguity_lr: float, by_arc: bool = False
           ) -> tuple[Mapping[str, Any] | None, Mapping[str, Any] | None]:
    """The best candidate and its rival from the comparison table (rows with cost, penalized_cost, credible,
    significant, beyond_prior): best = the lowest penalized cost among the credible, significant ones; rival = the
    next such one (within its prior unless the best is beyond its own too) that the data do not reject against the
    best: its penalized cost within ``ambiguity_lr`` of the best's, or its likelihood ratio to the best,
    2 (cost_rival - cost_best), below ``ambiguity_lr``. The second condition matters when the two differ in
    parameter count: the penalty then prefers the simpler one although the data fit both equally well (two
    signatures alike on these data), and naming one would be a guess. With ``by_arc`` (rows with per-arc costs,
    ``arc_costs``), a rival is also one when the likelihood ratio without the arc that favours the best most is
    below ``ambiguity_lr`` (``arc_robust_lr``): a preference that one arc carries is not replicated. With rows
    that carry their whitened residuals (``_r``), a rival is also one when Vuong's statistic for the two fits
    (``vuong_z``) is below sqrt(``ambiguity_lr``), the normal quantile of the same p (chi2(1) = z^2): a likelihood
    ratio that is not significant against its own spread over the residuals."""
    ok = sorted([t for t in table if t["credible"] and t["significant"]], key=lambda t: t["penalized_cost"])
    if not ok:
        return None, None
    best = ok[0]
    for t in ok[1:]:
        close = (t["penalized_cost"] - best["penalized_cost"] < ambiguity_lr
                 or 2.0 * (t["cost"] - best["cost"]) < ambiguity_lr)
        if not close and by_arc:
            close = arc_robust_lr(best.get("arc_costs", ()), t.get("arc_costs", ())) < ambiguity_lr
        if not close and "_r" in best and "_r" in t:
            close = vuong_z(best["_r"], t["_r"]) < math.sqrt(ambiguity_lr)
        if close and (not t["beyond_prior"] or best["beyond_prior"]):
            return best, t
    return best, None


def nonlinear_selection(d: "Diagnoser", ranking: Sequence[Any], ar: Sequence[stats.ArModel], st: Any,
                        sel_st: SelectionSettings, runs0: Sequence["ArcRun"]) -> dict[str, Any]:
    """Refit the screening's leading ``sel_st.candidates`` effects alone; compare; return best and rival.

    ``ranking``: the screening's effects, best first (``attribution.Ranked``); ``runs0``: the nominal pass on the
    training arcs (its nominal members give the nominal model's cost on the same arcs)."""
    import time
    from scipy import stats as sst
    from .model import Theta, _thin, _theta_after
    t_wall, sims0 = time.perf_counter(), d.sims
    plans = _thin(list(d.train), sel_st.max_arcs)
    idx = [i for i, p in enumerate(d.train) if any(p is q for q in plans)]
    r0, _, _ = _whitened(d, plans, [runs0[i] for i in idx], [], ar)
    cost0 = float(0.5 * r0 @ r0)
    n = int(r0.size)
    names = [r.name for r in ranking[:sel_st.candidates]]
    cands: list[Candidate] = []
    for r in ranking[:sel_st.candidates]:
        e = d.library[r.name]
        t = _theta_after(d, Theta(), [r.name], {r.name: r.beta})
        if e.kind == "parameter":
            lo, hi = candidate_bounds(d, r.name)
            keys = [k.key for k in e.keys]
            for k, a, b in zip(keys, lo, hi):
                t.values[k] = float(np.clip(t.values.get(k, 0.0), a, b))
        else:
            t = Theta(switches={r.name})
            keys, lo, hi = [], np.zeros(0), np.zeros(0)
        from .model import _limits
        hard = np.array([_limits(k) for k in keys]).reshape(-1, 2)
        plo = np.array([k.prior[0] for k in e.keys]) if keys else np.zeros(0)
        phi = np.array([k.prior[1] for k in e.keys]) if keys else np.zeros(0)
        cands.append(Candidate(r.name, keys, e.n_params, t, plo, phi, lo, hi, hard[:, 0], hard[:, 1]))
    for c, (r, J, rows) in zip(cands, _evaluate(d, plans, ar, [(c.theta, c.keys) for c in cands])):
        c.r, c.J, c.cost, c.nfev, c.rows = r, J, float(0.5 * r @ r), 1, rows
        c.history.append(c.cost)
    _iterate(d, plans, ar, cands, sel_st.max_iter)
    pinned = [c for c in cands if c.keys and c.at_bound()]
    for c in pinned:
        c.lo, c.hi = candidate_bounds(d, c.name, sel_st.prior_widen)
        c.widened, c.done, c.fails, c.lam = True, False, 0, 1e-3
    _iterate(d, plans, ar, pinned, sel_st.max_iter)
    for c in pinned:
        c.credible = not c.at_bound()
    m = max(len(cands), 1)
    table = []
    for c in cands:
        lr = 2.0 * (cost0 - c.cost)
        crit = float(sst.chi2.ppf(1.0 - st.alpha / m, max(c.k, 1)))
        score = penalized_cost(c.cost, c.k, n, c.beyond_prior, st.ambiguity_lr)
        table.append({"effect": c.name, "params": list(c.keys), "value": [float(v) for v in c.x],
                      "prior": [[float(a), float(b)] for a, b in zip(c.prior_lo, c.prior_hi)],
                      "bounds": [[float(a), float(b)] for a, b in zip(c.lo, c.hi)], "k": c.k,
                      "cost": c.cost, "lr_vs_nominal": lr, "lr_crit": crit, "significant": bool(lr > crit),
                      "penalized_cost": score, "widened": c.widened, "beyond_prior": c.beyond_prior,
                      "credible": c.credible, "nfev": c.nfev, "arc_costs": _arc_costs(c), "_cand": c, "_r": c.r})
    best, rival = choose(table, st.ambiguity_lr, by_arc=True)
    for t in table:       # each candidate's Vuong statistic against the best (the record of the comparison)
        t["vuong_z_vs_best"] = (vuong_z(best["_r"], t["_r"]) if best is not None and t is not best else None)
    out = {"criterion": "BIC: 2 cost + k ln n (+ ambiguity_lr beyond the prior); significant: 2 (cost_nominal - "
                        "cost) > chi2(k) at 1 - alpha / m", "n_residuals": n, "arcs": len(plans),
           "cost_nominal": cost0, "candidates_refitted": names,
           "best": best["effect"] if best else None, "rival": rival["effect"] if rival else None,
           "gap": (rival["penalized_cost"] - best["penalized_cost"]) if (best and rival) else None,
           "_thetas": {t["effect"]: t["_cand"].theta for t in table},
           "_bounds": {t["effect"]: (t["_cand"].lo, t["_cand"].hi) for t in table}}
    out["wall_s"] = time.perf_counter() - t_wall
    out["simulator_calls"] = d.sims - sims0
    out["candidates"] = [{k: v for k, v in t.items() if k not in ("_cand", "_r")} for t in table]
    return out
