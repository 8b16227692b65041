"""`magsat reconcile [--observations FILE] [--effects a,b,...] [--json] [--figures DIR] [--params FILE] [--quick]
[--closed-form]`:
fit the library's parameters to the seed's flight observations jointly (magsat_ros/reconcile). The logic is
``run_reconcile(...)``; argparse stays in ``register``.
"""
from __future__ import annotations

import argparse
from typing import Any

from ..core.errors import MagsatError
from .main import emit, figure_dir

__all__ = ["run_reconcile", "register"]


def run_reconcile(observations: str | None = None, effects: str | None = None, figures: str | None = None,
                  params_path: str | None = None, quick: bool = False,
                  progress: Any = lambda _m: None, closed_loop: bool = True) -> tuple[dict[str, Any], str]:
    """The reconciliation report and its text; ``quick``: the best fit and sensitivities only (no profiles,
    conflicts, explanations, credibility or flown traces). ``figures``: the profile figure and the nominal vs
    reconciled pitch-axis traces (two 5-day nonlinear simulations) into that directory, and both models flown with
    `magsat flight` (their bags, model files and ``reconcile_flight_traces.png``). ``closed_loop`` (the
    default): the trim point and the long period measured in closed-loop runs (magsat_ros/reconcile/closed_loop.py);
    off: from the closed forms (Eqs. 36-37) alone."""
    from ..reconcile.analysis import reconcile
    from ..reconcile.report import format_report, write_figures

    out_dir = figure_dir(figures, "--figures") if figures else None
    if out_dir is not None and not quick:
        from ..reconcile.flown import FLIGHT_LABELS

        old = [str(out_dir / f"{k}_flight") for k in FLIGHT_LABELS if (out_dir / f"{k}_flight").exists()]
        if old:
            raise MagsatError(f"--figures: {', '.join(old)} exists already (the flown bags of an earlier run are not "
                              f"overwritten); give another directory")
    names = [n.strip() for n in effects.split(",") if n.strip()] if effects else None
    if effects is not None and not names:
        raise MagsatError("--effects: give one or more effect names, e.g. density_scale,inertia_Ixz")
    rep = reconcile(observations, names, params_path, profiles=not quick, analyse=not quick, progress=progress,
                    traces_dir=out_dir if not quick else None, closed_loop=closed_loop)
    rep["figures"] = write_figures(rep, out_dir) if out_dir is not None else []
    if rep.get("traces", {}).get("figure"):
        rep["figures"].append(rep["traces"]["figure"])
    if rep.get("flown", {}).get("figure"):
        rep["figures"].append(rep["flown"]["figure"])
    return rep, format_report(rep)


def _cmd(args: argparse.Namespace) -> int:
    from ..core.progress import Progress

    with Progress("magsat reconcile") as prog:
        report, text = run_reconcile(args.observations, args.effects, args.figures, args.params, args.quick, prog,
                                     not args.closed_form)
    emit(report, args.json, text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("reconcile", help="fit the library's parameters to the seed's flight observations jointly",
                       description="Which single set of library parameters makes the model agree with every flight "
                                   "observation at once; profiles, sensitivities, conflicts, separating probes.")
    p.add_argument("--observations", default=None, metavar="FILE",
                   help="flight observations (default: config/flight_observations.yaml)")
    p.add_argument("--effects", default=None, metavar="A,B,...",
                   help="fit only these library effects / row coefficients (default: every one that moves an observation)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--figures", default=None, metavar="DIR", help="write the profile figure (PNG) into DIR")
    p.add_argument("--params", default=None, metavar="FILE", help="a ROS 2 parameter file (default: config/magsat.yaml)")
    p.add_argument("--quick", action="store_true", help="the best fit and sensitivities only")
    p.add_argument("--closed-form", action="store_true",
                   help="the trim point and the long period from the closed forms (Eqs. 36-37) alone, not measured in "
                        "closed-loop runs batched over the parameter sets (the default)")
    p.set_defaults(func=_cmd)
