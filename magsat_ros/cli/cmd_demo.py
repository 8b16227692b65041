"""`magsat demo`: the README's main job on the built-in default scenario.

1. the ROS 2 graph (plant, ir_scanner, gyro, fsw, recorder) in deterministic lockstep on the default scenario,
   every topic recorded to a rosbag2 MCAP bag;
2. that bag summarized (topics, counts, rates, loss);
3. the seed paper's numbers and figures reproduced (`magsat paper`);
4. the sim-to-real gap demonstration: flight data with super-rotation in the truth, diagnosed against the
   co-rotating prelaunch model (`magsat flight` + `magsat diagnose`).

Each step is the same `magsat` subcommand a user would run; the demo only chains them into a fresh
timestamped directory, so nothing recorded earlier is ever overwritten.
"""
from __future__ import annotations

import argparse
import time
from datetime import datetime, timezone
from pathlib import Path

from ..core.errors import MagsatError


def _step(title: str) -> None:
    print(f"\n=== {title} ===", flush=True)


def run(args: argparse.Namespace) -> int:
    from .main import main as magsat

    out = Path(args.out) / datetime.now(timezone.utc).strftime("run_%Y%m%dT%H%M%SZ")
    if out.exists():
        raise MagsatError(f"{out} exists already, not overwriting")
    out.mkdir(parents=True)
    t0 = time.monotonic()
    steps: list[tuple[str, list[str]]] = [
        (f"ROS 2 graph, lockstep, {args.days} d, recorded",
         ["launch", "--lockstep", "--days", str(args.days), "--record", str(out / "graph_bag")]),
        ("recorded bag", ["bag", "info", str(out / "graph_bag")]),
        ("seed paper reproduced", ["paper", "--out", str(out / "paper")] + (["--quick"] if args.quick else [])),
        (f"flight data with super-rotation withheld ({args.flight_days} d)",
         ["flight", "--effects", "superrotation=1", "--days", str(args.flight_days), "--seed", "1",
          "-o", str(out / "flight_bag"), "--manifest", str(out / "flight_manifest.json")]),
        ("sim-to-real gap diagnosis (co-rotating prelaunch model)",
         ["diagnose", str(out / "flight_bag"), "--figures", str(out / "diagnosis")]),
    ]
    for title, argv in steps:
        _step(title + ":  magsat " + " ".join(argv))
        rc = magsat(argv)
        if rc != 0:
            raise MagsatError(f"step '{title}' failed (exit {rc}); outputs so far are in {out}")
    print(f"\nmagsat demo: done in {time.monotonic() - t0:.0f} s; outputs in {out}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("demo", help="the main job: graph + bag + paper + gap diagnosis on the default scenario")
    p.add_argument("--out", default="demo_out", help="parent directory for the run's outputs (default demo_out)")
    p.add_argument("--days", type=float, default=0.1, help="simulated days for the ROS graph run (default 0.1)")
    p.add_argument("--flight-days", type=float, default=2.0, help="days of synthetic flight data (default 2)")
    p.add_argument("--quick", action="store_true", help="shorter paper reproduction")
    p.set_defaults(func=run)
