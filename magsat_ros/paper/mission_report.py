"""``magsat mission report BAG [--out DIR] [--config FILE]``: the mission in the loop, from its own bag.

Read from the bag (streamed, one message at a time: memory does not grow with the mission): the truth
(orbit position and velocity, attitude, body rate), the wheel speed and boom length, the density the plant
used, the flight logic's status (pitch bias, momentum dumps) and every ground command.

The equilibrium pitch as the loop sees it, one value per simulated day: Eq. 20's condition (no net pitch
momentum over the orbits of the day) applied to the loop's own states. For every sample of the day the plant's
torque model (``core.dynamics.external_torque_B``: gravity gradient with the full inertia tensor, the panel
aerodynamics with the day's NRLMSIS density, coils off) is evaluated at the flown attitude and pitched by
+-``delta``; the day's pitch torque tau and pitch stiffness k = d tau / d theta are summed, and
theta_e = mean flown pitch - sum(tau) / sum(k) (one Newton step from the flown attitude). The environment
rows are rebuilt from the configuration at the samples' times (the plant's own environment; the rebuilt
density is checked against the recorded one). The loop's singularity is the day the summed stiffness changes
sign (attitude-dependent aero and gravity-gradient pitch stiffness equal and opposite, the seed's account of
May 1980); Eq. 23 (paper.equations) on the same days and its pole are drawn beside it, with the seed's
May 7-21, 1980.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import MagsatError

__all__ = ["MissionData", "read_mission", "equilibrium_pitch_by_day", "mission_report", "SEED_SINGULARITY"]

SEED_SINGULARITY = ("1980-05-07", "1980-05-21")
_TOPICS = {"odom": "/magsat/truth/odom", "joints": "/magsat/truth/joints", "euler": "/magsat/truth/euler_BO",
           "density": "/magsat/environment/density", "fsw": "/magsat/fsw/status"}
_GROUND = ("boom_length", "pitch_bias", "rollyaw_error_bound", "dump_band", "coils_enabled", "fsw_mode")


@dataclass
class MissionData:
    t_s: np.ndarray                   # truth sample times (s since epoch)
    r_N_m: np.ndarray                 # (n, 3)
    v_N_m_s: np.ndarray               # (n, 3)
    q_BN: np.ndarray                  # (n, 4), the plant's quaternion as on the truth topic
    omega_B: np.ndarray               # (n, 3)
    j_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    boom_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    wheel_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pitch_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))
    d_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    density: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dump_t_s: list[float] = field(default_factory=list)        # starts of momentum dumps (fsw status)
    commands: list[tuple[float, str, Any]] = field(default_factory=list)


def _stamp(m: Any) -> float:
    return float(m.header.stamp.sec) + 1e-9 * float(m.header.stamp.nanosec)


def read_mission(bag: str | Path) -> MissionData:
    """The streams the report needs, decoded one message at a time."""
    from ..bag.load import decoder_for, typestore_for
    from ..bag.reader import BagReader

    try:
        reader = BagReader(bag)
    except Exception as exc:  # noqa: BLE001 - any unreadable bag: one line
        raise MagsatError(f"{bag}: not a readable bag ({exc})") from None
    if _TOPICS["odom"] not in reader.topics or reader.topics[_TOPICS["odom"]].count == 0:
        raise MagsatError(f"{bag}: no {_TOPICS['odom']} messages (record the mission with "
                          "`magsat launch --composed --mission --record BAG`)")
    store = typestore_for(reader.topics.values())
    ground = {f"/magsat/ground/{g}": g for g in _GROUND}
    names = [t for t in list(_TOPICS.values()) + list(ground) if t in reader.topics]
    dec = {t: decoder_for(store, reader.topics[t]) for t in names}
    cols: dict[str, list[Any]] = {k: [] for k in ("t", "r", "v", "q", "w", "jt", "boom", "wheel", "et", "pitch",
                                                  "dt", "rho")}
    out = MissionData(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 4)), np.zeros((0, 3)))
    dumping = False
    for m in reader.messages(names):
        msg = dec[m.topic](m.data)
        if m.topic == _TOPICS["odom"]:
            p, tw = msg.pose.pose, msg.twist.twist
            cols["t"].append(_stamp(msg))
            cols["r"].append((p.position.x, p.position.y, p.position.z))
            cols["v"].append((tw.linear.x, tw.linear.y, tw.linear.z))
            cols["q"].append((p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))
            cols["w"].append((tw.angular.x, tw.angular.y, tw.angular.z))
        elif m.topic == _TOPICS["joints"]:
            cols["jt"].append(_stamp(msg))
            cols["boom"].append(float(msg.position[1]))
            cols["wheel"].append(float(msg.velocity[0]))
        elif m.topic == _TOPICS["euler"]:
            cols["et"].append(_stamp(msg))
            cols["pitch"].append(float(msg.vector.y))
        elif m.topic == _TOPICS["density"]:
            cols["dt"].append(m.log_time_ns * 1e-9)
            cols["rho"].append(float(msg.data))
        elif m.topic == _TOPICS["fsw"]:
            vals = {kv.key: kv.value for kv in msg.status[0].values} if msg.status else {}
            now = vals.get("dump_active") == "true"
            if now and not dumping:
                out.dump_t_s.append(_stamp(msg))
            dumping = now
        else:
            out.commands.append((m.log_time_ns * 1e-9, ground[m.topic], getattr(msg, "data", None)))
    out.t_s, out.r_N_m, out.v_N_m_s = np.array(cols["t"]), np.array(cols["r"]), np.array(cols["v"])
    out.q_BN, out.omega_B = np.array(cols["q"]), np.array(cols["w"])
    out.j_t_s, out.boom_m, out.wheel_rad_s = np.array(cols["jt"]), np.array(cols["boom"]), np.array(cols["wheel"])
    out.e_t_s, out.pitch_rad = np.array(cols["et"]), np.array(cols["pitch"])
    out.d_t_s, out.density = np.array(cols["dt"]), np.array(cols["rho"])
    return out


def _state(data: MissionData, i: int, boom_m: float, wheel_rad_s: float, jw: float) -> np.ndarray:
    from ..core.dynamics import IH, IL, IQ, IW, NX

    x = np.zeros(NX)
    x[IQ:IQ + 4] = data.q_BN[i]
    x[IW:IW + 3] = data.omega_B[i]
    x[IH] = jw * (wheel_rad_s - data.omega_B[i, 1])
    x[IL] = boom_m
    return x


def equilibrium_pitch_by_day(params: Any, data: MissionData, delta_rad: float = 1.0e-3) -> dict[str, np.ndarray]:
    """Per simulated day (see module docstring): day, flown mean pitch, theta_e, summed stiffness, and the
    largest relative difference between the rebuilt and the recorded density."""
    from ..core.dynamics import IQ, panel_geometry, physics_vector, external_torque_B
    from ..core.environment import build_environment
    from ..core.frames import dcm_from_quat, dcm_ON, euler312_from_dcm, quat_from_dcm
    from ..sim.plant import pack_environment

    pv, geom = physics_vector(params), panel_geometry(params)
    jw = float(params["wheel_inertia_kg_m2"])
    zero = np.zeros(3)
    c, s = math.cos(delta_rad), math.sin(delta_rad)
    rot = {+1: np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]]), -1: np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])}
    day = np.floor(data.t_s / 86400.0).astype(int)
    rows: dict[str, list[float]] = {"day": [], "pitch_flown_rad": [], "theta_e_rad": [], "stiffness_Nm_rad": [],
                                    "density_rebuilt_rel_diff": []}
    for d in np.unique(day):
        idx = np.nonzero(day == d)[0]
        if idx.size < 10:
            continue
        env = pack_environment(build_environment(params, data.t_s[idx]))
        tau = k = th = 0.0
        for j, i in enumerate(idx):
            boom = float(np.interp(data.t_s[i], data.j_t_s, data.boom_m)) if data.j_t_s.size else 4.7
            wheel = float(np.interp(data.t_s[i], data.j_t_s, data.wheel_rad_s)) if data.j_t_s.size else 0.0
            x = _state(data, i, boom, wheel, jw)
            row = np.ascontiguousarray(env[j])
            c_bn = dcm_from_quat(np.ascontiguousarray(x[IQ:IQ + 4]))
            th += float(euler312_from_dcm(c_bn @ dcm_ON(row[0:3], row[3:6]).T)[2])
            tau += float(external_torque_B(x, row, zero, pv, geom)[1])
            ty = []
            for sgn in (+1, -1):
                xp = x.copy()
                xp[IQ:IQ + 4] = quat_from_dcm(rot[sgn] @ c_bn)
                ty.append(float(external_torque_B(xp, row, zero, pv, geom)[1]))
            k += (ty[0] - ty[1]) / (2.0 * delta_rad)
        rel = 0.0
        if data.d_t_s.size:
            rec = np.interp(data.t_s[idx], data.d_t_s, data.density)
            reb = env[:, 6] * float(params["atmosphere_density_scale"])
            rel = float(np.max(np.abs(reb - rec) / np.maximum(np.abs(rec), 1e-300)))
        rows["day"].append(float(d))
        rows["pitch_flown_rad"].append(th / idx.size)
        rows["theta_e_rad"].append(th / idx.size - tau / k if k != 0.0 else float("nan"))
        rows["stiffness_Nm_rad"].append(k / idx.size)
        rows["density_rebuilt_rel_diff"].append(rel)
    return {key: np.array(v) for key, v in rows.items()}


def _first_sign_change(x: np.ndarray, days: np.ndarray) -> float | None:
    sg = np.sign(x)
    for i in range(1, sg.size):
        if sg[i] != 0 and sg[i - 1] != 0 and sg[i] != sg[i - 1]:
            return float(days[i])
    return None


def _eq23(params: Any, days: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from . import equations as paper
    from .scenarios import elements_on, mission_history

    hist = mission_history(params, step_days=0.5)
    th, den = [], []
    for d in days:
        when = params.epoch + timedelta(days=float(d) + 0.5)
        try:
            a, e, _ = elements_on(hist, when)
        except ValueError:
            th.append(float("nan"))
            den.append(float("nan"))
            continue
        th.append(paper.equilibrium_pitch_integral_series_rad(a, e, params))
        den.append(paper.eq23_denominator(a, e, params))
    return np.array(th), np.array(den)


def mission_report(bag: str | Path, params: Any, out_dir: str | Path | None = None) -> dict[str, Any]:
    """The report's numbers (JSON-able) and, with ``out_dir``, its figures (see ``figures.mission_figures``)."""
    data = read_mission(bag)
    eq = equilibrium_pitch_by_day(params, data)
    th23, den23 = _eq23(params, eq["day"])
    epoch = params.epoch

    def date(d: float | None) -> str | None:
        return None if d is None else (epoch + timedelta(days=d)).strftime("%Y-%m-%d")

    loop_day = _first_sign_change(eq["stiffness_Nm_rad"], eq["day"])
    eq23_day = _first_sign_change(den23, eq["day"])
    re_m = float(params["earth_radius_km"]) * 1e3
    alt_km = (np.linalg.norm(data.r_N_m, axis=1) - re_m) / 1e3
    rep: dict[str, Any] = {
        "bag": str(bag), "epoch_utc": epoch.strftime("%Y-%m-%dT%H:%M:%S"),
        "span_days": [float(data.t_s[0]) / 86400.0, float(data.t_s[-1]) / 86400.0],
        "last_date": (epoch + timedelta(seconds=float(data.t_s[-1]))).strftime("%Y-%m-%d %H:%M UTC"),
        "truth_samples": int(data.t_s.size), "days_analysed": int(eq["day"].size),
        "singularity": {"loop_date": date(loop_day), "eq23_date": date(eq23_day),
                        "seed": f"{SEED_SINGULARITY[0]} to {SEED_SINGULARITY[1]}",
                        "note": (None if loop_day is not None else
                                 "the loop's pitch stiffness kept its sign over the recorded span (the singularity "
                                 "lies beyond it, or is not reached)")},
        "equilibrium_pitch_deg": {"day": eq["day"].tolist(), "loop": np.degrees(eq["theta_e_rad"]).tolist(),
                                  "flown_mean": np.degrees(eq["pitch_flown_rad"]).tolist(),
                                  "eq23": np.degrees(th23).tolist()},
        "density_rebuilt_max_rel_diff": float(np.max(eq["density_rebuilt_rel_diff"])) if eq["day"].size else None,
        "altitude_km": {"first_day_mean": float(np.mean(alt_km[data.t_s < data.t_s[0] + 86400.0])),
                        "last_day_mean": float(np.mean(alt_km[data.t_s > data.t_s[-1] - 86400.0]))},
        "momentum_dumps": len(data.dump_t_s),
        "commands": [{"t_s": t, "date": (epoch + timedelta(seconds=t)).strftime("%Y-%m-%d %H:%M"), "topic": n,
                      "value": v} for t, n, v in data.commands],
    }
    if out_dir is not None:
        from .figures import mission_figures

        rep["figures"] = [str(p) for p in mission_figures(params, data, eq, th23, Path(out_dir), rep)]
    return rep
