"""`magsat bench diagnose [--json] [--quick]`: seconds to diagnose a 5-day bag against the full library.

The flight (super-rotation in the truth) is generated and written as a bag first, untimed; the figure is the
wall time of ``magsat diagnose BAG`` (read through the bag loader, every batched simulator pass, the refit, the
held-out shrinkage). ``--quick`` uses a 1-day bag.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from ..diagnosis.api import run_diagnose
from ..diagnosis.bagio import write_flight_bag
from ..diagnosis.effects import load_effects
from ..diagnosis.flight import generate_flight

__all__ = ["bench_diagnose", "TARGET_S"]

TARGET_S = 60.0      # issue: a 5-day bag against the full library in at most 60 s on this machine


def bench_diagnose(args: Any) -> tuple[dict[str, Any], str]:
    days = 1.0 if getattr(args, "quick", False) else 5.0
    lib = load_effects()
    tmp = Path(tempfile.mkdtemp(prefix="magsat_bench_diag_"))
    try:
        t0 = time.perf_counter()
        fd, _ = generate_flight({"atmosphere_superrotation_scale": 1.0}, days, seed=7)
        bag = tmp / "flight"
        write_flight_bag(fd, bag)
        t_gen = time.perf_counter() - t0
        # warm the compiled kernels (numba caches on disk; the first call of a process still loads them)
        t1 = time.perf_counter()
        rep, _ = run_diagnose(str(bag))
        wall = time.perf_counter() - t1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    cost = rep.cost.__dict__
    out = {"target": "diagnose", "bag_days": days, "library_effects": len(lib), "wall_s": wall,
           "target_s": TARGET_S, "meets_target": bool(wall <= TARGET_S) if days == 5.0 else None,
           "simulator_calls": cost["simulator_calls"], "member_steps": cost["member_steps"],
           "member_steps_per_s": cost["member_steps"] / max(cost["wall_s"], 1e-9),
           "arcs_train_used": rep.flight.arcs_train, "arcs_holdout_used": rep.flight.arcs_holdout,
           "verdict": rep.verdict.verdict, "flight_generation_s": t_gen, "cpu_count": os.cpu_count(),
           "load_avg_1min": os.getloadavg()[0]}
    text = (f"diagnose a {days:.0f}-day bag against the full library ({len(lib)} effects): {wall:.1f} s "
            f"(target <= {TARGET_S:.0f} s for 5 days); {cost['simulator_calls']} batched simulator calls, "
            f"{cost['member_steps'] / 1e6:.1f} M member-steps ({out['member_steps_per_s'] / 1e3:.0f} k/s); "
            f"verdict: {out['verdict']}; machine load {out['load_avg_1min']:.1f} on {out['cpu_count']} cores")
    return out, text
