"""`magsat diagnose BAG [--model CONFIG] [--train DAYS] [--holdout DAYS] [--json] [--figures DIR]
[--propose-experiment [--experiment-out FILE] [--experiment-days D]] [--experiment-check FILE]`."""
from __future__ import annotations

import argparse

from .main import emit


def run(args: argparse.Namespace) -> int:
    from ..core.progress import Progress
    from ..diagnosis.api import run_diagnose
    with Progress("magsat diagnose", enabled=not args.json) as prog:
        rep, text = run_diagnose(args.bag, args.model, args.train, args.holdout, args.figures, args.effects, prog,
                                 propose_experiment=args.propose_experiment or args.experiment_out is not None,
                                 experiment_out=args.experiment_out, experiment_days=args.experiment_days,
                                 experiment_check=args.experiment_check)
    emit(rep.to_dict(), args.json, text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("diagnose", help="where the sim-to-real gap lies, which effect, how far it shrinks",
                       description="Compare flight data (a bag, or the documented CSV) with the nominal model "
                                   "restarted per arc from the flight's own state; rank the effect library, refit, "
                                   "give one verdict and the held-out shrinkage. See docs/DIAGNOSIS.md.")
    p.add_argument("bag", metavar="BAG", help="flight bag directory (or .csv)")
    p.add_argument("--model", default=None, metavar="CONFIG",
                   help="nominal model parameter file (default config/nominal_model.yaml)")
    p.add_argument("--train", type=float, default=None, metavar="DAYS", help="days used for fitting (from the start)")
    p.add_argument("--holdout", type=float, default=None, metavar="DAYS", help="held-out days after the training span")
    p.add_argument("--effects", default=None, metavar="NAME,...", help="restrict the library to these effects")
    p.add_argument("--figures", default=None, metavar="DIR", help="write the figures (PNG) into DIR")
    p.add_argument("--propose-experiment", action="store_true",
                   help="when the verdict is 'ambiguous between X and Y': the ground-command plan that separates "
                        "them (console script format, times in s from the start of the new flight)")
    p.add_argument("--experiment-out", default=None, metavar="FILE",
                   help="write the proposed plan to FILE (implies --propose-experiment; runnable by magsat-ground --script FILE and "
                        "magsat flight --commands-script FILE)")
    p.add_argument("--experiment-days", type=float, default=None, metavar="D",
                   help="span of the new flight the plan is designed for (default: this flight's, within "
                        "config/experiment.yaml default_days)")
    p.add_argument("--experiment-check", default=None, metavar="FILE",
                   help="a plan written by --experiment-out: the realized separation of its two hypotheses on BAG "
                        "beside the predicted one")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)
