"""Campaign figures (matplotlib, Agg, PNG): drift histogram, envelope of pitch-axis traces, dump counts."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .run import BatchOutput

__all__ = ["make_figures"]

_DEG = 180.0 / math.pi
_DPI = 120           # PNG resolution (figure sizes below are in inches)


def _bins(n: int) -> int:
    """Histogram bin count: Sturges' rule, log2(n) + 1."""
    return max(1, int(math.ceil(math.log2(max(n, 1)) + 1)))


def make_figures(out: BatchOutput, out_dir: str | Path, name: str) -> dict[str, str]:
    """Write the three figures into ``out_dir``; returns {figure: file name}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    n = len(out.member)
    t_day = out.t_s / 86400.0
    files: dict[str, str] = {}

    # 1. drift histogram: maximum excursion of the pitch axis from NON, and the drift rate
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].hist(out.metrics["pitch_axis_excursion_max_deg"], bins=_bins(n), color="tab:blue", edgecolor="k")
    ax[0].set_xlabel("max pitch-axis excursion from NON (deg)")
    ax[0].set_ylabel("members")
    ax[1].hist(out.metrics["pitch_axis_drift_rate_deg_day"], bins=_bins(n), color="tab:orange", edgecolor="k")
    ax[1].set_xlabel("pitch-axis drift rate, least-squares slope (deg/day)")
    ax[1].set_ylabel("members")
    for a in ax:
        a.yaxis.set_major_locator(MaxNLocator(integer=True))
    fig.suptitle(f"Campaign {name}: pitch-axis drift over {n} members")
    fig.tight_layout()
    files["drift_histogram"] = f"{name}_drift_histogram.png"
    fig.savefig(d / files["drift_histogram"], dpi=_DPI)
    plt.close(fig)

    # 2. envelope of the pitch-axis traces: RA vs Dec relative to NON, and excursion vs time (min/median/max)
    ra = out.series["ra_rel_non_rad"] * _DEG
    dec = out.series["dec_rel_non_rad"] * _DEG
    exc = out.series["pitch_axis_excursion_rad"] * _DEG
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for b in range(n):
        ax[0].plot(ra[b], dec[b], lw=0.5, alpha=0.5)
    ax[0].plot([0.0], [0.0], "k+", ms=12, label="NON")
    ax[0].set_xlabel("right ascension of +y_B minus NON's (deg)")
    ax[0].set_ylabel("declination of +y_B minus NON's (deg)")
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].legend(loc="best")
    ax[0].set_title("pitch-axis traces")
    lo, med, hi = np.nanmin(exc, axis=0), np.nanmedian(exc, axis=0), np.nanmax(exc, axis=0)
    p5, p95 = np.nanpercentile(exc, [5.0, 95.0], axis=0)
    ax[1].fill_between(t_day, lo, hi, color="tab:blue", alpha=0.2, label="min-max")
    ax[1].fill_between(t_day, p5, p95, color="tab:blue", alpha=0.4, label="5-95 %")
    ax[1].plot(t_day, med, "k", lw=1.0, label="median")
    ax[1].set_xlabel("time since epoch (days)")
    ax[1].set_ylabel("pitch-axis excursion from NON (deg)")
    ax[1].legend(loc="best")
    ax[1].set_title("envelope over members")
    fig.suptitle(f"Campaign {name}: pitch-axis envelope ({n} members)")
    fig.tight_layout()
    files["pitch_axis_envelope"] = f"{name}_pitch_axis_envelope.png"
    fig.savefig(d / files["pitch_axis_envelope"], dpi=_DPI)
    plt.close(fig)

    # 3. momentum dump counts per member
    counts = np.asarray(out.metrics["dump_count"]).astype(int)
    fig, ax = plt.subplots(figsize=(6, 4))
    edges = np.arange(counts.min(), counts.max() + 2) - 0.5
    ax.hist(counts, bins=edges, color="tab:green", edgecolor="k")
    ax.set_xlabel("momentum dumps per member (count)")
    ax.set_ylabel("members")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    days = float(t_day[-1]) if t_day.size else 0.0
    ax.set_title(f"Campaign {name}: wheel momentum dumps over {days:g} d")
    fig.tight_layout()
    files["dump_counts"] = f"{name}_dump_counts.png"
    fig.savefig(d / files["dump_counts"], dpi=_DPI)
    plt.close(fig)
    return files
