"""Where the sim-to-real gap lies: per channel, the residual's structure by band (secular, 1/rev, 2/rev,
multi-day) and by orbital phase (argument of latitude, true anomaly), each tested against AR-prewhitened noise
with arcs as clusters, Holm-corrected over channels, bands and phase bins."""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from . import stats
from .baseline import ArcPlan
from .channels import CHANNELS
from .linear import BANDS, N_PHASE_BINS, build_system, fit_noise_models, general_residuals
from .model import ArcRun, Diagnoser

__all__ = ["where_report"]


def where_report(d: Diagnoser, plans: Sequence[ArcPlan], runs: Sequence[ArcRun]) -> dict[str, Any]:
    """Per channel: RMS, structure test, band tests, phase-bin means (argument of latitude, true anomaly)."""
    alpha = d.cfg.settings.alpha
    chans: dict[str, Any] = {}
    pvals: list[float] = []
    for c, name in enumerate(CHANNELS):
        if not np.any(np.isfinite(d.fb[name])):
            continue          # a channel these data do not hold (sensor channels without sensor telemetry)
        arcs, labels, _, sg = d.make_arcs(plans, runs, [c], [], struct=True)
        try:
            ar = fit_noise_models(general_residuals(arcs))
            sysc = build_system(arcs, ar, labels)
        except (np.linalg.LinAlgError, ValueError):
            continue
        allc = [i for g in sg.values() for i in g]
        tot = sysc.fit(allc)
        bands = {}
        for b in BANDS:
            g = sg.get(f"{name} {b}", [])
            others = [i for i in allc if i not in g and i not in sg.get(f"{name} phase-u", [])
                      and i not in sg.get(f"{name} phase-f", [])]
            f = sysc.fit(g, others)
            bands[b] = {"p": f.p_value, "share": f.ss_explained / max(sysc.ss_total, 1e-300)}
        # phase bins: cluster-robust means of the nuisance-fitted residual (physical units)
        series = general_residuals(arcs, beta=np.zeros(len(labels)))
        e = np.concatenate([s[0] for s in series]) * d.scale[c]
        u = np.concatenate([a.u_rad for a in arcs])
        fa = np.concatenate([a.f_rad for a in arcs])
        arc_id = np.concatenate([np.full(a.t_s.size, k) for k, a in enumerate(arcs)])
        rms = float(np.sqrt(np.nanmean(e ** 2))) if np.any(np.isfinite(e)) else float("nan")
        phase = {"arg_latitude": _phase_means(e, u, arc_id), "true_anomaly": _phase_means(e, fa, arc_id)}
        chans[name] = {"rms": rms, "structure_p": tot.p_value, "structure_share": tot.ss_explained /
                       max(sysc.ss_total, 1e-300), "bands": bands, "phase": phase}
        pvals.append(tot.p_value)
    names = list(chans)
    ph = stats.holm(pvals)
    for n, p in zip(names, ph):
        chans[n]["structure_p_holm"] = float(p)
        chans[n]["significant"] = bool(p < alpha)
    # Holm over the band tests and over the phase bins of every channel together
    allb = [(n, b) for n in names for b in BANDS]
    pb = stats.holm([chans[n]["bands"][b]["p"] for n, b in allb])
    for (n, b), p in zip(allb, pb):
        chans[n]["bands"][b]["p_holm"] = float(p)
        chans[n]["bands"][b]["significant"] = bool(p < alpha)
    allp = [(n, k, i) for n in names for k in ("arg_latitude", "true_anomaly")
            for i in range(len(chans[n]["phase"][k]["mean"]))]
    pp = stats.holm([chans[n]["phase"][k]["p"][i] for n, k, i in allp])
    for n in names:
        for k in ("arg_latitude", "true_anomaly"):
            chans[n]["phase"][k]["p_holm"] = [1.0] * len(chans[n]["phase"][k]["mean"])
    for (n, k, i), p in zip(allp, pp):
        chans[n]["phase"][k]["p_holm"][i] = float(p)
    return {"channels": chans, "summary": _where_summary(chans, alpha)}


def _phase_means(e: np.ndarray, ang: np.ndarray, arc_id: np.ndarray) -> dict[str, Any]:
    """Bin means with cluster-robust (arc) standard errors, t test on K - 1 degrees of freedom."""
    from scipy import stats as sst
    nb = N_PHASE_BINS
    w = 2 * np.pi / nb
    b = np.floor(np.mod(ang + w / 2, 2 * np.pi) / w).astype(int) % nb
    ok = np.isfinite(e)
    means, ses, ps = [], [], []
    K = int(arc_id.max()) + 1 if arc_id.size else 0
    for j in range(nb):
        sel = ok & (b == j)
        n = int(sel.sum())
        if n < 3 or K < 3:
            means.append(float("nan")); ses.append(float("nan")); ps.append(1.0)
            continue
        m = float(e[sel].mean())
        s_k = np.bincount(arc_id[sel], weights=e[sel] - m, minlength=K)
        var = float(np.sum(s_k ** 2)) / n ** 2 * K / max(K - 1, 1)
        se = math.sqrt(max(var, 1e-300))
        k_used = int(np.count_nonzero(np.bincount(arc_id[sel], minlength=K)))
        p = float(2 * sst.t.sf(abs(m) / se, max(k_used - 1, 1)))
        means.append(m); ses.append(se); ps.append(p)
    centres = [float(np.degrees(j * w)) for j in range(nb)]
    return {"bin_centre_deg": centres, "mean": means, "se": ses, "p": ps}


def _where_summary(chans: Mapping[str, Any], alpha: float) -> list[str]:
    lines = []
    for n, c in chans.items():
        if not c.get("significant"):
            continue
        bands = [b for b, v in c["bands"].items() if v.get("significant")]
        parts = [f"{n}: structured residual (p_holm={c['structure_p_holm']:.1e}, RMS {c['rms']:.4g})"]
        if bands:
            parts.append("bands " + ", ".join(bands))
        for k, label in (("arg_latitude", "argument of latitude"), ("true_anomaly", "true anomaly")):
            ph = c["phase"][k]
            sig = [i for i, p in enumerate(ph["p_holm"]) if p < alpha]
            if sig:
                i = max(sig, key=lambda i: abs(ph["mean"][i]))
                parts.append(f"largest at {label} {ph['bin_centre_deg'][i]:.0f} deg ({_phase_name(k, ph['bin_centre_deg'][i])})")
        lines.append("; ".join(parts))
    return lines


def _phase_name(kind: str, deg: float) -> str:
    if kind == "arg_latitude":
        d = deg % 360
        if min(abs(d - 0), abs(d - 360)) <= 30:
            return "near the ascending node"
        if abs(d - 180) <= 30:
            return "near the descending node"
        if abs(d - 90) <= 30:
            return "near the northern pole crossing"
        if abs(d - 270) <= 30:
            return "near the southern pole crossing"
        return "between node and pole"
    d = deg % 360
    if min(d, 360 - d) <= 45:
        return "near perigee"
    if abs(d - 180) <= 45:
        return "near apogee"
    return "between perigee and apogee"
