"""The reconciliation's text report and figures (profile likelihoods, the observation table)."""
from __future__ import annotations

from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

__all__ = ["format_report", "write_figures"]


def _val(v: float, unit: str, start: str) -> str:
    if unit == "date":
        d = datetime.fromisoformat(start) + timedelta(days=float(v))
        return f"{d:%Y-%m-%d}"
    return f"{v:.4g} {unit}"


def _observation_table(rep: dict[str, Any]) -> list[str]:
    lines = [f"{'observation':<20} {'seed':<28} {'nominal':>16} {'(sigma)':>8} {'reconciled':>16} {'(sigma)':>8}"]
    for o in rep["observations"]:
        seed = o["seed"]
        if o["unit"] == "date" and o.get("range"):
            seed = " .. ".join(_val(v, "date", rep["mission_start"]) for v in o["range"])
        lines.append(f"{o['name']:<20} {seed:<28} {_val(o['nominal'], o['unit'], rep['mission_start']):>16} "
                     f"{o['nominal_residual']:>+8.2f} {_val(o['reconciled'], o['unit'], rep['mission_start']):>16} "
                     f"{o['reconciled_residual']:>+8.2f}")
    return lines


def _parameter_table(rep: dict[str, Any]) -> list[str]:
    prof = {p["name"]: p for p in rep.get("profiles", [])}
    lines = [f"{'parameter':<32} {'nominal':>9} {'best':>9} {'prior':>20}  {'profile interval':>22}  admissible"]
    for p in rep["parameters"]:
        pr = prof.get(p["name"])
        iv = pr["interval"] if pr else None
        ad = pr["admissible"] if pr else None
        lines.append(f"{p['name']:<32} {p['nominal']:>9.4g} {p['best']:>9.4g} "
                     f"{'[' + format(p['prior'][0], '.4g') + ', ' + format(p['prior'][1], '.4g') + ']':>20}  "
                     f"{('[' + format(iv[0], '.4g') + ', ' + format(iv[1], '.4g') + ']') if iv else '-':>22}  "
                     + (f"[{ad[0]:.4g}, {ad[1]:.4g}]" if ad else "none") + ("  (on its bound)" if p["on_bound"] else ""))
    return lines


def _sensitivity_table(rep: dict[str, Any]) -> list[str]:
    s = rep["sensitivity"]
    cols = s["columns"]
    lines = ["sensitivity: change of each observation's model value (in its sigma; a range's edge) across each "
             "parameter's prior width, at the best set",
             f"{'':<20}" + "".join(f"{c[:11]:>12}" for c in cols)]
    for name, row in zip(s["rows"], s["d_residual_per_prior_width"]):
        lines.append(f"{name:<20}" + "".join(f"{v:>12.3g}" for v in row))
    return lines


def _analysis(rep: dict[str, Any]) -> list[str]:
    lines = []
    for v in rep.get("verdicts", []):
        lines.append(f"  {v['observation']:<20} {v['verdict']}: {v['why']}")
    for e in rep.get("explanations", []):
        alts = e["explained_alone_by"]
        lines.append(f"  {e['observation']}: explained alone by " + (", ".join(alts) if alts else "no single effect"))
        for s in e.get("separations", []):
            a, b = s["pair"]
            if not s["equally_good"]:
                better = a if s["chi2"][0] < s["chi2"][1] else b
                lines.append(f"    {a} vs {b}: not equally good (chi^2 {s['chi2'][0]:.2f} vs {s['chi2'][1]:.2f}, "
                             f"{better} better; equal needs both admissible and within the 1-dof quantile)")
                continue
            lines.append(f"    {a} vs {b} fit equally well (chi^2 {s['chi2'][0]:.2f} vs {s['chi2'][1]:.2f}); "
                         + (f"{s['probe']} separates them ({s['difference_sigma']:.1f} accuracies apart)"
                            if s["separates"] else
                            f"no probe separates them (best: {s['probe']}, {s['difference_sigma']:.1f} accuracies)"))
    return lines


def _closed_loop_lines(cl: dict[str, Any]) -> list[str]:
    n = len(cl["iterations"])
    lines = [f"closed loop ({cl['days']:g} d runs; {cl['setting']}): the fit met the closed loop after {n} flight"
             + ("s" if n != 1 else "") + (" (converged)" if cl["converged"] else " (not converged: last iteration's"
                                                                                 " corrections moved)"),
             "  corrections added to the closed forms at the reconciled point: "
             + ", ".join(f"{k} {v:+.3g}" for k, v in cl["corrections"].items())]
    for s in cl["sets"]:
        parts = [f"{k} {v['closed_loop']:.3g} (closed form {v['closed_form']:.3g}; {v['closed_loop_residual']:+.2f}"
                 f" sigma, {v['slow_cycles']} slow cycles, {v['sense']})" for k, v in s["observations"].items()]
        lines.append(f"  {s['label']}: " + "; ".join(parts))
    return lines


def format_report(rep: dict[str, Any]) -> str:
    out = [f"magsat reconcile: {len(rep['observations'])} flight observations ({rep['observations_file']}), "
           f"{len(rep['parameters'])} fitted parameters", ""]
    out += _observation_table(rep)
    out += ["", f"chi^2: nominal {rep['chi2_nominal']:.4g}, reconciled {rep['chi2_best']:.4g} "
                f"(admissible: <= {rep['chi2_threshold']:.2f}, chi^2 {rep['confidence_level']:g} quantile, "
                f"{len(rep['observations'])} dof): " + ("an admissible set exists" if rep["explained"]
                                                        else "no admissible set in the library's priors"), ""]
    out += _parameter_table(rep)
    if rep["not_moving_any_observation"]:
        out += ["", "moving none of these observations (not fitted): " + ", ".join(rep["not_moving_any_observation"])]
    out += [""] + _sensitivity_table(rep)
    if rep.get("verdicts") or rep.get("explanations"):
        out += ["", "verdicts:"] + _analysis(rep)
    if rep["probes"]:
        out += ["", "probes (not fitted): nominal -> reconciled"]
        out += [f"  {q['name']:<28} {q['nominal']:.4g} -> {q['reconciled']:.4g} {q['unit']} (accuracy {q['accuracy']:g})"
                for q in rep["probes"]]
    if rep.get("credibility"):
        out += ["", "credibility:"] + [f"  {c}" for c in rep["credibility"]["lines"]]
    if rep.get("traces"):
        t = rep["traces"]
        out += ["", f"flown (nonlinear simulation, {t['date']} orbit, {t['days']:g} d, coils off, boom at trim):"]
        for k in ("nominal", "reconciled"):
            s = t[k]
            out.append(f"  {k:<10} boom {s['boom']}: mean declination {s['mean_declination_deg']:+.2f} deg "
                       f"(closed-form trim point {s['closed_form_delta_f_deg']:+.2f}), largest distance from NON "
                       f"{s['max_distance_from_non_deg']:.1f} deg, slow period (Eq. 37) {s['long_period_days']:.2f} d")
    if rep.get("flown"):
        f = rep["flown"]
        out += ["", f"flown with magsat flight ({f['date']} orbit, {f['days']:g} d, the whole flight logic, each model's "
                    f"trim and Eq. 23 bias commanded; slow motion from the definitive attitude):",
                f"  {'observation':<20} {'seed':<22} {'nominal model':>14} {'reconciled model':>17}"]
        out += [f"  {r['observation']:<20} {r['seed']:<22} {r['nominal_model']:>10.3g} {r['unit']:<3} "
                f"{r['reconciled_model']:>13.3g} {r['unit']}" for r in f["table"]]
        out += [f"  {k}: {v['command']}" for k, v in f["flights"].items() if "command" in v]
    if rep.get("closed_loop"):
        out += [""] + _closed_loop_lines(rep["closed_loop"])
    if rep.get("figures"):
        out += ["", "figures: " + ", ".join(rep["figures"])]
    out += ["", f"{rep['evaluations']} model evaluations, wall time {rep['wall_s']:.1f} s"]
    return "\n".join(out)


def write_figures(rep: dict[str, Any], out_dir: Path) -> list[str]:
    """The profile chi^2 of every parameter (one panel each, the admissible and interval levels drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prof = rep.get("profiles") or []
    if not prof:
        return []
    n = len(prof)
    cols = 4
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.6 * rows), squeeze=False)
    best = {p["name"]: p["best"] for p in rep["parameters"]}
    for ax, p in zip(axes.flat, prof):
        ax.plot(p["grid"], p["chi2"], "o-", ms=3)
        ax.axhline(rep["chi2_threshold"], color="r", lw=0.8, ls="--", label="admissible")
        ax.axhline(p["interval_level"], color="g", lw=0.8, ls=":", label="chi2_min + 1-dof")
        ax.axvline(best[p["name"]], color="k", lw=0.6)
        ax.set_yscale("log")
        ax.set_title(p["name"], fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6)
    fig.suptitle("magsat reconcile: profile chi^2 per parameter (others refitted)", fontsize=9)
    fig.tight_layout()
    path = out_dir / "reconcile_profiles.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [str(path)]
