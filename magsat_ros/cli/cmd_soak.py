"""`magsat soak [--days 5] [--json]`: a lockstep graph with recording for D days; peak RSS, counts vs steps."""
from __future__ import annotations

import argparse

from .main import emit

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    from ..ros.supervisor.soak import SoakOptions, format_soak, soak

    rep = soak(SoakOptions(days=args.days, domain=args.domain, bag=args.bag, config=args.config,
                           sample_period_s=args.sample_s, progress=not args.json))
    emit(rep, args.json, format_soak(rep))
    ok = rep["code"] == 0 and rep["all_predicted_match"] and rep["bag_complete"]
    return 0 if ok else 1


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("soak", help="long lockstep run with recording: peak RSS per process, messages vs steps",
                       description="Run the lockstep graph with the recorder for D simulated days, sample VmRSS "
                                   "of every process once a wall second, compare each topic's message count in "
                                   "the bag with what the step count predicts. Exit 1 if the run fails, a count "
                                   "differs or the bag is incomplete.")
    p.add_argument("--days", type=float, default=5.0, help="simulated days (default 5 = 432,000 steps)")
    p.add_argument("--domain", type=int, default=None, help="ROS_DOMAIN_ID (default as magsat launch)")
    p.add_argument("--bag", default=None, metavar="DIR", help="keep the bag here (default: temporary, removed)")
    p.add_argument("--config", default=None, metavar="FILE", help="parameter file (default config/magsat.yaml)")
    p.add_argument("--sample-s", type=float, default=1.0, help="wall seconds between RSS samples (default 1)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)
