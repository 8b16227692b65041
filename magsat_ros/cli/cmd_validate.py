"""`magsat validate-diagnosis --cases N --seed S [--json]`: blind cases with withheld effects, scored."""
from __future__ import annotations

import argparse
import math
import sys

from ..core.errors import MagsatError
from .main import emit


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100 * x:.0f}%"


def format_validation(rep: dict) -> str:
    lines = [f"magsat validate-diagnosis: {rep['cases']} blind cases of {rep['days_per_case']} d, seed {rep['seed']} "
             f"({rep['counts']}), {rep['wall_s']:.0f} s"]
    lines.append(f"  top-1 accuracy at SNR >= 2: {_pct(rep['top1_at_snr_ge_2'])} (target >= 90%)")
    lines.append(f"  truth named or in an 'ambiguous between' pair at SNR >= 2: "
                 f"{_pct(rep.get('named_or_ambiguous_at_snr_ge_2', float('nan')))}")
    lines.append(f"  false-positive rate on nulls: {_pct(rep['false_positive_rate'])} (target <= 5%)")
    lines.append(f"  out-of-library flagged 'not explained': {_pct(rep['out_of_library_flagged'])} (target >= 80%)")
    lines.append(f"  held-out shrinkage / oracle's (median): {_pct(rep['shrinkage_over_oracle_median'])} "
                 "(target >= 80%)")
    lines.append(f"  pairs with both effects found: {_pct(rep['pairs_both_found'])}")
    lines.append(f"  parameter error / prior width (median |.|): {rep['param_error_over_prior_width_median']:.3g}; "
                 f"90% interval coverage {_pct(rep['interval_coverage_90'])}")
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
    from ..diagnosis.validation import validate
    if args.cases < 1 or args.cases > 500:
        raise MagsatError(f"--cases: {args.cases} is out of range [1, 500]")
    if not (0.3 <= args.days <= 10.0):
        raise MagsatError(f"--days: {args.days} is out of range [0.3, 10]")
    prog = None
    if not args.json and sys.stderr.isatty():
        def prog(msg: str) -> None:
            sys.stderr.write(f"  {msg}\n")
    rep = validate(args.cases, args.seed, args.days, progress=prog)
    emit(rep, args.json, format_validation(rep))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("validate-diagnosis", help="score the diagnoser on blind flights with withheld effects",
                       description="Generates N flights (>= 25%% nulls, every library effect at several amplitudes, "
                                   "pairs, out-of-library effects), diagnoses each blind, prints the confusion "
                                   "matrix, top-1 accuracy by SNR, false-positive rate, parameter error and "
                                   "coverage, and the held-out shrinkage relative to an oracle.")
    p.add_argument("--cases", type=int, default=24, help="number of cases (default 24)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the case list and the flights")
    p.add_argument("--days", type=float, default=0.75, help="flight span per case in days (default 0.75)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)
