"""`magsat bench TARGET [--json]`: benchmarks that print their figure (never timed tests).

Targets map to functions ``f(args) -> (report: dict, text: str)`` in the layer they measure.
"""
from __future__ import annotations

import argparse
import importlib

from ..core.errors import MagsatError
from .main import emit

TARGETS = {
    "core": ("magsat_ros.bench.core", "bench_core", "closed-loop headless control steps per wall second"),
    "ros": ("magsat_ros.bench.ros", "bench_ros", "lockstep control cycles per wall second, full graph"),
    "bag": ("magsat_ros.bench.bag", "bench_bag", "recorder sustained messages per second, zero loss"),
    "mission": ("magsat_ros.bench.mission", "bench_mission",
                "the mission in the loop: a slice and its projection to the whole mission"),
    "diagnose": ("magsat_ros.bench.diagnose", "bench_diagnose", "seconds to diagnose a 5-day bag"),
    "reconcile": ("magsat_ros.bench.reconcile", "bench_reconcile",
                  "seconds to reconcile the model with the seed's flight observations"),
}


def run(args: argparse.Namespace) -> int:
    module, func, _ = TARGETS[args.target]
    try:
        fn = getattr(importlib.import_module(module), func)
    except (ImportError, AttributeError) as exc:
        raise MagsatError(f"benchmark {args.target!r} is not available in this build ({exc})") from None
    report, text = fn(args)
    emit(report, args.json, text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("bench", help="run a benchmark and print its figure",
                       description="; ".join(f"{k}: {v[2]}" for k, v in TARGETS.items()))
    p.add_argument("target", choices=sorted(TARGETS), help="what to measure")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--quick", action="store_true", help="a shorter run (for smoke checks)")
    p.add_argument("--profile", default=None, nargs="?", const="magsat_bench_ros.pstats", metavar="FILE",
                   help="ros: also run the composed graph (recorder on) under cProfile, write the pstats FILE "
                        "(default magsat_bench_ros.pstats) and report where the loop's time goes")
    p.add_argument("--foxglove", action="store_true",
                   help="ros: the Foxglove bridge's cost instead: cycles/s without and with --foxglove and one "
                        "client subscribed to every channel (interleaved runs, the ratio)")
    p.add_argument("--repeats", type=int, default=None, metavar="N",
                   help="ros --foxglove: interleaved runs of each kind (default 3, 1 with --quick; 1-50)")
    p.add_argument("--closed-form", action="store_true",
                   help="reconcile: the closed-form fit (`magsat reconcile --closed-form`) instead of the closed-loop one")
    p.set_defaults(func=run)
