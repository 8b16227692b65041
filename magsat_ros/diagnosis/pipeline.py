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
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..core.params import Params
from . import stats
from .attribution import Attribution, Settings, canonical_correlation, select_effects, structure_tests, verdict
from .channels import CHANNELS
from .effects import Effect
from .flightdata import FlightData
from .hypothesis_test import bootstrap_pair_test, collinear_competitor
from .linear import build_system, fit_noise_models, general_residuals
from .model import CH, ArcRun, Diagnoser, DiagnosisConfig, Theta, _theta_after, flight_binned
from .priors import beyond_prior, beyond_prior_verdict
from .refit import (confirm_second, current_values, fit_entry, interval_sigma, key_bounds, noise_bootstrap,
                    nonlinear_refit, oracle_theta, subsystem, system_at, value_list)
from .result import Cost, DiagnosisReport, FlightSummary, Verdict
from .selection import nonlinear_selection, penalized_cost
from .shrinkage import holdout_shrinkage, misfit, replication_between, stationary_sd, traces
from .where import where_report

__all__ = ["DiagnosisConfig", "Theta", "diagnose", "flight_binned", "DiagnosisReport"]


@dataclass
class _Screen:
    """Pass 0: the nominal model and every effect's signature on the training arcs, linearly screened."""

    pids: list[str]
    runs0: list[ArcRun]
    ar: list[stats.ArModel]
    sys0: Any
    eff_idx: dict[str, list[int]]
    struct_idx: dict[str, list[int]]
    all_eff: list[int]
    all_struct: list[int]
    ss_struct_nom: float
    ss_struct_only_nom: float
    where_before: dict[str, Any]
    att0: Attribution


@dataclass
class _Choice:
    """The selected effects at their nonlinear optimum, and the regression re-linearized there."""

    theta: Theta
    att: Attribution
    sysF: Any
    arF: list[stats.ArModel]
    refit: dict[str, Any] = field(default_factory=dict)
    second_test: dict[str, Any] = field(default_factory=dict)
    sigma_df: dict[str, np.ndarray] = field(default_factory=dict)
    nl_sel: dict[str, Any] = field(default_factory=dict)
    rival_theta: Theta | None = None       # an ambiguous verdict's second hypothesis, refitted alone


def diagnose(flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: DiagnosisConfig,
             simulate: Callable[..., Any] | None = None, progress: Callable[[str], None] | None = None,
             oracle: Mapping[str, Any] | None = None, keep_traces: bool = False) -> DiagnosisReport:
    """Run the whole diagnosis; returns the report (see docs/DIAGNOSIS.md for its fields)."""
    t_wall = time.perf_counter()
    d = Diagnoser(flight, model, library, cfg, simulate, progress)
    st = cfg.settings
    sc = _screen(d)
    ch = _choose(d, sc, st)
    base_cols = [i for n in ch.att.selected for i in sc.eff_idx[n]]
    remaining = structure_tests(ch.sysF, sc.struct_idx, base_cols, st.alpha)
    ss_struct_left = ch.sysF.fit(sc.all_struct, base_cols).ss_explained - len(sc.all_struct)
    denom = max(sc.ss_struct_nom, sc.ss_struct_only_nom, 1e-9)
    library_share = float(np.clip(1.0 - max(ss_struct_left, 0.0) / denom, 0.0, 1.0)) if ch.att.selected else 0.0
    v = verdict(ch.att, remaining, library_share, d.library, st)
    alternatives: dict[str, Any] = {}
    if v["kind"] == "ambiguous":
        v, alternatives = _alternatives(d, sc, ch, v)
    # ---- how far it shrinks (held-out)
    shrink = holdout_shrinkage(d, ch.theta, ch.arF) if d.holdout else None
    if v["kind"] == "ambiguous" and shrink is not None and ch.rival_theta is not None:
        v, shrink, alternatives = _held_out_decides(d, ch, v, shrink, alternatives, st)
    if v["kind"] in ("single", "pair"):
        v, shrink, alternatives = _unseparated(d, sc, ch, v, shrink, alternatives, st)
    v = _must_replicate(v, shrink, sc, d, st)
    floor_t = np.array([stationary_sd(m) * d.scale[d.fit_idx[c]] for c, m in enumerate(ch.arF)])
    misfit_train = misfit(d, d.train, d.run_all(d.train, ch.theta, [], "training corrected"), floor_t) \
        if v.get("kind") in ("single", "pair", "ambiguous") else None
    v = _lack_of_fit_check(v, misfit_train, st)
    boot = {} if alternatives else noise_bootstrap(d, ch.theta, ch.att.selected, ch.arF)
    fits = alternatives or {n: fit_entry(d, n, ch.theta, ch.att.sigma.get(n), ch.sigma_df.get(n), boot.get(n),
                                         ch.att.beta.get(n)) for n in ch.att.selected}
    v = beyond_prior_verdict(v, alternatives or {n: fit_entry(d, n, ch.theta, None) for n in ch.att.selected},
                             d.library)
    v = _beyond_prior_must_explain_all(v, remaining, library_share, st)
    oracle_shrink = None
    if oracle is not None and d.holdout:
        oracle_shrink = holdout_shrinkage(d, oracle_theta(d, oracle), ch.arF)
    which = {
        "ranking": [{"effect": r.name, "explained_share": r.share, "p": r.p_value, "p_holm": r.p_holm,
                     "linear_value": value_list(d, r.name, r.beta), "linear_sigma": list(map(float, r.sigma))}
                    for r in sc.att0.ranking],
        "selected": list(ch.att.selected),
        "fit": fits,
        "refit": ch.refit,
        "collinearity_with_best": ch.att.collinearity,
        "second_effect_test": ch.second_test,
        "nonlinear_selection": {k: v_ for k, v_ in ch.nl_sel.items() if not k.startswith("_")},
        "misfit_training": misfit_train,
        "library_share": library_share,
        "remaining_structure": [x for x in remaining if x["significant"]][:8],
    }
    report = DiagnosisReport(
        flight=FlightSummary(source=flight.source, epoch_utc=d.model["epoch_utc"], span_days=flight.t_end_s / 86400,
                             train_days=d.t_train_s / 86400, holdout_days=(d.t_hold_end_s - d.t_train_s) / 86400,
                             arcs_train=len(d.train), arcs_holdout=len(d.holdout),
                             arcs_available=list(d.arcs_available), arc_orbits=cfg.arc_orbits,
                             bin_s=cfg.bin_s, orbit_period_min=d.period_s / 60),
        noise={"ar_order": {d.fit_names[i]: m.order for i, m in enumerate(sc.ar)},
               "scale": {c: float(d.scale[CH[c]]) for c in CHANNELS}},
        where=sc.where_before, which=which, verdict=Verdict.from_mapping(v), shrinkage=shrink,
        oracle_shrinkage=oracle_shrink,
        cost=Cost(wall_s=time.perf_counter() - t_wall, simulator_calls=d.sims, member_steps=d.member_steps))
    if keep_traces:
        report.traces = traces(d, ch.theta)
        if shrink is not None:
            report.traces["series"] = shrink["_series"]
    for sh in (shrink, oracle_shrink):
        if sh is not None:
            sh.pop("_series", None)
    return report


def _screen(d: Diagnoser) -> _Screen:
    """Pass 0: nominal, every signature, on the training arcs; the noise models; "where" before any fit; the
    linear screening of the library."""
    pids = [p for _, p in d.param_ids()]
    runs0 = d.run_all(d.train, Theta(), pids, "signatures")
    arcs0, labels0, groups0, sgroups0 = d.make_arcs(d.train, runs0, d.fit_idx, pids, struct=True)
    ar = fit_noise_models(general_residuals(arcs0))
    sys0 = build_system(arcs0, ar, labels0)
    eff_idx = dict(groups0)
    all_struct = [i for g in sgroups0.values() for i in g]
    all_eff = list(range(len(pids)))
    att0 = select_effects(subsystem(sys0, all_eff), eff_idx, d.library, {}, d.cfg.settings)
    return _Screen(pids=pids, runs0=runs0, ar=ar, sys0=sys0, eff_idx=eff_idx, struct_idx=sgroups0, all_eff=all_eff,
                   all_struct=all_struct,
                   ss_struct_nom=sys0.fit(all_eff + all_struct).ss_explained - len(all_eff + all_struct),
                   ss_struct_only_nom=sys0.fit(all_struct).ss_explained - len(all_struct),
                   where_before=where_report(d, d.train, runs0), att0=att0)


def _choose(d: Diagnoser, sc: _Screen, st: Settings) -> _Choice:
    """The screening's leading candidates refitted alone, nonlinearly; the verdict comes from this comparison.
    No effect unless it selects one (the screening's own pick is only its ranking); then a second effect, kept
    only if the joint refit confirms it; the selected effects' values and intervals at the optimum."""
    att0 = sc.att0
    ch = _Choice(theta=Theta(), att=Attribution(att0.ranking, [], {}, {}, {}, [], att0.collinearity),
                 sysF=sc.sys0, arF=sc.ar)
    if any(r.p_holm < st.alpha for r in att0.ranking):
        ch.nl_sel = nonlinear_selection(d, att0.ranking, sc.ar, st, d.cfg.selection, sc.runs0)
    if not ch.nl_sel.get("best"):
        return ch
    _pair_test(d, sc, ch, st)
    sel = [ch.nl_sel["best"]]
    theta = ch.nl_sel["_thetas"][sel[0]].copy()
    theta, ch.refit, runs_fit = nonlinear_refit(d, theta, sel, sc.ar, bounds=key_bounds(d, sel, ch.nl_sel))
    ch.theta = theta
    ch.sysF, ch.arF = system_at(d, runs_fit, sc.runs0, sc.pids)
    if st.max_effects > 1:
        sel = _second_effect(d, sc, ch, sel, runs_fit, st)
    sysFe = subsystem(ch.sysF, sc.all_eff)
    rivals = [ch.nl_sel["rival"]] if ch.nl_sel.get("rival") and len(sel) == 1 else []
    att = Attribution(att0.ranking, sel, {}, {}, {}, rivals, att0.collinearity)
    if len(sel) == 2:
        # two effects whose signatures are (nearly) collinear on these data: their split is not determined
        rho = canonical_correlation(sysFe, sc.eff_idx[sel[0]], sc.eff_idx[sel[1]])
        att.collinearity[sel[1]] = rho
        if rho > st.pair_collinearity:
            att.ambiguous_with = [sel[1]] + [n for n in att.ambiguous_with if n != sel[1]]
    idx = [i for n in sel for i in sc.eff_idx[n]]
    joint = sysFe.fit(idx)
    sig_j, df_j = interval_sigma(joint, sysFe, idx, d)
    pos = 0
    for n in sel:
        k = len(sc.eff_idx[n])
        att.beta[n] = joint.beta[pos:pos + k]
        att.sigma[n] = sig_j[pos:pos + k]
        ch.sigma_df[n] = df_j[pos:pos + k]
        others = [i for m in sel if m != n for i in sc.eff_idx[m]]
        att.p_selected[n] = sysFe.fit(sc.eff_idx[n], others).p_value if len(sel) > 1 else \
            next(r.p_holm for r in att0.ranking if r.name == n)
        pos += k
    ch.att = att
    return ch


def _pair_test(d: Diagnoser, sc: _Screen, ch: _Choice, st: Settings) -> None:
    """The comparison's best and its closest collinear credible competitor (canonical correlation of their nominal
    signatures above ``pair_collinearity``), tested by ``hypothesis_test.bootstrap_pair_test``: a competitor the
    test does not reject is the rival ("ambiguous between X and Y"). The test only adds an ambiguity, it never
    names one of the two: its replicates are the model's own (its numerical resolution, no telemetry gaps), so the
    flight's gap carries model error they lack, and on development seeds the test rejected a true boom law (z = 4.7
    and 7.4) whose rival it accepted. Off with ``pair_test_replicates`` < 2; recorded in ``nl_sel["pair_test"]``."""
    n_rep = int(d.cfg.selection.pair_replicates)
    x = ch.nl_sel["best"]
    sys_e = subsystem(sc.sys0, sc.all_eff)
    y = collinear_competitor(d, ch.nl_sel, lambda n: canonical_correlation(sys_e, sc.eff_idx[x], sc.eff_idx[n]),
                             st.pair_collinearity) if n_rep >= 2 else None
    if y is None:
        return
    test = bootstrap_pair_test(d, x, y, ch.nl_sel["_thetas"], sc.ar, n_rep, st.alpha)
    ch.nl_sel["pair_test"] = test
    if not test[f"under_{y}"]["rejected"]:
        ch.nl_sel["rival"] = y


def _second_effect(d: Diagnoser, sc: _Screen, ch: _Choice, sel: list[str], runs_fit: list[ArcRun],
                   st: Settings) -> list[str]:
    """A second effect: tested on the residual at the refitted point, given the first (signatures of the others
    from the nominal pass: first order in the fitted parameters), kept only if the joint refit confirms it
    (``refit.confirm_second``); ``ch`` moves to the pair's optimum then. A proposal whose joint refit ends on its
    widened prior bound, or that the joint refit does not confirm, or whose addition does not improve the held-out
    arcs (``shrinkage.replication_between``: the step from the first effect's fit to the pair's, one-sided at
    ``replication_alpha``, as every named effect must), is not kept: the next one the residual test
    proposes is tried instead, at most ``second_tries`` proposals, each after the first at alpha / second_tries
    (two density-like signatures, say, whose linear test prefers the one whose nonlinear refit gains nothing).
    Returns the selection."""
    tried: list[str] = []
    base = [i for n in sel for i in sc.eff_idx[n]]
    base_alpha = st.alpha
    for _ in range(st.second_tries):
        groups = {n: g for n, g in sc.eff_idx.items() if n not in tried}
        attF = select_effects(subsystem(ch.sysF, sc.all_eff), groups, d.library, current_values(d, ch.theta),
                              Settings(**{**st.__dict__, "max_effects": 1}), base=base)
        extra = [n for n in attF.selected if n not in sel]
        if extra:
            share2 = next((r.share for r in attF.ranking if r.name == extra[0]), 0.0)
            if share2 < st.min_second_share:
                extra = []     # significant but negligible: what the first effect's refit leaves is noise-like
        if not extra:
            return sel
        sel2 = sel + extra[:1]
        theta2 = _theta_after(d, ch.theta, extra[:1], attF.beta)
        theta2, refit2, runs2 = nonlinear_refit(d, theta2, sel2, ch.arF, bounds=key_bounds(d, sel2, ch.nl_sel))
        sysF2, arF2 = system_at(d, runs2, sc.runs0, sc.pids)
        test = confirm_second(d, sel2, theta2, refit2, runs_fit, ch.arF, sysF2, sc.eff_idx, sc.all_eff, st)
        if test["kept"] and d.holdout:
            rep2 = replication_between(d, ch.theta, theta2, ch.arF)
            test = {**test, "held_out": rep2, "kept": _replicated({"replication": rep2}, st)}
        ch.second_test = {**test, "not_credible_before": list(tried)} if tried else test
        if test["kept"]:
            ch.theta, ch.refit, ch.sysF, ch.arF = theta2, refit2, sysF2, arF2
            return sel2
        tried.append(extra[0])
        # the next proposal is tested at alpha / second_tries (Bonferroni over the proposals tried)
        st = Settings(**{**st.__dict__, "alpha": base_alpha / st.second_tries})
    return sel


def _alternatives(d: Diagnoser, sc: _Screen, ch: _Choice, v: dict[str, Any]
                  ) -> tuple[dict[str, Any], dict[str, Any]]:
    """An "ambiguous between X and Y" verdict: each hypothesis alone, refitted from the nominal (the data fit
    either; the report gives both), the better one first by the comparison's own criterion (penalized cost after
    its own refit: ``_penalized``); ``ch`` moves to it."""
    alternatives: dict[str, Any] = {}
    for n in v["effects"]:
        if n in ch.nl_sel.get("_thetas", {}):
            t_alone = ch.nl_sel["_thetas"][n].copy()
        else:
            r0 = next(r for r in sc.att0.ranking if r.name == n)
            t_alone = _theta_after(d, Theta(), [n], {n: r0.beta})
        t_alone, rf, runs_alone = nonlinear_refit(d, t_alone, [n], sc.ar, bounds=key_bounds(d, [n], ch.nl_sel))
        sys_a, ar_a = system_at(d, runs_alone, sc.runs0, sc.pids)
        sys_ae = subsystem(sys_a, sc.all_eff)
        f_a = sys_ae.fit(sc.eff_idx[n])
        sig_a, df_a = interval_sigma(f_a, sys_ae, sc.eff_idx[n], d)
        boot = noise_bootstrap(d, t_alone, [n], ar_a).get(n)
        alternatives[n] = {**fit_entry(d, n, t_alone, sig_a, df_a, boot, f_a.beta), "refit": rf, "_theta": t_alone}
    order = sorted(v["effects"], key=lambda n: _penalized(d, n, alternatives[n], st_lr=d.cfg.settings.ambiguity_lr))
    v = {**v, "effects": order, "verdict": f"ambiguous between {order[0]} and {order[1]}"}
    ch.theta = alternatives[order[0]].pop("_theta")
    ch.rival_theta = alternatives[order[1]].pop("_theta")
    ch.att.selected = [order[0]]
    return v, {n: alternatives[n] for n in order}


def _replicated(shrink: Mapping[str, Any] | None, st: Settings) -> bool:
    """The correction improves the held-out arcs (one-sided out-of-sample likelihood ratio at replication_alpha)."""
    p = ((shrink or {}).get("replication") or {}).get("p_one_sided", math.nan)
    return bool(math.isfinite(p) and p < st.replication_alpha)


def held_out_choice(v: Mapping[str, Any], shrinks: Sequence[Mapping[str, Any] | None], st: Settings
                    ) -> tuple[int, dict[str, Any]] | None:
    """An "ambiguous between X and Y" that the held-out arcs resolve: ``shrinks`` holds each hypothesis's
    held-out figures (X's, Y's: each refitted alone on the training arcs). Where exactly one of them improves the
    held-out arcs (``_replicated``), the verdict is that one: (its index in ``v["effects"]``, "effect X"). The
    held-out arcs are data the training fit did not see, and a rival whose correction does not carry over to them
    is not an equally good explanation. None where both or neither do (neither: ``_must_replicate``)."""
    ok = [_replicated(sh, st) for sh in shrinks]
    if ok[0] == ok[1]:
        return None
    keep = 0 if ok[0] else 1
    name, other = v["effects"][keep], v["effects"][1 - keep]
    p_other = ((shrinks[1 - keep] or {}).get("replication") or {}).get("p_one_sided", math.nan)
    return keep, {"verdict": f"effect {name}", "kind": "single", "effects": [name],
                  "detail": f"ambiguous between {v['effects'][0]} and {v['effects'][1]} on the training arcs; only "
                            f"{name} improves the held-out arcs ({other}: one-sided p = {p_other:.2g})",
                  "rejected_verdict": v["verdict"]}


def _held_out_decides(d: Diagnoser, ch: _Choice, v: dict[str, Any], shrink: dict[str, Any],
                      alternatives: dict[str, Any], st: Settings
                      ) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """``held_out_choice`` on an ambiguous verdict: the second hypothesis tried on the held-out arcs too (``shrink``:
    the first's figures); ``ch`` moves to the one named."""
    assert ch.rival_theta is not None
    shrink2 = holdout_shrinkage(d, ch.rival_theta, ch.arF)
    choice = held_out_choice(v, [shrink, shrink2], st)
    if choice is None:
        return v, shrink, alternatives
    keep, v1 = choice
    if keep == 1:
        ch.theta, shrink = ch.rival_theta, shrink2
    name = v1["effects"][0]
    ch.att.selected = [name]
    ch.att.ambiguous_with = []
    return v1, shrink, {name: alternatives[name]}


def unseparated_sibling(name: str, library: Mapping[str, Effect], boom_span_m: float, st: Settings) -> str | None:
    """The library effect that a flight whose boom length spans ``boom_span_m`` cannot tell ``name`` from: another
    effect with the same ``separated_by`` manoeuvre, when the flight does not contain it (boom_steps: a span below
    ``one_boom_length_span_m``). None if there is none, or if the flight separates them."""
    tag = library[name].separated_by
    if not tag or (tag == "boom_steps" and boom_span_m >= st.one_boom_length_span_m):
        return None
    return next((n for n, e in library.items() if n != name and e.separated_by == tag), None)


def _boom_span_m(d: Diagnoser) -> float:
    """The range of the flight's boom length over the arcs the diagnosis fits and holds out (each arc's fitted
    window: from ``settle_s`` after its start to its end, every boom sample inside and the length in force at both
    ends), m. A boom moved once before the first fitted window is one boom length."""
    fd = d.flight
    t, L = np.asarray(fd.boom_t_s, dtype=float), np.asarray(fd.boom_length_m, dtype=float)
    if L.size == 0:
        return 0.0
    seen = []
    for a in list(d.train) + list(d.holdout):
        t0, t1 = a.t0_s + d.cfg.settle_s, a.t1_s
        if t1 <= t0:
            continue
        seen += [fd.boom_at(t0), fd.boom_at(t1)] + list(L[(t > t0) & (t < t1)])
    return float(max(seen) - min(seen)) if seen else 0.0


def _unseparated(d: Diagnoser, sc: _Screen, ch: _Choice, v: dict[str, Any], shrink: dict[str, Any] | None,
                 alternatives: dict[str, Any], st: Settings
                 ) -> tuple[dict[str, Any], dict[str, Any] | None, dict[str, Any]]:
    """A named effect the flight cannot tell from another library effect (``unseparated_sibling``) is not named
    alone. "effect X" becomes "ambiguous between X and Y", each refitted alone (``_alternatives``: the data's
    preference first), with the manoeuvre that separates them; in "effects X and Y" the member is flagged
    (``unseparated``: {member: its alternative}) and the pair stands, since refitting the other pairing is a
    second joint search. The held-out arcs fly the same boom length, so they cannot decide either."""
    span = _boom_span_m(d)
    sib = {n: unseparated_sibling(n, d.library, span, st) for n in v["effects"]}
    sib = {n: y for n, y in sib.items() if y is not None and y not in v["effects"]}
    if not sib:
        return v, shrink, alternatives
    why = (f"the flight holds one boom length (span {span:.2f} m < {st.one_boom_length_span_m:g} m), and the library's "
           f"boom-length laws are separated only by boom-length steps")
    if v["kind"] == "pair":
        x, y = next(iter(sib.items()))
        return ({**v, "unseparated": {x: y}, "verdict": f"{v['verdict']} (or {y} for {x})",
                 "separate_with": d.library[x].separate_with, "detail": why}, shrink, alternatives)
    x = v["effects"][0]
    y = sib[x]
    amb = {"verdict": f"ambiguous between {x} and {y}", "kind": "ambiguous", "effects": [x, y],
           "separate_with": d.library[x].separate_with, "detail": why,
           **({"rejected_verdict": v["rejected_verdict"]} if v.get("rejected_verdict") else {})}
    amb, alternatives = _alternatives(d, sc, ch, amb)
    shrink = holdout_shrinkage(d, ch.theta, ch.arF) if d.holdout else None
    return amb, shrink, alternatives


def _penalized(d: Diagnoser, name: str, alt: Mapping[str, Any], st_lr: float) -> float:
    """The nonlinear comparison's criterion for one refitted hypothesis: 2 cost + k ln n (BIC), plus the
    ambiguity gap for a fit beyond its prior (``selection``)."""
    rf = alt["refit"]
    e = d.library[name]
    return penalized_cost(rf.get("cost_end", math.inf), e.n_params, int(rf.get("n_residuals", 2)),
                          beyond_prior(alt, e) is not None, st_lr)


def _must_replicate(v: dict[str, Any], shrink: Mapping[str, Any] | None, sc: _Screen, d: Diagnoser,
                    st: Settings) -> dict[str, Any]:
    """A named effect must also improve the held-out arcs (``shrinkage.replication``: the out-of-sample
    likelihood ratio, one-sided at ``replication_alpha``). A correction fitted to noise, or to a part of an unmodelled effect that does
    not carry over, does not; the verdict is then the one without any effect: "no significant gap" if the
    structure tests at the nominal model find nothing, else "not explained by the library"."""
    if shrink is None or v.get("kind") not in ("single", "pair", "ambiguous"):
        return v
    rep = shrink.get("replication") or {}
    p = rep.get("p_one_sided", math.nan)
    if not math.isfinite(p) or p < st.replication_alpha:
        return v
    remaining0 = structure_tests(sc.sys0, sc.struct_idx, [], st.alpha)
    empty = Attribution(sc.att0.ranking, [], {}, {}, {}, [], {})
    v0 = verdict(empty, remaining0, 0.0, d.library, st)
    why = (f"the fitted {' and '.join(v.get('effects', []))} does not improve the held-out arcs (likelihood gain "
           f"{rep.get('gain', math.nan):.3g} for a correction of norm {rep.get('correction_norm', math.nan):.3g}, "
           f"one-sided p = {p:.2g})")
    return {**v0, "detail": f"{why}; {v0['detail']}" if v0.get("detail") else why,
            "partial_fit": list(v.get("effects", [])) if v0["kind"] == "not_explained" else None,
            "rejected_verdict": v["verdict"]}


def _beyond_prior_must_explain_all(v: dict[str, Any], remaining: Sequence[Mapping[str, Any]], library_share: float,
                                   st: Settings) -> dict[str, Any]:
    """An effect fitted beyond its prior is an extraordinary explanation: where significant structure is left
    (the structure tests at the fit, Holm over the groups), it must explain at least
    ``min_library_share_beyond_prior`` of the structured residual (an effect within its prior: ``min_library_share``).
    A flexible effect pushed past its prior to absorb an unmodelled one leaves a part it cannot follow; the
    verdict is then "not explained by the library", with the beyond-prior fit as a partial one."""
    if not v.get("beyond_prior"):
        return v
    left = [x["group"] for x in remaining if x["significant"]]
    if not left or library_share >= st.min_library_share_beyond_prior:
        return v
    fx = list(v.get("effects", []))
    marks = ", ".join(sorted(v["beyond_prior"]))
    return {"verdict": "not explained by the library", "kind": "not_explained", "where": left[:6],
            "detail": f"the best fit takes {marks} beyond {'its' if len(v['beyond_prior']) == 1 else 'their'} prior "
                      f"({v.get('prior_detail', '')}) and explains only {100 * library_share:.0f}% of the structured "
                      f"residual (beyond a prior: at least {100 * st.min_library_share_beyond_prior:.0f}%); "
                      f"structure is left in {', '.join(left[:4])}",
            "partial_fit": fx, "rejected_verdict": v["verdict"]}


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
