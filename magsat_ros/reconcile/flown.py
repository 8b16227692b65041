"""The nominal and the reconciled model flown with `magsat flight`: the whole flight logic, the flight's telemetry
(definitive attitude with its noise, gaps, the tachometer, the coil flags), each model's own trim length and Eq. 23
pitch bias commanded at t = 0, on the date's mean orbit from the mission replay. The pitch axis's right ascension
and declination relative to NON are computed from the flown definitive attitude and the model's ephemeris (the
diagnoser's channels), and the slow motion is measured from them as in the closed loop (``closed_loop.slow_motion``).

Each flight is written as a bag beside its model file (a ROS 2 parameter file over config/magsat.yaml), so that a
user repeats it with ``magsat flight --model DIR/<label>_model.yaml --epoch ... --commands ...`` and looks at it with
``magsat bag plot`` or ``magsat diagnose``.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from ..core.params import Params, load_params
from ..paper import scenarios as S
from ..paper.rollyaw_sim import on_date
from .closed_loop import differing_values, slow_motion

__all__ = ["FLIGHT_LABELS", "flown_comparison"]

#: the models `magsat reconcile --figures DIR` flies, each into DIR/<label>_flight
FLIGHT_LABELS = ("nominal", "reconciled")


def _fly(p: Params, hist: S.MissionHistory, date: str, days: float, seed: int) -> tuple[Any, Params, list, dict]:
    from ..diagnosis.channels import attitude_channels
    from ..core.environment import build_environment
    from ..diagnosis.flight import default_commands, flight_settings, generate_flight

    ds = on_date(p, hist, date, closed_form=False)
    q, bias = ds.params, math.degrees(ds.theta_e_rad)
    cmds = default_commands(q, flight_settings()) + [(0.0, "pitch_bias_deg", round(bias, 4))]
    fd, man = generate_flight({}, days, model=q, seed=seed, commands=cmds)
    env = build_environment(q, fd.t_s)
    att = attitude_channels(fd.q_BN, env.r_N_m, env.v_N_m_s)
    m = slow_motion(fd.t_s, np.radians(att["ra_deg"]), np.radians(att["dec_deg"]), ds.orbit_period_s)
    m.update(pitch_bias_deg=bias, boom_length_m=next((float(v) for t, n, v in cmds if n == "boom_length_m"),
                                                     float(q["trim_boom_length_initial_m"])))
    return fd, q, cmds, {"motion": m, "ra_deg": att["ra_deg"], "dec_deg": att["dec_deg"]}


def flown_comparison(models: Mapping[str, Params], hist: S.MissionHistory, date: str, days: float, seed: int,
                     out_dir: Path | None) -> dict[str, Any]:
    """Each model (label -> mission parameters) flown with `magsat flight`'s generator; per label the slow motion
    measured from its telemetry, and (with ``out_dir``) its bag, model file and commands, and one figure of both
    pitch-axis traces, ``reconcile_flight_traces.png``."""
    from ..diagnosis.bagio import write_flight_bag

    ref = load_params()
    out: dict[str, Any] = {"date": date, "days": days, "seed": seed, "flights": {}}
    traces = {}
    for label, p in models.items():
        fd, q, cmds, tr = _fly(p, hist, date, days, seed)
        traces[label] = (np.asarray(fd.t_s, dtype=float), tr["ra_deg"], tr["dec_deg"], tr["motion"])
        entry: dict[str, Any] = {**tr["motion"], "commands": [[t, n, v] for t, n, v in cmds],
                                 "telemetry_samples": int(fd.t_s.size)}
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            mf = out_dir / f"{label}_model.yaml"
            mf.write_text("# written by `magsat reconcile --figures DIR`: the " + label + " model on the " + date
                          + " mean orbit, over config/magsat.yaml\n"
                          + yaml.safe_dump({"/**": {"ros__parameters": differing_values(q, ref)}}, sort_keys=True),
                          encoding="utf-8")
            bag = out_dir / f"{label}_flight"
            write_flight_bag(fd, bag)
            entry.update(model_file=str(mf), bag=str(bag),
                         command=(f"magsat flight --model {mf} --days {days:g} --seed {seed} --commands "
                                  + ",".join(f"{t:g}:{n}={v}" for t, n, v in cmds) + f" -o {bag}"))
        out["flights"][label] = entry
    if out_dir is not None:
        out["figure"] = str(_figure(traces, date, days, out_dir / "reconcile_flight_traces.png"))
    return out


def _figure(traces: Mapping[str, tuple], date: str, days: float, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(traces), figsize=(6.0 * len(traces), 5.2), squeeze=False)
    for ax, (label, (t, ra, de, m)) in zip(axes[0], traces.items()):
        sc = ax.scatter(ra, de, c=t / 86400.0, s=1.0, cmap="viridis")
        ax.plot([m["centre_ra_deg"]], [m["trim_point_deg"]], "r+", ms=14, mew=2,
                label=f"centre {m['trim_point_deg']:+.2f} deg above NON")
        ax.plot([0.0], [0.0], "kx", ms=9, label="NON")
        ax.set_xlabel("RA(+y_B) - RA(NON) (deg)")
        ax.set_ylabel("Dec(+y_B) - Dec(NON) (deg)")
        ax.set_title(f"{label}: boom {m['boom_length_m']:.2f} m, bias {m['pitch_bias_deg']:+.2f} deg,\n"
                     f"slow period {m['long_period_days']:.2f} d ({m['sense']})")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        fig.colorbar(sc, ax=ax, label="day")
    fig.suptitle(f"Pitch-axis motion flown with magsat flight\n(definitive attitude, {date} mean orbit, {days:g} d)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
