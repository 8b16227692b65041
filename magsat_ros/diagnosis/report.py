"""The diagnosis as a readable terminal report and as figures (matplotlib, PNG)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .result import DiagnosisReport

__all__ = ["format_report", "write_figures"]


def _f(x: Any, fmt: str = ".3g") -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    return "n/a" if not math.isfinite(v) else format(v, fmt)


def format_report(rep: DiagnosisReport) -> str:
    fl = rep.flight
    lines = [f"magsat diagnose: {fl.source}",
             f"  epoch {fl.epoch_utc}, {fl.span_days:.2f} d: train {fl.train_days:.2f} d "
             f"({fl.arcs_train} arcs of {fl.arc_orbits} orbits used of {fl.arcs_available[0]}), "
             f"held out {fl.holdout_days:.2f} d ({fl.arcs_holdout} arcs)", ""]
    v = rep.verdict
    lines.append(f"VERDICT: {v.verdict}")
    if v.separate_with:
        lines.append(f"  to separate them: {v.separate_with}")
    if v.where:
        lines.append("  structured residual left in: " + ", ".join(v.where))
    if v.detail:
        lines.append(f"  {v.detail}")
    if v.prior_detail:
        lines.append(f"  beyond the prior: {v.prior_detail}")
    lines += ["", "WHERE (nominal model vs flight, initial state re-estimated per arc; Holm-adjusted p):"]
    for s in rep.where["summary"] or ["  no channel shows structure above the noise"]:
        lines.append(f"  {s}")
    lines += ["", "  channel      RMS        structure p   secular  1/rev    2/rev    multi-day"]
    for name, c in rep.where["channels"].items():
        b = c["bands"]
        lines.append(f"  {name:<11} {_f(c['rms'], '.4g'):<10} {_f(c.get('structure_p_holm'), '.2g'):<13} "
                     + " ".join(f"{_f(b[k].get('p_holm'), '.2g'):<8}" for k in ("secular", "1/rev", "2/rev", "multi-day")))
    w = rep.which
    lines += ["", "WHICH (effects ranked by the share of the whitened residual each explains alone):"]
    lines.append("  effect                 share    p_holm    linear value")
    for r in w["ranking"][:8]:
        vals = ", ".join(_f(x, ".4g") for x in r["linear_value"])
        lines.append(f"  {r['effect']:<22} {_f(r['explained_share'], '.3f'):<8} {_f(r['p_holm'], '.2g'):<9} {vals}")
    for n, f in w["fit"].items():
        lines.append(f"  fitted {n}: " + "; ".join(
            f"{p} = {_f(val, '.5g')} +- {_f(s, '.2g')} (90% [{_f(ci[0], '.4g')}, {_f(ci[1], '.4g')}], prior "
            f"[{_f(pr[0], '.3g')}, {_f(pr[1], '.3g')}])"
            for p, val, s, ci, pr in zip(f["params"], f["value"], f["sigma"], f["ci90"], f["prior"])))
        if "noise_bias" in f:
            lines.append(f"    noise bootstrap ({f['noise_replicates']} replicate flights at the fit): bias "
                         + ", ".join(_f(x, '.2g') for x in f["noise_bias"]) + " removed, spread "
                         + ", ".join(_f(x, '.2g') for x in f["noise_sigma"]))
        if "lambda_at_perigee" in f:
            lines.append(f"    Lambda at perigee ({f['perigee_altitude_km']:.0f} km) = "
                         f"{_f(f['lambda_at_perigee'], '.4f')} +- {_f(f['lambda_at_perigee_sigma'], '.2g')}")
        if "zero_bias_boom_length_m" in f:
            lines.append(f"    zero-bias trim boom length: nominal {_f(f['nominal_zero_bias_boom_length_m'], '.3f')} m"
                         f" -> fitted {_f(f['zero_bias_boom_length_m'], '.3f')} m")
    ns = w.get("nonlinear_selection") or {}
    if ns.get("candidates"):
        lines.append(f"  nonlinear comparison ({ns['arcs']} training arcs; {ns['criterion']}):")
        for c in sorted(ns["candidates"], key=lambda c: c["penalized_cost"]):
            flags = [f for f, on in (("beyond its prior", c["beyond_prior"]), ("not credible", not c["credible"]),
                                     ("not significant", not c["significant"])) if on]
            lines.append(f"    {c['effect']:<22} penalized cost {c['penalized_cost']:.1f} (k {c['k']}), value "
                         + ", ".join(_f(x, '.4g') for x in c["value"]) + (f" [{'; '.join(flags)}]" if flags else ""))
    if w.get("refit"):
        r = w["refit"]
        lines.append(f"  nonlinear refit: {r.get('method')}, {r.get('nfev')} evaluations")
    sh = rep.shrinkage
    if sh:
        lines += ["", f"HOW FAR IT SHRINKS (held-out arcs, RMS, {int(100 * sh['ci_level'])}% arc-bootstrap intervals):"]
        lines.append("  channel      before                    after                     noise floor  gap closed")
        for name, c in sh["channels"].items():
            lines.append(f"  {name:<11} {_f(c['rms_before'], '.4g'):<9} [{_f(c['rms_before_ci'][0], '.3g')}, "
                         f"{_f(c['rms_before_ci'][1], '.3g')}]   {_f(c['rms_after'], '.4g'):<9} "
                         f"[{_f(c['rms_after_ci'][0], '.3g')}, {_f(c['rms_after_ci'][1], '.3g')}]   "
                         f"{_f(sh['noise_floor'][name], '.3g'):<12} {_pct(c['gap_closed_share'])} "
                         f"[{_pct(c['gap_closed_ci'][0])}, {_pct(c['gap_closed_ci'][1])}]")
        a = sh["all"]
        lines.append(f"  all fit channels (noise units): {_f(a['rms_before_noise_units'])} -> "
                     f"{_f(a['rms_after_noise_units'])}, gap closed {_pct(a['gap_closed_share'])} "
                     f"[{_pct(a['gap_closed_ci'][0])}, {_pct(a['gap_closed_ci'][1])}]")
        shares = [c["gap_closed_share"] for c in sh["channels"].values()] + [a["gap_closed_share"]]
        if any(isinstance(v, (int, float)) and math.isfinite(v) and v > 1.0 for v in shares):
            lines.append("  (a share above 100%: the corrected residual is below that channel's noise-floor "
                         "estimate, i.e. the gap is closed)")
    c = rep.cost
    lines += ["", f"cost: {c.wall_s:.1f} s wall, {c.simulator_calls} batched simulator calls, "
                  f"{c.member_steps / 1e6:.2f} M member-steps"]
    return "\n".join(lines)


def _pct(x: Any) -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "n/a"
    return "n/a" if not math.isfinite(v) else f"{100 * v:.0f}%"


def write_figures(rep: DiagnosisReport, out_dir: str | Path) -> list[str]:
    """Residual vs orbital phase, residual spectrum, pitch-axis trace (flight / nominal / corrected)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    ch = rep.where["channels"]
    # 1. residual vs orbital phase
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharey=False)
    for ax, kind, label in ((axes[0], "arg_latitude", "argument of latitude (deg): 0/180 nodes, 90/270 poles"),
                            (axes[1], "true_anomaly", "true anomaly (deg): 0 perigee")):
        for name in ("ra_deg", "dec_deg", "roll_deg", "pitch_deg", "yaw_deg"):
            if name not in ch:
                continue
            ph = ch[name]["phase"][kind]
            x = np.array(ph["bin_centre_deg"])
            ax.errorbar(x, np.array(ph["mean"]) * 3600.0, yerr=np.array(ph["se"]) * 3600.0, marker="o", ms=3,
                        capsize=2, label=name.replace("_deg", ""))
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel(label)
        ax.set_ylabel("mean residual (arcsec)")
        ax.legend(fontsize=8, ncol=5)
    axes[0].set_title("Residual (flight - nominal) vs orbital phase, +-1 se (arcs as clusters)")
    fig.tight_layout()
    f = out / "residual_vs_phase.png"
    fig.savefig(f, dpi=110)
    plt.close(fig)
    files.append(str(f))
    tr = rep.traces
    if tr is not None:
        names = list(tr["channels"])
        # 2. residual spectrum: periodogram of each held-out arc's residual (nuisance fitted, gaps as zeros after
        #    demeaning), averaged over the arcs (Welch with one segment per arc)
        ser = tr.get("series")
        if ser is not None:
            fig, ax = plt.subplots(figsize=(9, 4.5))
            dt = float(ser["bin_s"])
            for j, name in enumerate(ser["channels"]):
                if name == "wheel_rpm":
                    continue
                for which, ls in (("before", "-"), ("after", "--")):
                    segs = [np.asarray(a[j], dtype=float) for a in ser[which]]
                    n = min(x.size for x in segs)
                    ps = []
                    for x in segs:
                        x = x[:n] * 3600.0
                        x = np.where(np.isfinite(x), x - np.nanmean(x), 0.0)
                        ps.append(np.abs(np.fft.rfft(x)) ** 2 * 2 * dt / n)
                    fr = np.fft.rfftfreq(n, dt) * 86400.0
                    ax.semilogy(fr[1:], np.mean(ps, axis=0)[1:], ls, lw=0.9,
                                label=f"{name.replace('_deg', '')} {'nominal' if which == 'before' else 'corrected'}")
            rev_day = 86400.0 / (rep.flight.orbit_period_min * 60.0)
            for k, lab in ((1, "1/rev"), (2, "2/rev")):
                ax.axvline(k * rev_day, color="grey", lw=0.6, ls=":")
                ax.text(k * rev_day, 0.95, lab, fontsize=8, transform=ax.get_xaxis_transform())
            ax.set_xlim(0, 12 * rev_day)
            ax.set_xlabel("frequency (cycles/day)")
            ax.set_ylabel("PSD (arcsec^2 s)")
            ax.set_title("Residual spectrum, held-out arcs: flight - nominal (solid), flight - corrected (dashed)")
            ax.legend(fontsize=7, ncol=3)
            fig.tight_layout()
            f = out / "residual_spectrum.png"
            fig.savefig(f, dpi=110)
            plt.close(fig)
            files.append(str(f))
        # 3. pitch-axis trace on the celestial sphere vs NON
        fig, ax = plt.subplots(figsize=(7, 6))
        ia, idl = names.index("ra_deg"), names.index("dec_deg")
        for which, style in (("flight", "k."), ("nominal", "r-"), ("corrected", "b-")):
            ax.plot(tr[which][:, ia], tr[which][:, idl], style, ms=1.5, lw=0.8, label=which)
        ax.plot([0], [0], "g+", ms=12, label="NON")
        ax.set_xlabel("right ascension of the pitch axis - NON (deg)")
        ax.set_ylabel("declination of the pitch axis - NON (deg)")
        ax.set_title("Pitch-axis trace, held-out arcs: flight vs nominal vs corrected")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        f = out / "pitch_axis_trace.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    return files
