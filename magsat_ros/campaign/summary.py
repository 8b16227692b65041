"""Campaign summary: statistics of every metric over the members, as a dict and as a rich table."""
from __future__ import annotations

import io
from typing import Any

import numpy as np

from .run import BatchOutput

__all__ = ["summary_stats", "render_table", "SUMMARY_METRICS"]

# metrics shown in the table, in this order (every metric is in the JSON report)
SUMMARY_METRICS = (
    "pitch_axis_excursion_max_deg", "pitch_axis_excursion_final_deg", "pitch_axis_drift_rate_deg_day",
    "pitch_error_std_deg", "pitch_error_max_abs_deg", "ra_rel_non_min_deg", "ra_rel_non_max_deg",
    "dec_rel_non_min_deg", "dec_rel_non_max_deg", "wheel_speed_min_rpm", "wheel_speed_max_rpm", "dump_count",
    "dump_duty", "coil_duty_x", "coil_duty_y", "coil_duty_z", "boom_length_final_m",
)
_PCT = (5.0, 50.0, 95.0)


def _stats(v: np.ndarray) -> dict[str, float]:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"n": 0}
    p5, p50, p95 = np.percentile(v, _PCT)
    return {"n": int(v.size), "mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()),
            "p5": float(p5), "median": float(p50), "p95": float(p95), "max": float(v.max())}


def summary_stats(out: BatchOutput) -> dict[str, Any]:
    """{"metrics": {name: stats}, "inputs": {key: stats}} over the members (stats: n, mean, std, min, p5,
    median, p95, max; NaNs left out)."""
    return {"metrics": {k: _stats(v) for k, v in out.metrics.items()},
            "inputs": {k: _stats(v) for k, v in out.inputs.items()}}


def render_table(stats: dict[str, Any], title: str, width: int = 120) -> str:
    """The summary as a rich table (plain text, no colour codes): drawn inputs, then metrics."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, title_justify="left")
    table.add_column("quantity (unit in the name)", no_wrap=True)
    for c in ("mean", "std", "min", "p5", "median", "p95", "max"):
        table.add_column(c, justify="right")

    def row(name: str, s: dict[str, float]) -> None:
        if s.get("n", 0) == 0:
            table.add_row(name, *["-"] * 7)
        else:
            table.add_row(name, *(f"{s[c]:.4g}" for c in ("mean", "std", "min", "p5", "median", "p95", "max")))

    for k, s in stats["inputs"].items():
        row(f"input {k}", s)
    table.add_section()
    for k in SUMMARY_METRICS:
        if k in stats["metrics"]:
            row(k, stats["metrics"][k])
    buf = io.StringIO()
    Console(file=buf, width=width, color_system=None, force_terminal=False).print(table)
    return buf.getvalue()
