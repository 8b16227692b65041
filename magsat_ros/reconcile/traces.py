"""The nominal and the reconciled model flown side by side: the engine's nonlinear simulation (coils off, boom at
each model's own trim, pitch bias at Eq. 23's angle) on the replay's elliptic mean orbit of a date, as the seed's
Figs. 10-11 show it (``paper.rollyaw_sim.elliptic_traces``), drawn with the paper's Fig. 11 code.

Besides the figure it reports what the simulation itself says about the observations: the mean declination of the
pitch axis over whole slow periods (the centre of the slow motion: the trim point the closed form's delta_f
predicts) and its largest distance from NON.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..core.params import Params
from ..paper import scenarios as S

__all__ = ["trace_comparison"]


def trace_comparison(nominal: Params, reconciled: Params, hist: S.MissionHistory, date: str, days: float,
                     out_dir: Path | None) -> dict[str, Any]:
    """Both runs; the figure ``reconcile_traces.png`` into ``out_dir`` (if given). Returns a JSON-able summary."""
    from ..paper import figures as PF
    from ..paper.rollyaw_sim import elliptic_traces

    runs = {"nominal": elliptic_traces(nominal, hist, date, (0.0,), days),
            "reconciled": elliptic_traces(reconciled, hist, date, (0.0,), days)}
    summary: dict[str, Any] = {"date": date, "days": days}
    combined: dict[str, Any] = {"date": date, "days": days, "t_s": runs["nominal"]["t_s"], "traces": {},
                                "perigee_km": runs["nominal"]["perigee_km"], "apogee_km": runs["nominal"]["apogee_km"],
                                "pitch_bias_deg": runs["nominal"]["pitch_bias_deg"]}
    for label, ell in runs.items():
        key, tr = next(iter(ell["traces"].items()))
        combined["traces"][f"{label}: {key}"] = tr
        # the slow motion's centre: the mean over whole slow periods (Eq. 37's), else over the whole run
        t_d = np.asarray(ell["t_s"], dtype=float) / 86400.0
        cycles = int(days // tr["long_period_days"])
        use = t_d - t_d[0] <= cycles * tr["long_period_days"] if cycles >= 1 else np.ones(t_d.size, bool)
        summary[label] = {"boom": key, "pitch_bias_deg": ell["pitch_bias_deg"], "slow_cycles_averaged": cycles,
                          "mean_declination_deg": float(np.degrees(np.mean(np.asarray(tr["delta_sim"])[use]))),
                          "max_distance_from_non_deg": tr["max_distance_deg"],
                          "closed_form_delta_f_deg": tr["delta_f_deg"], "long_period_days": tr["long_period_days"],
                          "day_beyond_30_deg": tr["day_beyond_30_deg"]}
    combined["suptitle"] = (f"Pitch-axis motion, nominal vs reconciled model, {date} mean orbit "
                            f"({combined['perigee_km']:.0f} x {combined['apogee_km']:.0f} km), {days:g} d,\ncoils off, "
                            f"boom at each model's trim, pitch bias at Eq. 23's angle "
                            f"({summary['nominal']['pitch_bias_deg']:+.2f} / {summary['reconciled']['pitch_bias_deg']:+.2f} deg)")
    if out_dir is not None:
        summary["figure"] = str(PF.fig11_elliptic_traces(combined, out_dir, name="reconcile_traces.png"))
    return summary
