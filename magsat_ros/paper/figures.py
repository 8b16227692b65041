"""PNG figures of `magsat paper` (matplotlib, Agg backend): the seed's Figs. 4-6 and 8-11 reproduced.

- ``fig6_equilibrium_pitch_mission``: integral pitch equilibrium angle (Eq. 23) over the mission life, driven
  by the env's drag-decay replay from launch to reentry, for the Ixz sweep; the seed's May 7-21 window shaded.
- ``fig4_5_instantaneous_pitch``: instantaneous pitch equilibrium (Eqs. 16-18) over one orbit on the six dates
  of the seed's Figs. 4 and 5.
- ``fig8_11_pitch_axis_traces``: pitch-axis right ascension vs declination relative to NON for the boom lengths
  of Figs. 8-11, nonlinear simulation with the closed form (Eqs. 33-37) overlaid.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..core.params import Params
from . import equations as paper
from . import scenarios as S

__all__ = ["fig6_equilibrium_pitch_mission", "fig4_5_instantaneous_pitch", "fig8_11_pitch_axis_traces", "mission_figures",
           "fig11_elliptic_traces"]


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _break_poles(y: np.ndarray, limit: float) -> np.ndarray:
    """NaN where |y| exceeds the plotted range, so a pole is not drawn as a vertical line."""
    y = np.array(y, dtype=float)
    y[np.abs(y) > limit] = np.nan
    return y


def fig6_equilibrium_pitch_mission(params: Params, hist: S.MissionHistory, out_dir: Path,
                                   singularity: Any = None, ylim_deg: float = 15.0) -> Path:
    """Eq. 23 (printed series) on every sample of the mission replay, one curve per Ixz of the sweep."""
    plt = _plt()
    dates = hist.dates()
    fig, (ax, axh) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    for ixz in params["paper_Ixz_sweep_kg_m2"]:
        th = np.degrees([paper.equilibrium_pitch_integral_series_rad(a, e, params, Ixz_kg_m2=ixz)
                         for a, e in zip(hist.a_m, hist.e)])
        lw = 2.2 if ixz == params["paper_Ixz_figures_kg_m2"] else 1.0
        ax.plot(dates, _break_poles(th, ylim_deg), lw=lw, label=f"Ixz = {ixz:+.1f} kg m$^2$")
    lo, hi = S.utc("1980-05-07"), S.utc("1980-05-21")
    ax.axvspan(lo, hi, color="0.85", label="seed: singularity May 7-21, 1980")
    if singularity is not None:
        ax.axvline(singularity, color="k", ls=":", lw=1, label=f"Eq. 23 pole {singularity:%b %d}")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_ylim(-ylim_deg, ylim_deg)
    ax.set_ylabel("integral pitch equilibrium angle (deg)")
    ax.set_title("Pitch equilibrium angle over the mission life (Eq. 23, cf. seed Fig. 6)")
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    axh.plot(dates, hist.perigee_km, label="perigee")
    axh.plot(dates, hist.apogee_km, label="apogee")
    axh.set_ylabel("altitude (km)")
    axh.set_xlabel(f"date (launch {hist.epoch:%Y-%m-%d} to reentry {hist.reentry_utc:%Y-%m-%d}; "
                   f"Cd A/m = {params['orbit_cd_area_over_mass_m2_kg']:.4f} m$^2$/kg)")
    axh.legend(fontsize=8)
    axh.grid(alpha=0.3)
    fig.autofmt_xdate()
    fig.tight_layout()
    path = Path(out_dir) / "fig6_equilibrium_pitch_mission.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig4_5_instantaneous_pitch(params: Params, hist: S.MissionHistory, out_dir: Path,
                               ylim_deg: float = 30.0) -> Path:
    """Eqs. 16-18 over one orbit (mean anomaly 0-360 deg) on the dates of Figs. 4 and 5."""
    plt = _plt()
    M = np.radians(np.linspace(0.0, 360.0, 721))
    M24 = np.radians(np.arange(24) * 15.0)
    ixz = float(params["paper_Ixz_figures_kg_m2"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, dates, fig_no in ((axes[0], S.SEED_DATES_FIG4, 4), (axes[1], S.SEED_DATES_FIG5, 5)):
        peak = 0.0
        for d in dates:
            a, e, _ = S.elements_on(hist, S.utc(d))
            th = np.degrees(paper.equilibrium_pitch_instantaneous_rad(M, a, e, params, Ixz_kg_m2=ixz))
            th24 = np.degrees(paper.equilibrium_pitch_instantaneous_rad(M24, a, e, params, Ixz_kg_m2=ixz))
            big = np.abs(th24).max() > ylim_deg
            avg = "mean not shown (large values)" if big else f"24-point mean {th24.mean():+.2f} deg"
            peak = max(peak, float(np.nanmax(np.abs(_break_poles(th, ylim_deg)))))
            ax.plot(np.degrees(M), _break_poles(th, ylim_deg),
                    label=f"{d} (h {a / 1e3 - float(params['earth_radius_km']):.0f} km, e {e:.4f}); {avg}")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlim(0, 360)
        ax.set_xticks(range(0, 361, 60))
        lim = ylim_deg if peak > ylim_deg / 3 else max(1.0, 1.6 * peak)
        ax.set_ylim(-lim, lim)
        ax.set_ylabel("instantaneous pitch equilibrium (deg)")
        ax.set_xlabel("mean anomaly (deg)")
        ax.set_title(f"cf. seed Fig. {fig_no}")
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Instantaneous pitch equilibrium over one orbit (Eqs. 16-18), Ixz = {ixz:+.1f} kg m$^2$, "
                 f"trim boom {float(params['trim_boom_length_initial_m']):.1f} m")
    fig.tight_layout()
    path = Path(out_dir) / "fig4_5_instantaneous_pitch.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig8_11_pitch_axis_traces(cmp: dict[str, Any], out_dir: Path) -> Path:
    """Pitch-axis traces on the celestial sphere relative to NON (RA to the right, Dec up: the view from
    outside the sphere along +y), simulation solid, seed closed form dashed, one panel per boom length."""
    plt = _plt()
    keys = list(cmp["traces"])
    n = len(keys)
    cols = 2
    rows = (n + 1) // 2
    fig, axes = plt.subplots(rows, cols, figsize=(11, 5 * rows))
    axes = np.atleast_1d(axes).ravel()
    t_days = np.asarray(cmp["t_s"]) / 86400.0
    for ax, key in zip(axes, keys):
        tr = cmp["traces"][key]
        ax.plot(np.degrees(tr["alpha_sim"]), np.degrees(tr["delta_sim"]), lw=0.8, label="nonlinear simulation")
        ax.plot(np.degrees(tr["alpha_cf"]), np.degrees(tr["delta_cf"]), "--", lw=0.8,
                label="closed form, Eqs. 33-37")
        for day in range(0, int(t_days[-1]) + 1):
            j = int(np.searchsorted(t_days, day))
            if j < t_days.size:
                ax.annotate(str(day), (math.degrees(tr["alpha_sim"][j]), math.degrees(tr["delta_sim"][j])),
                            fontsize=11, color="C3", fontweight="bold")
        ax.plot([0], [0], "k+", ms=10)
        ax.plot([0], [tr["delta_f_deg"]], "kx", ms=7, label=f"delta_f = {tr['delta_f_deg']:.2f} deg (Eq. 36)")
        ax.set_xlabel("right ascension relative to NON (deg)")
        ax.set_ylabel("declination relative to NON (deg)")
        ax.set_title(f"boom {key}\nRMS sim - closed form: {cmp['rms_first_orbit_deg'][key]:.2f} deg first orbit, "
                     f"{cmp['rms_deg'][key]:.2f} deg over {cmp['days']:g} d", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=9, bbox_to_anchor=(0.5, 0.965))
    fig.suptitle(f"Pitch-axis motion relative to NON, {cmp['days']:g} days, circular "
                 f"{cmp['altitude_km']:.0f}-km orbit, coils off (cf. seed Figs. 8-11; red numbers = day)")
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    path = Path(out_dir) / "fig8_11_pitch_axis_traces.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig11_elliptic_traces(ell: dict[str, Any], out_dir: Path, name: str = "fig11_elliptic_traces.png") -> Path:
    """Pitch-axis traces on the replay's elliptic orbit of one date (cf. seed Fig. 11), simulation solid,
    circular closed form with the orbit-averaged P_d dashed, day numbers in red. ``ell`` may hold a
    ``suptitle`` of its own."""
    plt = _plt()
    keys = list(ell["traces"])
    fig, axes = plt.subplots(1, len(keys), figsize=(5.2 * len(keys), 5.4))
    axes = np.atleast_1d(axes)
    t_days = np.asarray(ell["t_s"]) / 86400.0
    for ax, key in zip(axes, keys):
        tr = ell["traces"][key]
        gone = tr["day_beyond_30_deg"]
        # once the attitude is lost the trace is noise: draw it up to the first pass beyond 30 deg
        n = t_days.size if gone is None else int(np.searchsorted(t_days, gone)) + 1
        ax.plot(np.degrees(tr["alpha_sim"][:n]), np.degrees(tr["delta_sim"][:n]), lw=0.8, label="nonlinear simulation")
        ax.plot(np.degrees(tr["alpha_cf"][:n]), np.degrees(tr["delta_cf"][:n]), "--", lw=0.8,
                label="closed form (circular, orbit-averaged P_d)")
        for day in range(0, int(t_days[n - 1]) + 1):
            j = int(np.searchsorted(t_days, day))
            if j < n:
                ax.annotate(str(day), (math.degrees(tr["alpha_sim"][j]), math.degrees(tr["delta_sim"][j])),
                            fontsize=11, color="C3", fontweight="bold")
        ax.plot([0], [0], "k+", ms=10)
        ax.set_title(f"boom {key}\nlargest distance from NON {tr['max_distance_deg']:.1f} deg"
                     + (f"\nbeyond 30 deg on day {gone:.2f}: drawn up to there" if gone is not None else ""), fontsize=9)
        ax.set_xlabel("right ascension relative to NON (deg)")
        ax.set_ylabel("declination relative to NON (deg)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=2, fontsize=9, bbox_to_anchor=(0.5, 0.93))
    fig.suptitle(ell.get("suptitle") or
                 f"Pitch-axis motion on the {ell['date']} mean orbit ({ell['perigee_km']:.0f} x {ell['apogee_km']:.0f} km), "
                 f"coils off, pitch bias {ell['pitch_bias_deg']:+.3f} deg (Eq. 23) (cf. seed Fig. 11)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.88))
    path = Path(out_dir) / name
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _save_dated(fig: Any, path: Path) -> Path:
    """A figure with dates on its x axis, laid out and written as PNG; closed."""
    import matplotlib.pyplot as plt

    fig.autofmt_xdate()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def mission_figures(params: Params, data: Any, eq: dict[str, np.ndarray], th23: np.ndarray, out_dir: Path,
                    rep: dict[str, Any]) -> list[Path]:
    """The mission in the loop (``magsat mission report``): equilibrium pitch vs Eq. 23 (cf. seed Fig. 6), the
    pitch-axis drift (RA, Dec of +y_B relative to NON), wheel speed and dumps, altitude and density; the ground
    commands as vertical markers on each."""
    from datetime import timedelta

    from ..core.frames import dcm_from_quat, pitch_axis_ra_dec_rel_non

    plt = _plt()
    out_dir.mkdir(parents=True, exist_ok=True)
    ep = params.epoch

    def dates(t_s: np.ndarray) -> list[Any]:
        return [ep + timedelta(seconds=float(t)) for t in t_s]

    def markers(ax: Any) -> None:
        for i, (t, name, v) in enumerate(data.commands):
            ax.axvline(ep + timedelta(seconds=t), color="tab:purple", lw=0.7, ls="--",
                       label="ground command" if i == 0 else None)
            ax.annotate(f"{name} {v:g}" if isinstance(v, float) else f"{name} {v}",
                        (ep + timedelta(seconds=t), 1.0), xycoords=("data", "axes fraction"), rotation=90,
                        fontsize=6, va="top", ha="right", color="tab:purple")

    paths = []
    # 1. equilibrium pitch
    fig, ax = plt.subplots(figsize=(9, 5))
    dd = dates(eq["day"] * 86400.0 + 43200.0)
    ax.plot(dd, np.degrees(eq["theta_e_rad"]), "o-", ms=3, label="loop: theta_e from its own states (Eq. 20)")
    ax.plot(dd, np.degrees(eq["pitch_flown_rad"]), lw=1, color="0.4", label="loop: daily mean pitch flown")
    ax.plot(dd, _break_poles(np.degrees(th23), 15.0), lw=1.5, color="tab:red", label="Eq. 23 (paper.equations)")
    lo, hi = S.utc("1980-05-07"), S.utc("1980-05-21")
    ax.axvspan(lo, hi, color="0.85", label="seed: singularity May 7-21, 1980")
    sing = rep["singularity"]["loop_date"]
    if sing:
        ax.axvline(S.utc(sing), color="k", ls=":", label=f"loop: singularity {sing}")
    markers(ax)
    ax.set_ylim(-15, 15)
    ax.set_ylabel("equilibrium pitch (deg)")
    ax.set_title("Equilibrium pitch in the loop vs Eq. 23 (cf. seed Fig. 6)")
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(alpha=0.3)
    paths.append(_save_dated(fig, out_dir / "mission_equilibrium_pitch.png"))
    # 2. pitch-axis drift
    ra, dec = [], []
    for q, r, v in zip(data.q_BN, data.r_N_m, data.v_N_m_s):
        a, d = pitch_axis_ra_dec_rel_non(dcm_from_quat(np.ascontiguousarray(q)), r, v)
        ra.append(a)
        dec.append(d)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    td = dates(data.t_s)
    a1.plot(td, np.degrees(ra), lw=0.4, label="RA - RA(NON)")
    a1.plot(td, np.degrees(dec), lw=0.4, label="Dec - Dec(NON)")
    markers(a1)
    a1.set_ylabel("pitch axis relative to NON (deg)")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    sc = a2.scatter(np.degrees(ra), np.degrees(dec), c=data.t_s / 86400.0, s=1, cmap="viridis")
    fig.colorbar(sc, ax=a2, label="day")
    a2.set_xlabel("RA rel. NON (deg)")
    a2.set_ylabel("Dec rel. NON (deg)")
    a2.set_title("pitch-axis drift", fontsize=9)
    paths.append(_save_dated(fig, out_dir / "mission_pitch_axis_drift.png"))
    # 3. wheel and dumps; 4. altitude and density
    fig, (w, h) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    w.plot(dates(data.j_t_s), data.wheel_rad_s * 60.0 / (2 * np.pi), lw=0.5, label="wheel speed (rpm)")
    for i, t in enumerate(data.dump_t_s):
        w.axvline(ep + timedelta(seconds=t), color="tab:orange", lw=0.4, label="momentum dump" if i == 0 else None)
    markers(w)
    w.set_ylabel("wheel speed rel. body (rpm)")
    w.legend(fontsize=7)
    w.grid(alpha=0.3)
    alt = (np.linalg.norm(data.r_N_m, axis=1) - float(params["earth_radius_km"]) * 1e3) / 1e3
    h.plot(td, alt, lw=0.4, color="tab:blue")
    h.set_ylabel("altitude (km)")
    h2 = h.twinx()
    h2.semilogy(dates(data.d_t_s), data.density, lw=0.4, color="tab:green")
    h2.set_ylabel("density (kg/m$^3$)", color="tab:green")
    h.grid(alpha=0.3)
    paths.append(_save_dated(fig, out_dir / "mission_wheel_altitude_density.png"))
    return paths
