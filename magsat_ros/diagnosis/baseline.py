"""The nominal baseline, arc by arc, through the batched simulator.

The flight span is cut into arcs of ``arc_orbits`` orbits. Each arc restarts the nominal model from the flight's own
state at the arc's start (definitive attitude as 3-1-2 angles vs O, trim-boom length, the flight-logic settings in
force from the command history) with the orbit's mean elements moved to the arc start by the same J2 secular
rates the core propagates with, so the restarted orbit is the flight's orbit. One ``simulate`` call per arc carries
every variant in its batch axis: the nominal member, the nuisance members (initial roll, pitch, yaw perturbed) and
one member per effect parameter (finite-difference signatures). Model-form effects (discrete model laws) need
their own call per arc unless the simulator has a per-member scale for them (``batch_override``).

All outputs are averaged on the diagnoser's bin grid exactly as the flight data are (``channels.bin_average``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import timedelta
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..core import orbit
from ..core.errors import MagsatError
from ..core.params import Params
from .channels import CHANNELS, attitude_pitch_rate, bin_average
from .flightdata import FlightData

__all__ = ["ArcPlan", "plan_arcs", "settings_at", "arc_params", "run_arc_members", "NUISANCE_KEYS", "baseline_params",
           "COMMAND_KEYS", "orbit_period_s"]

#: initial-state perturbations re-estimated per arc (the nuisance) and their finite-difference steps: small body
#: rotations about x, y, z (rad) and transverse body-rate errors about x and z (rad/s)
NUISANCE_KEYS = (("_rot_x", 1e-3), ("_rot_y", 1e-3), ("_rot_z", 1e-3), ("_rate_x", 2e-6), ("_rate_z", 2e-6))
STATE_WINDOW_S = 60.0   # half-width of the window the arc's initial attitude and rate are fitted on
#: ground commands of the flight logic, and the config key that holds their power-on value
COMMAND_KEYS = {"pitch_bias_deg": "pitch_bias_deg", "rollyaw_error_bound_deg": "rollyaw_error_bound_deg",
                "dump_band_rpm": "dump_band_rpm", "coils_enabled": "coils_enabled", "fsw_mode": "fsw_mode",
                "boom_length_m": "trim_boom_length_initial_m"}


@dataclass(frozen=True)
class ArcPlan:
    index: int
    t0_s: float
    t1_s: float
    edges: np.ndarray          # bin edges (absolute s since the flight epoch)
    init: dict[str, float]     # initial_* overrides from the flight's state at t0
    settings: dict[str, Any]   # flight-logic settings in force at t0 (config keys)
    commands: list[tuple[float, str, Any]]  # commands inside the arc, times relative to t0
    x0: np.ndarray | None = None            # the flight's state at t0 (q_BN, omega_BN_B, h_wheel, boom)


def orbit_period_s(params: Params) -> float:
    el = orbit.elements_from_params(params)
    return orbit.period_s(el.a_m, el.mu_m3_s2)


def baseline_params(model: Params) -> Params:
    """The model as an expected-value simulator: sensor noise and quantization off (the flight keeps them)."""
    return model.replace(ir_noise_deg=0.0, gyro_noise_deg_s=0.0, ir_quantization_deg=0.0, tach_quantization_rpm=0.0)


def arc_params(model: Params, t0_s: float) -> Params:
    """The model restarted at t0: epoch moved by t0, mean elements moved by the J2 secular rates (core.orbit)."""
    if t0_s == 0.0:
        return model
    el = orbit.elements_from_params(model)
    n = math.sqrt(el.mu_m3_s2 / el.a_m ** 3)
    if el.j2 != 0.0:
        wd, pd, md = (float(x) for x in orbit.j2_secular_rates(el.a_m, el.e, el.i_rad, el.mu_m3_s2, el.j2,
                                                               el.earth_radius_m))
    else:
        wd = pd = md = 0.0
    if model["orbit_drag_decay_enabled"]:
        raise MagsatError("diagnosis arcs need orbit_drag_decay_enabled: false in the model (mean elements per arc "
                          "would otherwise need the decayed a and e)")
    epoch = model.epoch + timedelta(seconds=float(t0_s))
    return model.replace(
        epoch_utc=epoch.strftime("%Y-%m-%dT%H:%M:%S.%f"),
        orbit_raan_deg=math.degrees(el.raan_rad + wd * t0_s) % 360.0,
        orbit_arg_perigee_deg=math.degrees(el.argp_rad + pd * t0_s) % 360.0,
        orbit_mean_anomaly_deg=math.degrees(el.M0_rad + (n + md) * t0_s) % 360.0)


def plan_arcs(flight: FlightData, channels_flight: Mapping[str, np.ndarray], t_bins_s: np.ndarray,
              model: Params, arc_s: float, bin_s: float, t_start_s: float, t_end_s: float) -> list[ArcPlan]:
    """Arcs of length arc_s covering [t_start, t_end) on the bin grid; initial state from the flight.

    ``channels_flight`` are the flight's binned channels on bin starts ``t_bins_s`` (roll/pitch/yaw give the
    arc's initial 3-1-2 angles, from the first bin with data). An arc that starts inside a telemetry gap (no
    definitive attitude within ``STATE_WINDOW_S`` of its start: ``estimate_state`` gives None) cannot be started
    from the flight's state and is left out; the arcs kept are numbered consecutively.
    """
    n_bins_arc = max(int(round(arc_s / bin_s)), 4)
    i0 = int(np.searchsorted(t_bins_s, t_start_s - 1e-6))
    i1 = int(np.searchsorted(t_bins_s, t_end_s - 1e-6))
    arcs = []
    k = 0
    for a in range(i0, i1, n_bins_arc):
        b = min(a + n_bins_arc, i1)
        if b - a < n_bins_arc // 2:
            break
        t0 = float(t_bins_s[a])
        init = {}
        for key, ch in (("initial_roll_deg", "roll_deg"), ("initial_pitch_deg", "pitch_deg"),
                        ("initial_yaw_deg", "yaw_deg")):
            x = channels_flight[ch][a:b]
            j = np.flatnonzero(np.isfinite(x))
            init[key] = float(x[j[0]]) if j.size else 0.0
        settings = settings_at(flight, t0)
        cmds = [(t - t0, name, value) for t, name, value in flight.commands if t0 < t < t0 + (b - a) * bin_s]
        edges = np.concatenate([t_bins_s[a:b], [t_bins_s[b - 1] + bin_s]])
        x0 = estimate_state(flight, t0, model, settings.get("trim_boom_length_initial_m"))
        if x0 is None:
            continue
        arcs.append(ArcPlan(k, t0, float(edges[-1]), edges, init, settings, cmds, x0))
        k += 1
    return arcs


def settings_at(flight: FlightData, t_s: float) -> dict[str, Any]:
    """The flight-logic settings in force at t_s (config keys): the ground commands up to it, and the boom length
    the flight telemetered then (a graph's bag carries its boom as telemetry, not as a command)."""
    settings: dict[str, Any] = {}
    for t, name, value in flight.commands:
        if t <= t_s and name in COMMAND_KEYS:
            settings[COMMAND_KEYS[name]] = value
    boom = flight.boom_at(t_s)
    if np.isfinite(boom):
        settings["trim_boom_length_initial_m"] = boom
    return settings


SimulateFn = Callable[..., Any]


def estimate_state(flight: FlightData, t0_s: float, model: Params, boom_m: float | None) -> np.ndarray | None:
    """The flight's state at t0 from its telemetry: attitude and body rate fitted to the definitive attitude.

    On the samples within +-STATE_WINDOW_S of t0 the body rotation since a reference sample, phi(t) (rotation
    vector of dcm_B0N dcm_BN(t)^T, body-0 components), is fitted by a + omega tau + alpha tau^2 / 2 (least
    squares); q_BN(t0) is the reference turned by phi(t0), omega_BN_B(t0) = omega + alpha (t0 - t_ref).
    The wheel momentum follows from the tachometer (speed relative to the body, docs/INTERFACES.md):
    h = J_w (Omega_rel - omega_y). Where fewer than 4 samples lie in the window (a sparse cadence) the 8 nearest
    are used. Returns None when t0 lies inside a telemetry gap (no sample within STATE_WINDOW_S of it, or within
    one median sample spacing where that is longer): a state extrapolated across a gap of minutes starts the arc
    degrees away from the flight (the fit is one-sided there), and the arc diverges for any model.
    """
    from scipy.spatial.transform import Rotation

    from ..core.dynamics import IH, IL, IQ, IW, NX, RPM_PER_RAD_S
    from ..core.frames import dcm_from_quat, quat_from_dcm

    if flight.t_s.size < 4:
        return None
    dist = np.abs(flight.t_s - t0_s)
    cadence_s = float(np.median(np.diff(flight.t_s)))
    if float(dist.min()) > max(STATE_WINDOW_S, cadence_s):
        return None          # t0 inside a telemetry gap: the state there would be an extrapolation across it
    sel = np.flatnonzero(dist <= STATE_WINDOW_S)
    if sel.size < 4:         # a sparse cadence: the 8 nearest samples
        sel = np.sort(np.argsort(dist)[:8])
    ref = sel[np.argmin(np.abs(flight.t_s[sel] - t0_s))]
    c0 = dcm_from_quat(np.ascontiguousarray(flight.q_BN[ref], dtype=float))
    tau = flight.t_s[sel] - flight.t_s[ref]
    phi = np.array([Rotation.from_matrix(c0 @ dcm_from_quat(np.ascontiguousarray(flight.q_BN[i], dtype=float)).T)
                    .as_rotvec() for i in sel])
    A = np.stack([np.ones_like(tau), tau, 0.5 * tau * tau], axis=1) if sel.size >= 6 else \
        np.stack([np.ones_like(tau), tau], axis=1)
    coef = np.linalg.lstsq(A, phi, rcond=None)[0]
    dt0 = t0_s - flight.t_s[ref]
    phi0 = coef[0] + coef[1] * dt0 + (0.5 * coef[2] * dt0 * dt0 if coef.shape[0] > 2 else 0.0)
    w0 = coef[1] + (coef[2] * dt0 if coef.shape[0] > 2 else 0.0)
    c_t0 = Rotation.from_rotvec(phi0).as_matrix().T @ c0
    x = np.zeros(NX)
    x[IQ:IQ + 4] = quat_from_dcm(np.ascontiguousarray(c_t0))
    x[IW:IW + 3] = w0
    w_rel = flight.wheel_at(t0_s)
    if not np.isfinite(w_rel):
        w_rel = float(model["wheel_speed_nominal_rpm"])
    x[IH] = float(model["wheel_inertia_kg_m2"]) * (w_rel / RPM_PER_RAD_S - x[IW + 1])
    x[IL] = float(boom_m) if boom_m is not None and np.isfinite(boom_m) else float(model["trim_boom_length_initial_m"])
    return x


def perturbed_state(x0: np.ndarray, member: Mapping[str, float]) -> np.ndarray:
    """x0 with the nuisance perturbations of one member: body rotations _rot_* (rad), body-rate errors _rate_*."""
    from scipy.spatial.transform import Rotation

    from ..core.dynamics import IQ, IW
    from ..core.frames import dcm_from_quat, quat_from_dcm

    x = x0.copy()
    rot = np.array([member.get("_rot_x", 0.0), member.get("_rot_y", 0.0), member.get("_rot_z", 0.0)])
    if np.any(rot != 0.0):
        c = Rotation.from_rotvec(rot).as_matrix().T @ dcm_from_quat(np.ascontiguousarray(x0[IQ:IQ + 4]))
        x[IQ:IQ + 4] = quat_from_dcm(np.ascontiguousarray(c))
    x[IW] += member.get("_rate_x", 0.0)
    x[IW + 2] += member.get("_rate_z", 0.0)
    return x


def _settings_params(p: Params, settings: Mapping[str, Any]) -> Params:
    ov = {}
    for k, v in settings.items():
        ov[k] = bool(v) if k == "coils_enabled" else (str(v) if k == "fsw_mode" else float(v))
    if "trim_boom_length_initial_m" in ov:
        ov["trim_boom_length_initial_m"] = min(ov["trim_boom_length_initial_m"], p["trim_boom_length_max_m"])
    return p.replace(**ov) if ov else p


def run_arc_members(simulate: SimulateFn, model: Params, arc: ArcPlan, members: Sequence[Mapping[str, float]],
                    record_every: int, global_overrides: Mapping[str, Any] | None = None,
                    env_cache: dict[Any, Any] | None = None, x0s: Sequence[np.ndarray | None] | None = None
                    ) -> np.ndarray:
    """Simulate every member on one arc; returns binned channels (B, n_bins, len(CHANNELS)).

    ``members``: per-member overrides (the arc's initial state is added to each). ``global_overrides`` (config
    keys) apply to all members of this call, e.g. a model-form switch. ``env_cache``: a dict kept by the caller
    for one flight; the arc's environment table (``sim.plant.EnvironmentChunks``) is built once per (arc, global
    overrides) and handed to ``simulate`` again on every later call (the passes simulate the same arcs many
    times). ``x0s``: one initial state per member instead of the arc's (each member's perturbations added).
    """
    p = arc_params(model, arc.t0_s)
    p = _settings_params(p, arc.settings)
    if global_overrides:
        p = p.replace(**dict(global_overrides))
    B = len(members)
    keys = sorted({k for m in members for k in m if not k.startswith("_")})
    mo = {k: np.asarray([m[k] if k in m else _default(p, k) for m in members], dtype=float) for k in keys}
    span_s = arc.t1_s - arc.t0_s
    days = span_s / 86400.0
    if arc.x0 is None:
        raise MagsatError(f"arc at t = {arc.t0_s:.0f} s: no definitive attitude within reach to start from")
    starts = [arc.x0 if x0s is None or x0s[i] is None else x0s[i] for i in range(B)]
    states = np.stack([perturbed_state(x, m) for x, m in zip(starts, members)])
    kw: dict[str, Any] = {}
    if env_cache is not None:
        from ..sim.plant import EnvironmentChunks
        # per-member keys never shape the environment (the simulator builds one table for all members), so
        # the arc and the call-wide overrides identify it
        key = (arc.index, arc.t0_s, tuple(sorted((k, repr(v)) for k, v in (global_overrides or {}).items())))
        if key not in env_cache:
            env_cache[key] = EnvironmentChunks(p)
        kw["environment"] = env_cache[key]
    res = simulate(p, days, seeds=[0] * B, member_overrides=mo, record_every=record_every,
                   commands=list(arc.commands), initial_x=states, **kw)
    return sim_channels(res, arc.edges - arc.t0_s)


def _default(p: Params, key: str) -> float:
    if key == "srp_scale":
        return 1.0 if p["srp_enabled"] else 0.0
    if key == "boom_length_cmd_m":
        return float(p["trim_boom_length_initial_m"])
    return float(p[key])


def sim_channels(res: Any, edges_rel_s: np.ndarray) -> np.ndarray:
    """SimResult -> binned channels (B, n_bins, C) in the order of CHANNELS."""
    t = np.asarray(res.t_s, dtype=float)
    eul = np.asarray(res.euler_BO_rad)                   # (B, T, 3): psi, phi, theta
    B = eul.shape[0]
    cols = np.empty((B, t.size, len(CHANNELS)))
    cols[:, :, 0] = np.degrees(res.ra_rel_non_rad)
    cols[:, :, 1] = np.degrees(res.dec_rel_non_rad)
    cols[:, :, 2] = np.degrees(eul[:, :, 1])
    cols[:, :, 3] = np.degrees(eul[:, :, 2])
    cols[:, :, 4] = np.degrees(eul[:, :, 0])
    cols[:, :, 5] = np.asarray(res.wheel_speed_rpm)
    cols[:, :, 6] = np.any(np.asarray(res.coil_firing) != 0, axis=2).astype(float)
    # sensor channels: the simulated sensors' outputs minus the simulated attitude, formed exactly as from the
    # flight's telemetry (channels.SENSOR_CHANNELS); the recorded attitude plays the definitive attitude
    meas = np.asarray(res.meas, dtype=float)
    q = np.asarray(res.q_BN, dtype=float)
    d_ang = meas[:, :, 0:2] - eul[:, :, 1:3]
    cols[:, :, 7:9] = np.degrees((d_ang + np.pi) % (2 * np.pi) - np.pi)
    for b in range(B):
        cols[b, :, 9] = np.degrees(meas[b, :, 2] - attitude_pitch_rate(t, q[b]))
    out = np.empty((B, edges_rel_s.size - 1, len(CHANNELS)))
    for b in range(B):
        out[b], _ = bin_average(t, cols[b], edges_rel_s)
    return out
