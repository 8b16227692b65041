"""`magsat campaign SPEC.yaml [--scheduler tcp://HOST:PORT] [--out DIR] [--json] [--rerun MEMBER]`.

Logic in magsat_ros.campaign.report; argparse only here. See docs/CAMPAIGN.md.
"""
from __future__ import annotations

import argparse

from .main import emit

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    from ..campaign.report import campaign_command

    report, text, status = campaign_command(args.spec, scheduler=args.scheduler, out_dir=args.out,
                                            rerun=args.rerun, quiet=args.json)
    emit(report.to_dict(), args.json, text)
    return status


def _member(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a member index (integer >= 0), got {text!r}") from None
    if k < 0:
        raise argparse.ArgumentTypeError(f"expected a member index (integer >= 0), got {text!r}")
    return k


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("campaign", help="Monte Carlo campaign: seeded dispersions, local batches or Dask",
                              description="Run a Monte Carlo campaign from SPEC.yaml (config/campaign_default.yaml "
                                          "is an example): results in one Parquet file, summary table, figures.")
    p.add_argument("spec", metavar="SPEC.yaml", help="campaign spec (docs/CAMPAIGN.md)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run on an existing Dask cluster (default: local batches on this machine)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: ./campaign_<name>)")
    p.add_argument("--rerun", metavar="MEMBER", type=_member, default=None,
                   help="rerun member MEMBER alone and compare it bit for bit with DIR/<name>.parquet")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=_run)
