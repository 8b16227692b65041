"""Which effect: rank the library by explained residual, select, test, and reach exactly one verdict.

Works on an :class:`~magsat_ros.diagnosis.linear.ArcSystem` whose columns are the effect signatures (finite
differences of the batched simulator, per unit parameter) followed by structure regressors (bands and phase bins
per channel). All sums of squares are in whitened noise units, so an F test applies (see ``linear``).

Selection is forward stepwise: at each step every remaining effect is tested given the ones already chosen (partial
F and cluster-robust Wald; the larger p), Holm-adjusted over the candidates of that step; the one explaining most
among the significant is taken, at most ``max_effects``. The verdict is then exactly one of

* ``no significant gap``: no effect and no structure survives the tests;
* ``effect X`` / ``effects X and Y``;
* ``ambiguous between X and Y``: the best effect does not explain significantly more than another one
  (likelihood-ratio gap below ``ambiguity_lr``), i.e. their signatures are collinear on these data, and the
  other one's fitted value is credible against its physical prior;
* ``not explained by the library``: structure remains that the library leaves (share explained below
  ``min_library_share``, or no credible effect), with where it lies.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..core.errors import ParameterError
from . import stats
from .effects import Effect
from .linear import ArcSystem

__all__ = ["Settings", "Ranked", "Attribution", "rank_effects", "select_effects", "structure_tests",
           "verdict", "canonical_correlation", "check_ranges"]


@dataclass(frozen=True)
class Settings:
    alpha: float = 0.01
    max_effects: int = 2
    ambiguity_lr: float = 10.8            # chi2(1) at p = 0.001: below it the data do not prefer X over Y
    min_library_share: float = 0.7        # share of the structured residual the chosen effects must explain
    min_library_share_beyond_prior: float = 0.95  # the same for an effect fitted beyond its prior
    prior_margin: float = 1.0             # a fitted value more than this many prior widths outside is not credible
    pair_collinearity: float = 0.98       # signatures this collinear on the data: "ambiguous", not "X" or "X and Y"
    min_second_share: float = 0.05        # a second effect must explain this share of the residual left by the first
    misfit_max: float = 1.5               # RMS residual (noise-floor units, per channel, training arcs) the corrected
                                          # model must reach; above it: "not explained by the library"
    replication_alpha: float = 0.05       # a named effect must improve the held-out arcs (out-of-sample LR), one-sided
    second_tries: int = 2                 # second-effect proposals tried when one ends on its widened prior bound
    one_boom_length_span_m: float = 0.5   # a flight whose boom length spans less than this holds one boom length:
                                          # the effects ``separated_by: boom_steps`` are not named apart on it

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> "Settings":
        keys = cls.__dataclass_fields__.keys()
        out = cls(**{k: type(getattr(cls(), k))(v) for k, v in m.items() if k in keys})
        check_ranges({k: getattr(out, k) for k in _RANGES}, _RANGES)
        return out


def check_ranges(values: Mapping[str, float], ranges: Mapping[str, tuple[float, float]]) -> None:
    """One line naming the first diagnosis setting (its config key) outside its valid range."""
    for k, (lo, hi) in ranges.items():
        v = values[k]
        if not lo <= v <= hi:
            raise ParameterError(f"diagnosis setting {k} = {v!r} is outside its valid range [{lo:g}, {hi:g}] "
                                 f"(config/effects.yaml, diagnosis:)")


#: valid ranges of the settings that are levels, shares or counts (config/effects.yaml's diagnosis: block)
_RANGES = {"alpha": (1e-9, 0.5), "replication_alpha": (1e-9, 0.5), "min_library_share": (0.0, 1.0),
           "min_library_share_beyond_prior": (0.0, 1.0), "min_second_share": (0.0, 1.0),
           "pair_collinearity": (0.0, 1.0), "second_tries": (1, 10), "max_effects": (1, 2),
           "one_boom_length_span_m": (0.0, 10.0)}


@dataclass
class Ranked:
    name: str
    ss: float
    share: float
    p_value: float
    p_holm: float
    beta: np.ndarray
    sigma: np.ndarray


@dataclass
class Attribution:
    ranking: list[Ranked]
    selected: list[str]
    beta: dict[str, np.ndarray]
    sigma: dict[str, np.ndarray]
    p_selected: dict[str, float]
    ambiguous_with: list[str] = field(default_factory=list)
    collinearity: dict[str, float] = field(default_factory=dict)


def canonical_correlation(system: ArcSystem, a: Sequence[int], b: Sequence[int]) -> float:
    """Largest canonical correlation between two column groups in the whitened, projected metric."""
    G = system.G.sum(axis=0)
    a, b = list(a), list(b)
    Gaa, Gbb, Gab = G[np.ix_(a, a)], G[np.ix_(b, b)], G[np.ix_(a, b)]
    try:
        La = np.linalg.cholesky(Gaa + 1e-12 * np.trace(Gaa) * np.eye(len(a)))
        Lb = np.linalg.cholesky(Gbb + 1e-12 * np.trace(Gbb) * np.eye(len(b)))
    except np.linalg.LinAlgError:
        return 1.0
    M = np.linalg.solve(La, Gab) @ np.linalg.inv(Lb).T
    return float(np.clip(np.linalg.svd(M, compute_uv=False).max(initial=0.0), 0.0, 1.0))


def rank_effects(system: ArcSystem, groups: Mapping[str, Sequence[int]], base: Sequence[int] = ()) -> list[Ranked]:
    """Every effect alone (given ``base``): explained SS, share of the residual, p (raw and Holm)."""
    names = list(groups)
    fits = [system.fit(groups[n], base) for n in names]
    p = np.array([f.p_value for f in fits])
    ph = stats.holm(p)
    tot = max(system.fit(list(base)).ss_resid if len(base) else system.ss_total, 1e-300)
    out = [Ranked(n, f.ss_explained, f.ss_explained / tot, float(pv), float(pa), f.beta, f.sigma)
           for n, f, pv, pa in zip(names, fits, p, ph)]
    return sorted(out, key=lambda r: -r.ss)


def _credible(beta: np.ndarray, eff: Effect, current: np.ndarray, margin: float) -> bool:
    val = np.asarray(current) + np.asarray(beta)
    for v, (lo, hi) in zip(val, eff.priors):
        w = hi - lo
        if v < lo - margin * w or v > hi + margin * w:
            return False
    return True


def select_effects(system: ArcSystem, groups: Mapping[str, Sequence[int]], library: Mapping[str, Effect],
                   current: Mapping[str, np.ndarray], settings: Settings, base: Sequence[int] = ()) -> Attribution:
    """Forward stepwise selection with Holm control at each step, credibility against the physical prior.

    ``base``: columns always in the model (effects already fitted), never selected themselves.
    """
    selected: list[str] = []
    fixed = list(base)
    skip = {n for n, g in groups.items() if set(g) & set(fixed)}
    ranking = rank_effects(system, {n: g for n, g in groups.items() if n not in skip}, fixed)
    while len(selected) < settings.max_effects:
        base = fixed + [i for n in selected for i in groups[n]]
        cand = [n for n in groups if n not in selected and n not in skip]
        if not cand:
            break
        fits = {n: system.fit(groups[n], base) for n in cand}
        p_adj = dict(zip(cand, stats.holm([fits[n].p_value for n in cand])))
        ok = [n for n in cand if p_adj[n] < settings.alpha
              and _credible(fits[n].beta, library[n], current.get(n, np.zeros(library[n].n_params)),
                            settings.prior_margin)]
        if not ok:
            break
        selected.append(max(ok, key=lambda n: fits[n].ss_explained))
    beta: dict[str, np.ndarray] = {}
    sigma: dict[str, np.ndarray] = {}
    psel: dict[str, float] = {}
    if selected:
        idx = [i for n in selected for i in groups[n]]
        joint = system.fit(idx, fixed)
        pos = 0
        for n in selected:
            k = len(groups[n])
            beta[n] = joint.beta[pos : pos + k]
            sigma[n] = joint.sigma[pos : pos + k]
            others = fixed + [i for m in selected if m != n for i in groups[m]]
            psel[n] = system.fit(groups[n], others).p_value
            pos += k
    att = Attribution(ranking, selected, beta, sigma, psel)
    if selected and not fixed:
        best = selected[0]
        f_best = system.fit(groups[best]).ss_explained
        for r in ranking:
            if r.name in selected:
                continue
            rho = canonical_correlation(system, groups[best], groups[r.name])
            att.collinearity[r.name] = rho
            # an alternative is a rival only if its own value is physically possible (credible against its prior)
            if r.p_holm < settings.alpha and (f_best - r.ss < settings.ambiguity_lr or rho > settings.pair_collinearity) \
                    and _credible(r.beta, library[r.name], current.get(r.name, np.zeros(library[r.name].n_params)),
                                  settings.prior_margin):
                att.ambiguous_with.append(r.name)
    return att


def structure_tests(system: ArcSystem, struct: Mapping[str, Sequence[int]], base: Sequence[int],
                    alpha: float) -> list[dict[str, Any]]:
    """Partial test of each structure group (e.g. 'dec_deg 1/rev') given ``base``; Holm over the groups."""
    names = list(struct)
    fits = [system.fit(struct[n], base) for n in names]
    ph = stats.holm([f.p_value for f in fits])
    tot = max(system.fit(list(base)).ss_resid if len(base) else system.ss_total, 1e-300)
    out = [{"group": n, "ss": f.ss_explained, "share": f.ss_explained / tot, "p": f.p_value, "p_holm": float(p),
            "significant": bool(p < alpha)} for n, f, p in zip(names, fits, ph)]
    return sorted(out, key=lambda d: d["p_holm"])


def verdict(att: Attribution, remaining: Sequence[Mapping[str, Any]], library_share: float,
            library: Mapping[str, Effect], settings: Settings) -> dict[str, Any]:
    """The one verdict, with what to do about it."""
    left = [d for d in remaining if d["significant"]]
    where = [d["group"] for d in left[:6]]
    if not att.selected:
        if not left:
            return {"verdict": "no significant gap", "kind": "none"}
        return {"verdict": "not explained by the library", "kind": "not_explained",
                "where": where, "detail": "structured residual with no significant, credible library effect"}
    if left and library_share < settings.min_library_share:
        return {"verdict": "not explained by the library", "kind": "not_explained", "where": where,
                "detail": f"the best library effects ({', '.join(att.selected)}) explain only "
                          f"{100 * library_share:.0f}% of the structured residual",
                "partial_fit": list(att.selected)}
    if att.ambiguous_with:
        x = att.selected[0]
        y = att.ambiguous_with[0] if att.ambiguous_with[0] != x else att.ambiguous_with[1]
        sep = "; ".join(dict.fromkeys(s for s in (library[x].separate_with, library[y].separate_with) if s))
        return {"verdict": f"ambiguous between {x} and {y}", "kind": "ambiguous", "effects": [x, y],
                "separate_with": sep,
                "collinearity": att.collinearity.get(y, float("nan"))}
    if len(att.selected) == 1:
        return {"verdict": f"effect {att.selected[0]}", "kind": "single", "effects": list(att.selected)}
    return {"verdict": f"effects {att.selected[0]} and {att.selected[1]}", "kind": "pair",
            "effects": list(att.selected[:2])}
