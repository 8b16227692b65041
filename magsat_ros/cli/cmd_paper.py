"""`magsat paper [--out DIR] [--json] [--quick] [--params FILE]`: the seed paper's analyses reproduced.

Prints the table (one row per number the seed states: seed value, project value, how, verdict), the panel
model's fitted N0, N_L, N_J beside the seed's, the closed-form vs nonlinear roll-yaw comparison, and writes
the figures (PNG) into --out. The logic is ``run_paper(...)``; argparse stays in ``register``.
"""
from __future__ import annotations

import argparse
import time
from typing import Any

from ..core.params import load_params
from .main import emit, figure_dir

__all__ = ["run_paper", "register"]


def run_paper(out: str | None, quick: bool = False, params_path: str | None = None,
              figures: bool = True, progress: Any = lambda _msg: None) -> tuple[dict[str, Any], str]:
    """Build the table and the figures. Returns (report, text)."""
    from ..paper import figures as F
    from ..paper import seed_table as T

    t0 = time.perf_counter()
    params = load_params(params_path)
    out_dir = figure_dir(out, "--out") if (out and figures) else None
    ctx = T.Context(params, quick=quick, progress=progress)
    rows = T.build_table(ctx)
    report: dict[str, Any] = {"rows": [r.as_dict() for r in rows]}
    counts = {v: sum(r.verdict == v for r in rows) for v in ("agrees", "differs", "input", "not computed")}
    report["summary"] = counts

    panel = ctx.panel
    report["panel_fit"] = panel
    text = [T.format_table(rows), "", _panel_text(panel)]

    try:
        cmp = ctx.rollyaw_sim
        report["closed_form_vs_nonlinear"] = {k: cmp[k] for k in ("days", "trim_length_m", "lengths_m", "rms_deg",
                                                                  "rms_exact_deg", "rms_deg_max", "altitude_km",
                                                                  "rms_first_orbit_deg", "beat_period_days",
                                                                  "pitch_bias_deg", "wind_factor_Vd2_over_Vsc2",
                                                                  "beat_period_sim_inputs_days", "mean_h_wheel_Nms")}
    except (ImportError, AttributeError, RuntimeError) as exc:
        cmp = None
        report["closed_form_vs_nonlinear"] = {"error": f"{type(exc).__name__}: {exc}"}

    figs: list[str] = []
    if out_dir is not None:
        progress("drawing Fig. 6 (mission life)")
        figs.append(str(F.fig6_equilibrium_pitch_mission(ctx.mission_params, ctx.history, out_dir,
                                                         ctx.singularity[0] if ctx.singularity else None)))
        progress("drawing Figs. 4-5 (one orbit, six dates)")
        figs.append(str(F.fig4_5_instantaneous_pitch(ctx.mission_params, ctx.history, out_dir)))
        if cmp is not None:
            progress("drawing Figs. 8-11 (pitch-axis traces)")
            figs.append(str(F.fig8_11_pitch_axis_traces(cmp, out_dir)))
        try:
            ell = ctx.elliptic
        except (ImportError, AttributeError, RuntimeError):
            ell = None
        if ell is not None:
            progress("drawing Fig. 11 (elliptic orbit)")
            figs.append(str(F.fig11_elliptic_traces(ell, out_dir)))
    report["figures"] = figs
    report["wall_s"] = time.perf_counter() - t0
    text.append("")
    text.append(f"verdicts: {counts['agrees']} agree, {counts['differs']} differ, {counts['input']} input, "
                f"{counts['not computed']} not computed")
    if figs:
        text.append("figures: " + ", ".join(figs))
    text.append(f"wall time {report['wall_s']:.1f} s" + (" (--quick: shortened simulation)" if quick else ""))
    return report, "\n".join(text)


def _panel_text(panel: dict[str, Any]) -> str:
    def vec(v: Any) -> str:
        return "[" + ", ".join(f"{x:+.4f}" for x in v) + "]"

    s, f = panel["seed"], panel["panel_fit"]
    lines = ["Coefficient model fitted to the env's panel model (Eq. 3) vs the seed's Eqs. 8-10 "
             f"(rho {panel['conditions']['density_kg_m3']:g} kg/m^3, V {panel['conditions']['speed_m_s']:g} m/s, "
             f"+-{panel['conditions']['max_angle_deg']:g} deg, self-shadowing {panel['conditions']['self_shadowing']}):",
             f"  N0 (m^3)   seed {vec(s['N0_m3'])}   panel {vec(f['N0_m3'])}",
             f"  N_L (m)    seed {vec(s['NL_m'])}   panel {vec(f['NL_m'])}"]
    for i in range(3):
        lines.append(f"  N_J row {i + 1}   seed {vec(s['NJ_m3_rad'][i])}   panel {vec(f['NJ_m3_rad'][i])}")
    zs, zf = s["zero_yaw_boom_length_m"], f["zero_yaw_boom_length_m"]
    lines.append(f"  zero yaw bias at L = {zs:.2f} m (seed) / "
                 + (f"{zf:.2f} m (panel)" if zf is not None else "none (panel: N0_z and N_L,z have the same sign)"))
    return "\n".join(lines)


def _cmd(args: argparse.Namespace) -> int:
    from ..core.progress import Progress
    with Progress("magsat paper") as prog:
        report, text = run_paper(args.out, quick=args.quick, params_path=args.params, progress=prog)
    emit(report, args.json, text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("paper", help="reproduce the seed paper's numbers and figures",
                       description="Table of the seed's numbers vs the project's, with verdicts; figures as PNG.")
    p.add_argument("--out", default="paper_out", metavar="DIR", help="directory for the PNG figures (default: paper_out)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--quick", action="store_true", help="shorter nonlinear simulation (half a day)")
    p.add_argument("--params", default=None, metavar="FILE", help="a ROS 2 parameter file (default: config/magsat.yaml)")
    p.set_defaults(func=_cmd)
