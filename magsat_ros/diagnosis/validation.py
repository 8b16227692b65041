"""Blind validation of the diagnoser on flights whose effect is withheld (`magsat validate-diagnosis`).

Cases (``make_cases``, all drawn from one seed): nulls (>= 1/6 of the cases), single library effects, pairs of
library effects, and effects outside the library. Every case draws its own epoch (uniform over the mission,
``MISSION_EPOCHS``) and span (uniform in ``span_days``, default 1-5 days). A single effect's magnitude is drawn
log-uniformly between ``AMPLITUDE_RANGE`` fractions of its prior half-width from the nominal (SNR scales with the
magnitude, so this is log-uniform in SNR), up to 1.5 times the prior's edge (beyond the prior: the diagnoser must
say so); model-form effects are switched fully on. Pairs draw each magnitude log-uniformly in ``PAIR_RANGE``.
Out-of-library effects (``OUT_OF_LIBRARY``) are physics the core has but the library does not name: a thermal
bend of the trim boom, an IR scanner Sun interference once per orbit, products of inertia Iyz and Ixy, errors of
the moments of inertia Izz and Iyy, a solar-pressure centre-of-pressure offset across the boom axis instead
of along z, and time-varying effects realized as scheduled faults (``core.faults``): a pitch-gyro bias drifting
linearly, an IR pitch bias appearing part-way through the training days, a wheel bearing friction appearing
part-way through. Each case: ``flight.generate_flight`` -> bag -> ``bagio.read_flight_bag`` -> ``diagnose``
blind; the manifest is read only afterwards, for scoring and for the oracle (the same held-out arcs simulated
with the true effect).

SNR of a case (per 60 s bin, noise units, fit channels together): sqrt(b^2 - o^2) with b the held-out RMS of
flight - nominal and o that of flight - oracle, both in units of the noise floor; for an out-of-library effect
(no oracle) sqrt(b^2 - 1).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..core.errors import MagsatError
from .bagio import read_flight_bag, write_flight_bag
from .effects import Effect, load_effects, load_settings, nominal_params
from .flight import generate_flight
from .flightdata import FlightData
from .pipeline import DiagnosisConfig, diagnose

__all__ = ["make_cases", "run_case", "score", "validate", "OUT_OF_LIBRARY", "SMOKE_CASES", "DEV_SEED",
           "DEV_SEEDS", "HELD_OUT_SEED", "read_results"]

#: the seeds the rules were developed on (9001, 7703, 4409, 6113 and 8231 were held-out sweeps of earlier rules; after
#: their figures were reported their cases were used to develop the rules), and the seed of the held-out sweep whose
#: figures are reported
DEV_SEED = 2
DEV_SEEDS = (2, 9001, 7703, 4409, 6113, 8231)
HELD_OUT_SEED = 5297
#: single-effect magnitude: log-uniform between these fractions of the prior half-width (1.5 = beyond the prior)
AMPLITUDE_RANGE = (0.02, 1.5)
#: each effect of a pair: log-uniform in these fractions of its prior half-width
PAIR_RANGE = (0.2, 1.0)
#: epochs are drawn uniformly in this window (Magsat's mission: November 1979 to May 1980)
MISSION_EPOCHS = ("1979-11-02T00:00:00", "1980-05-31T00:00:00")
#: out-of-library effects: label -> truth overrides (keys of config/magsat.yaml the library does not fit) and
#: optional "faults" (core.faults entries; times as fractions of the case's span, resolved in ``_ool_truth``)
OUT_OF_LIBRARY: dict[str, dict[str, Any]] = {
    # a thermal bend of the trim boom (sim/thermal_boom.py: centre-of-pressure shift 0.2 m per unit across-boom
    # Sun, lag 600 s) and a Sun spike in the IR scanner's roll/pitch once per orbit (0.5 / 1 deg, 120 s)
    "ool_thermal_boom_bend": {"boom_thermal_bend_cp_shift_m": 0.2},
    "ool_ir_sun_interference": {"ir_sun_interference_roll_deg": 0.5, "ir_sun_interference_pitch_deg": 1.0},
    "ool_inertia_Iyz": {"inertia_Iyz_kg_m2": 1.5},
    "ool_inertia_Izz": {"inertia_Izz_kg_m2": 309.0},
    "ool_inertia_Ixy": {"inertia_Ixy_kg_m2": 1.5},
    # a moment of inertia other than Izz (a mass property that is not a product of inertia): Iyy +5% (an Ixx
    # error of +15% was tried and is invisible in these data, SNR 0.16: the roll-yaw nutation is averaged out)
    "ool_inertia_Iyy": {"inertia_Iyy_kg_m2": 318.6},
    # solar pressure with its centre of pressure offset along the boom axis x instead of z (the library's srp
    # switch has the z offset of config/magsat.yaml)
    "ool_srp_cp_offset_x": {"srp_enabled": True, "srp_cp_offset_x_m": 0.15, "srp_cp_offset_z_m": 0.0},
    # time-varying effects: a gyro bias ramp from 0 to 0.004 deg/s over the span, an IR pitch bias of 0.15 deg
    # from 30% of the span on, a Coulomb wheel friction of 1.5e-4 N m from 30% of the span on
    "ool_gyro_bias_drift": {"faults": [{"fault": "gyro_drift", "at_fraction": 0.0, "total_deg_s": 0.004}]},
    "ool_ir_pitch_bias_step": {"faults": [{"fault": "ir_bias", "at_fraction": 0.3, "pitch_deg": 0.15}]},
    "ool_wheel_friction_step": {"faults": [{"fault": "wheel_friction_rise", "at_fraction": 0.3,
                                            "coulomb_Nm": 1.5e-4}]},
}
#: the fixed subset the test suite runs (label, truth overrides, seed)
SMOKE_CASES: tuple[tuple[str, dict[str, Any], int], ...] = (
    ("none", {}, 101),
    ("superrotation", {"atmosphere_superrotation_scale": 1.0}, 102),
    ("ir_pitch_bias", {"ir_pitch_bias_deg": 0.2}, 103),
    ("ool_inertia_Iyz", OUT_OF_LIBRARY["ool_inertia_Iyz"], 104),
    ("gyro_bias", {"gyro_bias_deg_s": 0.0008}, 105),
    ("ool_thermal_boom_bend", OUT_OF_LIBRARY["ool_thermal_boom_bend"], 106),
    ("ool_ir_sun_interference", OUT_OF_LIBRARY["ool_ir_sun_interference"], 107),
)


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _single(eff: Effect, frac: float, rng: np.random.Generator) -> dict[str, Any]:
    """The effect at ``frac`` of its prior half-width from the nominal (random key and side), within the limits."""
    if eff.kind == "model_form":
        return dict(eff.switch)
    from .model import _limits
    k = eff.keys[int(rng.integers(len(eff.keys)))]
    lo, hi = k.prior
    up = hi - k.nominal
    down = k.nominal - lo
    sign = 1.0 if (down <= 0 or (up > 0 and rng.random() < 0.5)) else -1.0
    span = up if sign > 0 else down
    lim = _limits(k.key)
    return {k.key: float(np.clip(k.nominal + sign * frac * span, lim[0], lim[1]))}


def _ool_truth(label: str, days: float) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Truth overrides and fault schedule of an out-of-library case over a span of ``days``."""
    spec = dict(OUT_OF_LIBRARY[label])
    faults = []
    for f in spec.pop("faults", []):
        f = dict(f)
        at = float(f.pop("at_fraction")) * days * 86400.0
        if "total_deg_s" in f:                      # a ramp reaching total_deg_s at the end of the span
            f["rate_deg_s_per_s"] = float(f.pop("total_deg_s")) / max(days * 86400.0 - at, 1.0)
        faults.append({**f, "at": round(at, 3)})
    return spec, faults


def make_cases(n: int, seed: int, library: Mapping[str, Effect],
               span_days: tuple[float, float] = (1.0, 5.0)) -> list[dict[str, Any]]:
    """n cases: about 20% nulls, 15% out of library, 10% pairs, the rest single effects (see the module doc)."""
    rng = np.random.default_rng(seed)
    n_null = max(1, round(0.2 * n))
    n_ool = 0 if n < 5 else max(1, round(0.15 * n))
    n_pair = 0 if n < 8 else max(1, round(0.1 * n))
    n_single = max(n - n_null - n_ool - n_pair, 0)
    cases: list[dict[str, Any]] = []
    names = list(library)
    order = list(rng.permutation(names))
    for i in range(n_single):
        e = str(order[i % len(order)])
        if i % len(order) == len(order) - 1:
            order = list(rng.permutation(names))
        a = _log_uniform(rng, *AMPLITUDE_RANGE) if library[e].kind == "parameter" else 1.0
        cases.append({"label": e, "truth": _single(library[e], a, rng), "effects": [e],
                      "kind": "single", "amplitude_fraction": a})
    for i in range(n_pair):
        a, b = (str(x) for x in rng.choice(names, size=2, replace=False))
        fa, fb = _log_uniform(rng, *PAIR_RANGE), _log_uniform(rng, *PAIR_RANGE)
        t = {**_single(library[a], fa, rng), **_single(library[b], fb, rng)}
        cases.append({"label": f"{a}+{b}", "truth": t, "effects": [a, b], "kind": "pair",
                      "amplitude_fraction": [fa, fb]})
    ool = list(rng.permutation(list(OUT_OF_LIBRARY)))
    for i in range(n_ool):
        cases.append({"label": str(ool[i % len(ool)]), "effects": [], "kind": "out_of_library"})
    for i in range(n_null):
        cases.append({"label": "none", "truth": {}, "effects": [], "kind": "null"})
    perm = rng.permutation(len(cases))
    out = [cases[i] for i in perm][:n]
    e0, e1 = (datetime.fromisoformat(x) for x in MISSION_EPOCHS)
    for i, c in enumerate(out):
        c["seed"] = int(seed * 1000 + i)
        c["days"] = round(float(rng.uniform(*span_days)), 3)
        ep = e0 + timedelta(seconds=float(rng.uniform(0.0, (e1 - e0).total_seconds())))
        c["epoch_utc"] = ep.replace(microsecond=0).isoformat()
        if c["kind"] == "out_of_library":
            c["truth"], c["faults"] = _ool_truth(c["label"], c["days"])
    return out


def run_case(case: Mapping[str, Any], days: float, cfg: DiagnosisConfig, library: Mapping[str, Effect],
             workdir: Path, experiments: bool = False) -> dict[str, Any]:
    """Generate the flight, write and re-read it as a bag, diagnose blind, then score against the truth.

    The case's own ``days`` and ``epoch_utc`` (``make_cases``) take precedence over ``days`` and the model's epoch.
    ``experiments``: an "ambiguous between X and Y" verdict is followed up as a user would (``_follow_up``).
    """
    t0 = time.perf_counter()
    days = float(case.get("days", days))
    fd, man = generate_flight(case["truth"], days, epoch_utc=case.get("epoch_utc"), seed=int(case["seed"]),
                              faults=case.get("faults"))
    bag = workdir / f"case_{case['seed']}"
    if bag.exists():
        shutil.rmtree(bag)
    write_flight_bag(fd, bag)
    blind = read_flight_bag(bag)
    oracle = case["truth"] if case["kind"] in ("single", "pair") else None
    model = nominal_params()
    if case.get("epoch_utc"):
        model = model.replace(epoch_utc=case["epoch_utc"])
    rep = diagnose(blind, model, library, cfg, oracle=oracle)
    shutil.rmtree(bag, ignore_errors=True)
    v = rep.verdict
    sel = rep.which["selected"]
    pred = _predicted(rep)
    sh = rep.shrinkage or {}
    osh = rep.oracle_shrinkage or {}
    b = sh.get("all", {}).get("rms_before_noise_units", float("nan"))
    o = osh.get("all", {}).get("rms_after_noise_units", float("nan")) if osh else 1.0
    snr = math.sqrt(max(b * b - o * o, 0.0)) if math.isfinite(b) and math.isfinite(o) else float("nan")
    res: dict[str, Any] = {
        "label": case["label"], "kind": case["kind"], "truth": case["truth"], "seed": case["seed"],
        "days": days, "epoch_utc": case.get("epoch_utc"), "amplitude_fraction": case.get("amplitude_fraction"),
        "verdict": v.verdict, "verdict_kind": v.kind, "named": list(v.effects),
        "beyond_prior": sorted(v.beyond_prior or {}), "unseparated": dict(v.unseparated or {}),
        "predicted": pred, "selected": sel, "snr": snr,
        "shrinkage": sh.get("all", {}).get("gap_closed_share", float("nan")),
        "oracle_shrinkage": osh.get("all", {}).get("gap_closed_share", float("nan")) if osh else float("nan"),
        "rms_after_noise_units": sh.get("all", {}).get("rms_after_noise_units", float("nan")),
        "oracle_rms_after_noise_units": o if osh else float("nan"),
        "wall_s": time.perf_counter() - t0,
    }
    # parameter error and 90% interval coverage for the true effect, when it was fitted
    errs = []
    for name in case["effects"]:
        fit = rep.fits.get(name)
        eff = library[name]
        if fit is None or eff.kind != "parameter":
            continue
        for p, val, ci, sg in zip(fit["params"], fit["value"], fit["ci90"], fit["sigma"]):
            if p in case["truth"]:
                tv = float(case["truth"][p])
                lo, hi = eff.priors[[k.key for k in eff.keys].index(p)]
                errs.append({"param": p, "true": tv, "fitted": float(val), "error": float(val) - tv,
                             "error_over_prior_width": (float(val) - tv) / (hi - lo),
                             "sigma": float(sg), "ci90": [float(ci[0]), float(ci[1])],
                             "covered": bool(ci[0] <= tv <= ci[1])})
    res["param_errors"] = errs
    res["decision"] = _decision_inputs(rep)
    if experiments and v.kind == "ambiguous":
        try:
            res["experiment"] = _follow_up(case, rep, blind, model, cfg, library, workdir)
        except MagsatError as e:      # the case's own result stands; the follow-up records why it could not run
            res["experiment"] = {"error": str(e)}
    return res


def _predicted(rep: Any) -> str:
    """The label a report's verdict is scored as: "none", "not explained", or its (first) effect."""
    v = rep.verdict
    if v.kind == "none":
        return "none"
    if v.kind == "not_explained":
        return "not explained"
    return str((v.effects or rep.which["selected"])[0])


#: the follow-up flight's noise seed: the case's seed plus this (a flight the diagnosis has not seen)
FOLLOW_UP_SEED_OFFSET = 500_000_000


def _follow_up(case: Mapping[str, Any], rep: Any, blind: FlightData, model: Any, cfg: DiagnosisConfig,
               library: Mapping[str, Effect], workdir: Path) -> dict[str, Any]:
    """The experiment the diagnoser proposes for an ambiguous verdict (``experiment.design_experiment``, as
    ``magsat diagnose --propose-experiment``), flown with the case's truth from the end of its flight
    (``generate_flight`` with the plan's commands and the flight's other power-on commands, a new noise seed),
    and diagnosed blind with the whole library (as ``magsat flight --commands-script`` then ``magsat diagnose``).
    Returns the plan, its predicted separation and the new verdict (``predicted`` as in the case results)."""
    from .experiment import design_for_report
    from .experiment_text import design_json
    from .flight import with_default_commands
    des = design_for_report(rep, blind, model, library, cfg)
    hx, hy = des["hypotheses"]
    js = design_json(des)
    best = des["plans"][0]
    out: dict[str, Any] = {"hypotheses": [hx.name, hy.name], "plan": best.name,
                           "commands": [[float(t), n, v] for t, n, v in best.commands],
                           "predicted_separation": float(best.separation["min"]), "resolvable": js["resolvable"],
                           "days": float(des["days"]), "epoch_utc": des["epoch_utc"]}
    if not js["resolvable"]:
        return out
    m2 = model.replace(epoch_utc=des["epoch_utc"])
    fd2, _ = generate_flight(case["truth"], float(des["days"]), epoch_utc=des["epoch_utc"],
                             seed=int(case["seed"]) + FOLLOW_UP_SEED_OFFSET,
                             commands=with_default_commands(m2, list(best.commands)), faults=case.get("faults"))
    bag = workdir / f"case_{case['seed']}_experiment"
    if bag.exists():
        shutil.rmtree(bag)
    write_flight_bag(fd2, bag)
    rep2 = diagnose(read_flight_bag(bag), m2, library, cfg)
    shutil.rmtree(bag, ignore_errors=True)
    v2 = rep2.verdict
    out.update(verdict=v2.verdict, verdict_kind=v2.kind, named=list(v2.effects), predicted=_predicted(rep2))
    return out


def _decision_inputs(rep: Any) -> dict[str, Any]:
    """What every rule of the verdict saw: the nonlinear comparison's table, the second-effect test, the training
    misfit, the structure left and the verdict a later rule replaced (studying a rule needs no re-run)."""
    w = rep.which
    nl = w.get("nonlinear_selection") or {}
    keep = ("effect", "k", "value", "cost", "lr_vs_nominal", "lr_crit", "significant", "penalized_cost", "widened",
            "beyond_prior", "credible", "arc_costs", "vuong_z_vs_best")
    mf = w.get("misfit_training") or {}
    v = rep.verdict
    return {
        "cost_nominal": nl.get("cost_nominal"), "n_residuals": nl.get("n_residuals"),
        "candidates": [{k: c.get(k) for k in keep} for c in nl.get("candidates", [])],
        "best": nl.get("best"), "rival": nl.get("rival"), "pair_test": nl.get("pair_test"),
        "ranking": [{"effect": r["effect"], "share": r["explained_share"], "p_holm": r["p_holm"]}
                    for r in w.get("ranking", [])[:6]],
        "second_effect_test": w.get("second_effect_test") or {},
        "misfit_rms_over_reference": mf.get("rms_over_reference"),
        "library_share": w.get("library_share"),
        "remaining_structure": [{"group": x["group"], "p_holm": x["p_holm"], "share": x["share"]}
                                for x in w.get("remaining_structure", [])],
        "replication": (rep.shrinkage or {}).get("replication"),
        "rejected_verdict": v.rejected_verdict,
    }


def score(results: Sequence[Mapping[str, Any]], library: Mapping[str, Effect],
          snr_edges: Sequence[float] = (0.0, 0.5, 2.0, math.inf), truth_fit_max: float | None = None
          ) -> dict[str, Any]:
    """Confusion matrix, top-1 by SNR, false positives, out-of-library flagging, parameters, shrinkage/oracle.

    ``truth_fit_max`` (noise-floor units; default the diagnosis setting ``misfit_max``): a case whose oracle, the
    diagnoser's own model run with the true values, leaves a larger RMS on the held-out arcs is one the model
    cannot follow even knowing the truth; top-1 at SNR >= 2 is also given without those cases (the figure the
    targets use stays the one over all cases)."""
    if truth_fit_max is None:
        truth_fit_max = float(load_settings().get("misfit_max", 1.5))
    labels = list(library) + ["none", "not explained"] + (["error"] if any(r["predicted"] == "error"
                                                                          for r in results) else [])
    conf = {t: {p: 0 for p in labels} for t in labels}
    for r in results:
        t = r["label"] if r["kind"] == "single" else ("none" if r["kind"] == "null" else
                                                        "not explained" if r["kind"] == "out_of_library" else None)
        if t is None:
            continue
        p = r["predicted"] if r["predicted"] in labels else "not explained"
        conf[t][p] += 1
    singles = [r for r in results if r["kind"] == "single"]
    by_snr = []
    for lo, hi in zip(snr_edges[:-1], snr_edges[1:]):
        sel = [r for r in singles if lo <= (r["snr"] if math.isfinite(r["snr"]) else 0.0) < hi]
        ok = sum(1 for r in sel if r["predicted"] == r["label"])
        by_snr.append({"snr_range": [lo, hi], "cases": len(sel), "top1_correct": ok,
                       "top1_accuracy": ok / len(sel) if sel else float("nan")})
    hi_snr = [r for r in singles if math.isfinite(r["snr"]) and r["snr"] >= 2.0]
    def truth_fits(r: Mapping[str, Any]) -> bool:
        return bool(r.get("oracle_rms_after_noise_units", math.nan) <= truth_fit_max)
    fitting = [r for r in hi_snr if truth_fits(r)]

    def named(r: Mapping[str, Any]) -> bool:
        """The truth is the verdict's effect, or one of the two of an "ambiguous between X and Y" verdict."""
        v = str(r["verdict"])
        if v.startswith("ambiguous between "):
            return r["label"] in v[len("ambiguous between "):].split(" and ")
        return r["predicted"] == r["label"]
    nulls = [r for r in results if r["kind"] == "null"]
    ool = [r for r in results if r["kind"] == "out_of_library"]
    pairs = [r for r in results if r["kind"] == "pair"]
    perrs = [e for r in results for e in r.get("param_errors", [])]
    ratios = [r["shrinkage"] / r["oracle_shrinkage"] for r in results
              if r["kind"] in ("single", "pair") and r["predicted"] not in ("none", "not explained")
              and math.isfinite(r.get("shrinkage", math.nan)) and math.isfinite(r.get("oracle_shrinkage", math.nan))
              and r["oracle_shrinkage"] > 0.05]
    return {
        "cases": len(results),
        "confusion": {"labels": labels, "matrix": conf},
        "top1_by_snr": by_snr,
        "top1_at_snr_ge_2": (sum(1 for r in hi_snr if r["predicted"] == r["label"]) / len(hi_snr)) if hi_snr else
        float("nan"),
        "truth_does_not_fit_at_snr_ge_2": sorted(int(r["seed"]) for r in hi_snr if not truth_fits(r)),
        "top1_at_snr_ge_2_where_truth_fits": (sum(1 for r in fitting if r["predicted"] == r["label"])
                                              / len(fitting)) if fitting else float("nan"),
        "named_or_ambiguous_at_snr_ge_2": (sum(1 for r in hi_snr if named(r)) / len(hi_snr)) if hi_snr else
        float("nan"),
        "false_positive_rate": (sum(1 for r in nulls if r["predicted"] != "none") / len(nulls)) if nulls else
        float("nan"),
        "out_of_library_flagged": (sum(1 for r in ool if r["predicted"] == "not explained") / len(ool)) if ool else
        float("nan"),
        "pairs_both_found": (sum(1 for r in pairs if set(r["selected"]) == set(r["label"].split("+"))) / len(pairs))
        if pairs else float("nan"),
        "param_error_over_prior_width_median": float(np.median([abs(e["error_over_prior_width"]) for e in perrs]))
        if perrs else float("nan"),
        "interval_coverage_90": (sum(1 for e in perrs if e["covered"]) / len(perrs)) if perrs else float("nan"),
        "shrinkage_over_oracle_median": float(np.median(ratios)) if ratios else float("nan"),
        "confidently_wrong": (sum(1 for r in results if _confidently_wrong(r)) / len(results)) if results else
        float("nan"),
        "confidently_wrong_cases": sum(1 for r in results if _confidently_wrong(r)),
        **_follow_up_figures(results, hi_snr),
        "beyond_prior_verdicts": sum(1 for r in results if r.get("beyond_prior")),
        "counts": {"null": len(nulls), "single": len(singles), "pair": len(pairs), "out_of_library": len(ool)},
    }


def _follow_up_figures(results: Sequence[Mapping[str, Any]], hi_snr: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """With follow-up experiments (``validate(experiments=True)``): of the single- and pair-effect cases whose
    verdict was ambiguous, how many the proposed experiment resolved to a truth effect ("effect X", X in the
    truth), left ambiguous, or turned into another verdict; and top-1 at SNR >= 2 with each followed-up case
    scored by its new verdict. {} when no case was followed up."""
    fu = [r for r in results if r.get("experiment") and r["kind"] in ("single", "pair")]
    if not fu:
        return {}

    def truth(r: Mapping[str, Any]) -> set[str]:
        return set(str(r["label"]).split("+"))
    done = [r for r in fu if "verdict_kind" in r["experiment"]]
    resolved = [r for r in done if r["experiment"]["verdict_kind"] == "single"
                and r["experiment"]["predicted"] in truth(r)]
    still = [r for r in done if r["experiment"]["verdict_kind"] == "ambiguous"]

    def pred(r: Mapping[str, Any]) -> str:
        e = r.get("experiment") or {}
        return str(e["predicted"]) if "predicted" in e and e.get("verdict_kind") != "ambiguous" else str(r["predicted"])
    return {"follow_up": {"ambiguous_cases": len(fu), "experiment_resolvable": len(done),
                          "resolved_to_truth": len(resolved), "still_ambiguous": len(still),
                          "other_verdict": len(done) - len(resolved) - len(still),
                          "wrong_after_experiment": sum(1 for r in done if r["experiment"]["verdict_kind"] == "single"
                                                        and r["experiment"]["predicted"] not in truth(r))},
            "top1_at_snr_ge_2_after_experiment": (sum(1 for r in hi_snr if pred(r) == r["label"]) / len(hi_snr))
            if hi_snr else float("nan")}


def _confidently_wrong(r: Mapping[str, Any]) -> bool:
    """A named effect ("effect X" / "effects X and Y", no ambiguity flag) that is not in the truth. A pair's member
    flagged as not separated from another effect on this flight (``unseparated``) is not named with confidence."""
    if r.get("verdict_kind") not in ("single", "pair"):
        return False
    truth = set(r["label"].split("+")) if r["kind"] in ("single", "pair") else set()
    flagged = r.get("unseparated") or {}
    return any(n not in truth for n in r.get("named", []) if n not in flagged)


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """The per-case results written so far (one JSON object a line); a truncated last line is skipped."""
    out = []
    p = Path(path)
    if not p.exists():
        return out
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def _run_one(case: Mapping[str, Any], days: float, experiments: bool = False) -> dict[str, Any]:
    """One case in a fresh temporary directory (a worker process' entry point). A case whose diagnosis refuses
    its data (``MagsatError``) is a result too: verdict "error: ...", scored as a miss, and the sweep goes on."""
    lib = load_effects()
    cfg = DiagnosisConfig.from_mapping(load_settings())
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="magsat_validate_") as tmp:
        try:
            return run_case(case, days, cfg, lib, Path(tmp), experiments)
        except MagsatError as e:
            return {"label": case["label"], "kind": case["kind"], "truth": case["truth"], "seed": case["seed"],
                    "days": float(case.get("days", days)), "epoch_utc": case.get("epoch_utc"),
                    "amplitude_fraction": case.get("amplitude_fraction"), "verdict": f"error: {e}",
                    "verdict_kind": "error", "named": [], "beyond_prior": [], "predicted": "error", "selected": [],
                    "snr": math.nan, "shrinkage": math.nan, "oracle_shrinkage": math.nan,
                    "rms_after_noise_units": math.nan, "oracle_rms_after_noise_units": math.nan,
                    "wall_s": time.perf_counter() - t0, "param_errors": []}


def _json_line(r: Mapping[str, Any]) -> str:
    def conv(o: Any) -> Any:
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        return str(o)
    return json.dumps(r, default=conv)


def validate(n_cases: int, seed: int, days: float | None = None, cases: Sequence[Mapping[str, Any]] | None = None,
             progress: Callable[[str], None] | None = None, span_days: tuple[float, float] = (1.0, 5.0),
             jobs: int = 1, out: str | Path | None = None, experiments: bool = False) -> dict[str, Any]:
    """Run the cases (``days`` fixes every span; else each case's own from ``span_days``), ``jobs`` in parallel;
    ``experiments``: each ambiguous verdict followed up with the experiment it proposes (``run_case``).

    With ``out``, each result is appended to that JSON-lines file as it completes, and cases already in it (same
    seed) are not run again: an interrupted sweep resumes, and its partial results are usable (``read_results``).
    """
    lib = load_effects()
    todo = list(cases) if cases is not None else make_cases(n_cases, seed, lib, span_days)
    if days is not None:
        for c in todo:
            c["days"] = float(days)
    done = {int(r["seed"]): r for r in read_results(out)} if out is not None else {}
    results = [done[int(c["seed"])] for c in todo if int(c["seed"]) in done]
    pending = [c for c in todo if int(c["seed"]) not in done]
    t0 = time.perf_counter()
    fh = open(out, "a", encoding="utf-8") if out is not None else None

    def finish(r: dict[str, Any]) -> None:
        results.append(r)
        if fh is not None:
            fh.write(_json_line(r) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        if progress:
            progress(f"case {len(results)}/{len(todo)} {r['label']} ({r['days']:.2f} d): {r['verdict']} "
                     f"(SNR {r['snr']:.2g}, {r['wall_s']:.0f} s)")
    try:
        if jobs <= 1 or len(pending) <= 1:
            for c in pending:
                finish(_run_one(c, float(c.get("days", 0.75)), experiments))
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed
            with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
                futs = [ex.submit(_run_one, c, float(c.get("days", 0.75)), experiments) for c in pending]
                for f in as_completed(futs):
                    finish(f.result())
    finally:
        if fh is not None:
            fh.close()
    order = {int(c["seed"]): i for i, c in enumerate(todo)}
    results.sort(key=lambda r: order.get(int(r["seed"]), 0))
    rep = score(results, lib)
    rep["days_per_case"] = float(days) if days is not None else list(span_days)
    rep["seed"] = seed
    rep["wall_s"] = time.perf_counter() - t0
    rep["results"] = results
    return rep
