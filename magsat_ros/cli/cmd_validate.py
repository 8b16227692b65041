"""`magsat validate-diagnosis --cases N --seed S [--span-days LO HI | --days D] [--jobs J] [--out F.jsonl] [--json]`:
blind cases with withheld effects, scored; `--score F.jsonl` scores the results written so far."""
from __future__ import annotations

import argparse
import math

from ..core.errors import MagsatError
from .main import emit


def _pct(x: float) -> str:
    """One decimal: a share of 120 cases moves in steps of 0.8%, so a whole-percent figure can hide a missed
    target (3 of 120 is 2.5%, not 2%)."""
    return "n/a" if not math.isfinite(x) else f"{100 * x:.1f}%"


def format_validation(rep: dict) -> str:
    lines = [f"magsat validate-diagnosis: {rep['cases']} blind cases of {rep['days_per_case']} d, seed {rep['seed']} "
             f"({rep['counts']}), {rep['wall_s']:.0f} s"]
    lines.append(f"  top-1 accuracy at SNR >= 2: {_pct(rep['top1_at_snr_ge_2'])} (target >= 95%)")
    if rep.get("truth_does_not_fit_at_snr_ge_2"):
        lines.append(f"    without the {len(rep['truth_does_not_fit_at_snr_ge_2'])} case(s) the diagnoser's model cannot "
                     f"follow even with the true values (oracle RMS above misfit_max): "
                     f"{_pct(rep['top1_at_snr_ge_2_where_truth_fits'])}")
    lines.append(f"  confidently wrong (a named effect not in the truth, no ambiguity flag): "
                 f"{_pct(rep['confidently_wrong'])} of all cases (target <= 2%)")
    lines.append(f"  truth named or in an 'ambiguous between' pair at SNR >= 2: "
                 f"{_pct(rep.get('named_or_ambiguous_at_snr_ge_2', float('nan')))}")
    lines.append(f"  false-positive rate on nulls: {_pct(rep['false_positive_rate'])} (target <= 5%)")
    lines.append(f"  out-of-library flagged 'not explained': {_pct(rep['out_of_library_flagged'])} (target >= 90%)")
    lines.append(f"  held-out shrinkage / oracle's (median): {_pct(rep['shrinkage_over_oracle_median'])} "
                 "(target >= 80%)")
    lines.append(f"  pairs with both effects found: {_pct(rep['pairs_both_found'])} (target >= 50%)")
    if rep.get("follow_up"):
        fu = rep["follow_up"]
        lines.append(f"  ambiguous verdicts followed up with their proposed experiment: {fu['ambiguous_cases']} "
                     f"({fu['experiment_resolvable']} with a resolving plan): {fu['resolved_to_truth']} resolved to "
                     f"the truth, {fu['still_ambiguous']} still ambiguous, {fu['other_verdict']} other "
                     f"({fu['wrong_after_experiment']} a wrong effect); top-1 at SNR >= 2 after them "
                     f"{_pct(rep['top1_at_snr_ge_2_after_experiment'])}")
    lines.append(f"  parameter error / prior width (median |.|): {rep['param_error_over_prior_width_median']:.3g}; "
                 f"90% interval coverage {_pct(rep['interval_coverage_90'])} (target 85-95%)")
    lines.append("  top-1 by SNR:")
    for b in rep["top1_by_snr"]:
        lines.append(f"    SNR [{b['snr_range'][0]}, {b['snr_range'][1]}): {b['top1_correct']}/{b['cases']} "
                     f"({_pct(b['top1_accuracy'])})")
    labels = rep["confusion"]["labels"]
    m = rep["confusion"]["matrix"]
    rows = [t for t in labels if sum(m[t].values())]
    cols = [p for p in labels if any(m[t][p] for t in labels)]
    lines.append("  confusion (rows truth, columns verdict):")
    w = max(len(x) for x in labels) + 1
    lines.append("    " + " " * w + " ".join(f"{c[:8]:>8}" for c in cols))
    for t in rows:
        lines.append(f"    {t:<{w}}" + " ".join(f"{m[t][c]:>8d}" for c in cols))
    lines.append("  cases:")
    for r in rep["results"]:
        lines.append(f"    {r['label']:<34} SNR {r['snr']:8.3g}  -> {r['verdict']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from ..diagnosis.effects import load_effects
    from ..diagnosis.validation import read_results, score, validate
    if args.score is not None:
        res = read_results(args.score)
        if not res:
            raise MagsatError(f"--score: {args.score} holds no case results")
        rep = score(res, load_effects())
        days = [float(r["days"]) for r in res if "days" in r]
        seeds = sorted({int(r["seed"]) // 1000 for r in res if "seed" in r})   # case seeds are seed * 1000 + index
        rep.update(days_per_case=f"{min(days):.2f}-{max(days):.2f}" if days else "?",
                   seed=", ".join(map(str, seeds)) or "?", wall_s=sum(r.get("wall_s", 0.0) for r in res),
                   results=res, scored_from=args.score)
        emit(rep, args.json, format_validation(rep))
        return 0
    if args.cases < 1 or args.cases > 500:
        raise MagsatError(f"--cases: {args.cases} is out of range [1, 500]")
    if args.days is not None and not (0.3 <= args.days <= 10.0):
        raise MagsatError(f"--days: {args.days} is out of range [0.3, 10]")
    lo, hi = args.span_days
    if not (0.3 <= lo <= hi <= 10.0):
        raise MagsatError(f"--span-days: {lo} {hi} must satisfy 0.3 <= LO <= HI <= 10")
    if not (1 <= args.jobs <= 64):
        raise MagsatError(f"--jobs: {args.jobs} is out of range [1, 64]")
    from ..core.progress import Progress
    with Progress("magsat validate-diagnosis", enabled=not args.json or args.out is not None) as prog:
        rep = validate(args.cases, args.seed, args.days, progress=lambda msg: prog.note(f"  {msg}"),
                       span_days=(lo, hi), jobs=args.jobs, out=args.out, experiments=args.experiments)
    emit(rep, args.json, format_validation(rep))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("validate-diagnosis", help="score the diagnoser on blind flights with withheld effects",
                       description="Generates N flights (about 20% nulls, 15% out-of-library effects, 10% pairs, "
                                   "the rest single library effects at magnitudes log-uniform up to 1.5x the prior "
                                   "edge; epochs over the mission, spans of 1-5 days), diagnoses each blind, prints "
                                   "the confusion matrix, top-1 accuracy by SNR, false-positive and confidently-wrong "
                                   "rates, parameter error and coverage, and the held-out shrinkage relative to an "
                                   "oracle. See docs/DIAGNOSIS.md (development and held-out seeds).")
    p.add_argument("--cases", type=int, default=24, help="number of cases (default 24)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the case list and the flights")
    p.add_argument("--days", type=float, default=None, help="fix every case's span to D days (default: drawn)")
    p.add_argument("--span-days", type=float, nargs=2, default=(1.0, 5.0), metavar=("LO", "HI"),
                   help="each case's span is drawn uniformly in [LO, HI] days (default 1 5)")
    p.add_argument("--jobs", type=int, default=1, help="cases run in parallel processes (default 1)")
    p.add_argument("--out", default=None, metavar="FILE.jsonl",
                   help="append each case's result as it completes; cases already in FILE are not run again")
    p.add_argument("--experiments", action="store_true",
                   help="follow up every 'ambiguous between X and Y' verdict as a user would: fly the experiment the "
                        "diagnoser proposes (the case's truth, from the end of its flight) and diagnose it blind")
    p.add_argument("--score", default=None, metavar="FILE.jsonl", help="score the results in FILE and exit")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)
