"""`magsat bench reconcile [--json] [--quick]`: wall time of the whole reconciliation (`magsat reconcile` with the
shipped observations and the full library: the replay, the joint fit, sensitivities, profiles, conflicts,
explanations, the NRLMSIS credibility check; not the flown traces). The baseline in the same run is one model
evaluation (every observation's observable once, timed alone): the run's wall time over (evaluations x that) says
how much of it is the model. ``--quick``: the best fit and sensitivities only. The trim point and the long period
are flown in the closed loop (``closed_loop_flights`` counts the parameter sets flown); ``--closed-form``: from the
closed forms alone.
"""
from __future__ import annotations

import os
import time
from typing import Any

from ..reconcile.analysis import reconcile

__all__ = ["bench_reconcile", "TARGET_S"]

TARGET_S = 600.0     # the whole reconciliation in at most 10 minutes on this machine


def _one_evaluation_s(repeats: int = 51) -> float:
    """The baseline: median wall time of one model evaluation (every observation once) at the nominal values, over
    the parameters the reconciliation fits (those that move an observation)."""
    from ..core.params import load_params
    from ..reconcile.fit import screen
    from ..reconcile.model import ReconcileModel
    from ..reconcile.observations import load_observations
    from ..reconcile.parameters import library_parameters

    base = load_params()
    chosen = library_parameters(base)
    m = ReconcileModel(base, chosen, load_observations(None, base))
    m = m.restricted([chosen[k] for k in screen(m)[0]])
    x = m.start()
    for _ in range(5):
        m.evaluate(x)                  # the replay and the first calls' set-up, not timed
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        m.evaluate(x)
        times.append(time.perf_counter() - t0)
    return float(sorted(times)[len(times) // 2])


def bench_reconcile(args: Any) -> tuple[dict[str, Any], str]:
    quick = bool(getattr(args, "quick", False))
    closed = not bool(getattr(args, "closed_form", False))
    load0 = os.getloadavg()[0]
    t_eval = _one_evaluation_s()
    t0 = time.perf_counter()
    rep = reconcile(profiles=not quick, analyse=not quick, closed_loop=closed)
    wall = time.perf_counter() - t0
    n = int(rep["evaluations"])
    cl = rep.get("closed_loop")
    out = {"target": "reconcile", "quick": quick, "closed_loop": closed, "wall_s": wall,
           "closed_loop_flights": (len(cl["iterations"]) + 1 + len(cl["sets"])) if cl else 0, "target_s": TARGET_S,
           "meets_target": bool(wall <= TARGET_S) if not quick else None, "model_evaluations": n,
           "evaluations_per_s": n / max(wall, 1e-9), "one_evaluation_s": t_eval,
           "wall_over_evaluations_x_one": wall / max(n * t_eval, 1e-9), "fitted_parameters": len(rep["parameters"]),
           "observations": len(rep["observations"]), "chi2_best": rep["chi2_best"], "cpu_count": os.cpu_count(),
           "load_avg_1min_start": load0, "load_avg_1min": os.getloadavg()[0]}
    text = (f"reconcile {out['observations']} observations over {out['fitted_parameters']} parameters"
            + (" (--quick: fit and sensitivities only)" if quick else "")
            + (f" ({out['closed_loop_flights']} parameter sets flown in the closed loop)" if closed
               else " (--closed-form)")
            + f": {wall:.1f} s (target <= "
            f"{TARGET_S:.0f} s); {n} model evaluations ({out['evaluations_per_s']:.0f}/s; one evaluation alone "
            f"{1e3 * t_eval:.2f} ms, so the run is {out['wall_over_evaluations_x_one']:.2f} x its evaluations); machine load "
            f"{load0:.1f} -> {out['load_avg_1min']:.1f} on {out['cpu_count']} cores")
    return out, text
