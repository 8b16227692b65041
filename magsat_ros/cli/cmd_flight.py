"""`magsat flight --effects NAME=VALUE,... --days D --epoch UTC --seed S -o BAG`: synthetic flight data."""
from __future__ import annotations

import argparse

from .main import emit


def run(args: argparse.Namespace) -> int:
    from ..core.progress import Progress
    from ..diagnosis.api import run_flight
    with Progress("magsat flight", enabled=not args.json) as prog:
        rep = run_flight(args.effects, args.days, args.epoch, args.seed, args.output, args.manifest, args.model,
                         args.csv, prog, args.commands, args.commands_script)
    text = (f"wrote {rep['output']} ({rep['definitive_samples']} definitive-attitude samples, {rep['gaps']} gaps, "
            f"epoch {rep['epoch_utc']}); labels in {rep['manifest']}")
    emit(rep, args.json, text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("flight", help="synthetic flight data with withheld effects (bag + separate manifest)",
                       description="Truth = the nominal model (config/nominal_model.yaml) + the named effects at a "
                                   "finer numerical resolution, with sensor noise, quantization, data gaps and "
                                   "20 arcsec definitive attitude. NAME is a library effect of config/effects.yaml "
                                   "(model-form ones take 1 = on) or any key of config/magsat.yaml.")
    p.add_argument("--effects", default="", metavar="NAME=VALUE,...", help="effects in the truth (default: none)")
    p.add_argument("--days", type=float, default=1.0, help="flight span in days (default 1)")
    p.add_argument("--epoch", default=None, metavar="UTC", help="UTC epoch (default: the model's epoch_utc)")
    p.add_argument("--commands", default=None, metavar="T:NAME=VALUE,...",
                   help="ground commands at T s (e.g. 0:boom_length_m=4.7,43200:boom_length_m=5.7); default: boom at "
                        "the model's trim length and the roll-yaw bound of config/effects.yaml at t = 0")
    p.add_argument("--commands-script", default=None, metavar="FILE",
                   help="ground commands from a ground-console script ('at <t_s> <command>' lines, as run by "
                        "magsat-ground --script; e.g. the plan of magsat diagnose --propose-experiment); times in s "
                        "from the start of this flight; commands at t = 0 replace the defaults")
    p.add_argument("--seed", type=int, default=0, help="random seed (sensors, telemetry noise, gaps)")
    p.add_argument("-o", "--output", required=True, metavar="BAG", help="output bag directory (or .csv)")
    p.add_argument("--manifest", default=None, help="label file (default: BAG.manifest.json)")
    p.add_argument("--model", default=None, metavar="CONFIG", help="nominal model (default config/nominal_model.yaml)")
    p.add_argument("--csv", action="store_true", help="write the documented CSV instead of a bag")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)
