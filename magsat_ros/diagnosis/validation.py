"""Blind validation of the diagnoser on flights whose effect is withheld (`magsat validate-diagnosis`).

Cases (``make_cases``): at least 25% nulls; every library effect at several amplitudes (fractions of its prior
half-width; model-form effects switched fully on); pairs; and effects outside the library, made from physics the
core has but the library does not name (a thermal bend of the trim boom, an IR scanner Sun interference once per
orbit, products of inertia Iyz and Ixy, a 3% error of the yaw moment of inertia). Each case: ``flight.generate_flight`` -> bag ->
``bagio.read_flight_bag`` -> ``diagnose`` blind; the manifest is read only afterwards, for scoring and for the
oracle (the same held-out arcs simulated with the true effect).

SNR of a case (per 60 s bin, noise units, fit channels together): sqrt(b^2 - o^2) with b the held-out RMS of
flight - nominal and o that of flight - oracle, both in units of the noise floor; for an out-of-library effect
(no oracle) sqrt(b^2 - 1).
"""
from __future__ import annotations

import math
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .bagio import read_flight_bag, write_flight_bag
from .effects import Effect, load_effects, load_settings, nominal_params
from .flight import generate_flight
from .pipeline import DiagnosisConfig, diagnose

__all__ = ["make_cases", "run_case", "score", "validate", "OUT_OF_LIBRARY", "AMPLITUDES", "SMOKE_CASES"]

#: fractions of an effect's prior half-width (from its nominal) used for single-effect cases
AMPLITUDES = (0.05, 0.25, 1.0)
#: out-of-library effects: label -> truth overrides (keys of config/magsat.yaml the library does not fit): the
#: issue's thermal boom bend and IR Sun interference, and mass-property errors the library has no switch for
#: (products of inertia other than Ixz, a 3% yaw moment error)
OUT_OF_LIBRARY: dict[str, dict[str, Any]] = {
    # the examples, truth-only physics the library has no switch for: a thermal bend of the trim boom
    # (sim/thermal_boom.py: centre-of-pressure shift 0.2 m per unit across-boom Sun, lag 600 s) and a Sun spike
    # in the IR scanner's roll/pitch once per orbit (flight.sun_interference_faults: 0.5 / 1 deg, 120 s)
    "ool_thermal_boom_bend": {"boom_thermal_bend_cp_shift_m": 0.2},
    "ool_ir_sun_interference": {"ir_sun_interference_roll_deg": 0.5, "ir_sun_interference_pitch_deg": 1.0},
    "ool_inertia_Iyz": {"inertia_Iyz_kg_m2": 1.5},
    "ool_inertia_Izz": {"inertia_Izz_kg_m2": 309.0},
    "ool_inertia_Ixy": {"inertia_Ixy_kg_m2": 1.5},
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


def _single(eff: Effect, frac: float, rng: np.random.Generator) -> dict[str, Any]:
    if eff.kind == "model_form":
        return dict(eff.switch)
    k = eff.keys[int(rng.integers(len(eff.keys)))]
    lo, hi = k.prior
    up = hi - k.nominal
    down = k.nominal - lo
    sign = 1.0 if (up >= down or rng.random() < 0.5) and up > 0 else -1.0
    span = up if sign > 0 else down
    return {k.key: float(k.nominal + sign * frac * span)}


def make_cases(n: int, seed: int, library: Mapping[str, Effect]) -> list[dict[str, Any]]:
    """n cases: >= 25% nulls, singles over the library x amplitudes, pairs, >= 2 out-of-library (if n >= 8)."""
    rng = np.random.default_rng(seed)
    n_null = max(1, math.ceil(0.25 * n)) + (1 if n >= 12 else 0)
    n_ool = 0 if n < 6 else max(2, round(0.12 * n))
    n_pair = 0 if n < 10 else max(1, round(0.1 * n))
    n_single = max(n - n_null - n_ool - n_pair, 0)
    cases: list[dict[str, Any]] = []
    names = list(library)
    # every effect once (amplitudes interleaved so that a short run still spans the SNR range), then again
    order = [(e, AMPLITUDES[::-1][(i + r) % len(AMPLITUDES)]) for r in range(len(AMPLITUDES))
             for i, e in enumerate(names)]
    for i in range(n_single):
        e, a = order[i % len(order)]
        cases.append({"label": e, "truth": _single(library[e], a, rng), "effects": [e],
                      "kind": "single", "amplitude_fraction": a if library[e].kind == "parameter" else 1.0})
    for i in range(n_pair):
        a, b = rng.choice(names, size=2, replace=False)
        t = {**_single(library[a], 0.6, rng), **_single(library[b], 0.6, rng)}
        cases.append({"label": f"{a}+{b}", "truth": t, "effects": [str(a), str(b)], "kind": "pair",
                      "amplitude_fraction": 0.6})
    ool = list(OUT_OF_LIBRARY)
    for i in range(n_ool):
        lab = ool[i % len(ool)]
        cases.append({"label": lab, "truth": dict(OUT_OF_LIBRARY[lab]), "effects": [], "kind": "out_of_library"})
    for i in range(n_null):
        cases.append({"label": "none", "truth": {}, "effects": [], "kind": "null"})
    perm = rng.permutation(len(cases))
    out = [cases[i] for i in perm][:n]
    for i, c in enumerate(out):
        c["seed"] = int(seed * 1000 + i)
    return out


def run_case(case: Mapping[str, Any], days: float, cfg: DiagnosisConfig, library: Mapping[str, Effect],
             workdir: Path) -> dict[str, Any]:
    """Generate the flight, write and re-read it as a bag, diagnose blind, then score against the truth."""
    t0 = time.perf_counter()
    fd, man = generate_flight(case["truth"], days, seed=int(case["seed"]))
    bag = workdir / f"case_{case['seed']}"
    if bag.exists():
        shutil.rmtree(bag)
    write_flight_bag(fd, bag)
    blind = read_flight_bag(bag)
    oracle = case["truth"] if case["kind"] in ("single", "pair") else None
    rep = diagnose(blind, nominal_params(), library, cfg, oracle=oracle)
    shutil.rmtree(bag, ignore_errors=True)
    v = rep["verdict"]
    sel = rep["which"]["selected"]
    if v["kind"] == "none":
        pred = "none"
    elif v["kind"] == "not_explained":
        pred = "not explained"
    else:
        pred = v.get("effects", sel)[0]
    sh = rep.get("shrinkage") or {}
    osh = rep.get("oracle_shrinkage") or {}
    b = sh.get("all", {}).get("rms_before_noise_units", float("nan"))
    o = osh.get("all", {}).get("rms_after_noise_units", float("nan")) if osh else 1.0
    snr = math.sqrt(max(b * b - o * o, 0.0)) if math.isfinite(b) and math.isfinite(o) else float("nan")
    res: dict[str, Any] = {
        "label": case["label"], "kind": case["kind"], "truth": case["truth"], "seed": case["seed"],
        "verdict": v["verdict"], "predicted": pred, "selected": sel, "snr": snr,
        "shrinkage": sh.get("all", {}).get("gap_closed_share", float("nan")),
        "oracle_shrinkage": osh.get("all", {}).get("gap_closed_share", float("nan")) if osh else float("nan"),
        "rms_after_noise_units": sh.get("all", {}).get("rms_after_noise_units", float("nan")),
        "oracle_rms_after_noise_units": o if osh else float("nan"),
        "wall_s": time.perf_counter() - t0,
    }
    # parameter error and 90% interval coverage for the true effect, when it was fitted
    errs = []
    for name in case["effects"]:
        fit = rep["which"]["fit"].get(name)
        eff = library[name]
        if fit is None or eff.kind != "parameter":
            continue
        for p, val, ci in zip(fit["params"], fit["value"], fit["ci90"]):
            if p in case["truth"]:
                tv = float(case["truth"][p])
                lo, hi = eff.priors[[k.key for k in eff.keys].index(p)]
                errs.append({"param": p, "true": tv, "fitted": float(val), "error": float(val) - tv,
                             "error_over_prior_width": (float(val) - tv) / (hi - lo),
                             "covered": bool(ci[0] <= tv <= ci[1])})
    res["param_errors"] = errs
    return res


def score(results: Sequence[Mapping[str, Any]], library: Mapping[str, Effect],
          snr_edges: Sequence[float] = (0.0, 0.5, 2.0, math.inf)) -> dict[str, Any]:
    """Confusion matrix, top-1 by SNR, false positives, out-of-library flagging, parameters, shrinkage/oracle."""
    labels = list(library) + ["none", "not explained"]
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
        "counts": {"null": len(nulls), "single": len(singles), "pair": len(pairs), "out_of_library": len(ool)},
    }


def validate(n_cases: int, seed: int, days: float = 0.75, cases: Sequence[Mapping[str, Any]] | None = None,
             progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    lib = load_effects()
    st = load_settings()
    cfg = DiagnosisConfig.from_mapping(st)
    todo = list(cases) if cases is not None else make_cases(n_cases, seed, lib)
    results = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="magsat_validate_") as tmp:
        for i, c in enumerate(todo):
            results.append(run_case(c, days, cfg, lib, Path(tmp)))
            if progress:
                r = results[-1]
                progress(f"case {i + 1}/{len(todo)} {r['label']}: {r['verdict']} (SNR {r['snr']:.2g})")
    out = score(results, lib)
    out["days_per_case"] = days
    out["seed"] = seed
    out["wall_s"] = time.perf_counter() - t0
    out["results"] = results
    return out
