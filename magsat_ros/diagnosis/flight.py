"""Synthetic flight data with withheld effects (`magsat flight`).

Truth model = the nominal ("prelaunch") model of config/nominal_model.yaml with the named effects switched on, run
by the batched simulator at a finer numerical resolution (``flight.dynamics_substeps`` RK4 substeps per control
period, finer IGRF tabulation), with the sensors' noise, biases and quantization on (they feed the flight logic as
in flight). From the truth the telemetry is made as a spacecraft would deliver it: the definitive attitude (star
cameras) with ``attitude_definitive_noise_arcsec`` (1 sigma per axis, body frame), the quantized wheel
tachometer, coil on/off flags, boom length, the sensor outputs the flight logic used (IR scanner roll/pitch and
pitch-gyro rate, with their noise, biases and quantization, as Magsat downlinked them), and data gaps (``flight.gaps_per_day``). With no effect named the
truth differs from the nominal model only by numerical resolution and noise: a true null.

The labels (effects, values, seed) go to a separate manifest (JSON), never into the telemetry.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.errors import MagsatError
from ..core.params import Params, parse_utc
from .effects import effects_config_path, nominal_params
from .flightdata import FlightData
from .trim import zero_bias_boom_length_m

__all__ = ["flight_settings", "default_commands", "generate_flight", "write_manifest", "read_manifest"]


def flight_settings(path: str | Path | None = None) -> dict[str, Any]:
    import yaml
    with open(path or effects_config_path(), encoding="utf-8") as f:
        return dict(yaml.safe_load(f).get("flight") or {})


def default_commands(model: Params, settings: Mapping[str, Any]) -> list[tuple[float, str, Any]]:
    """The flight's ground commands at t = 0 (boom at the model's trim length, the roll-yaw bound)."""
    cmds: list[tuple[float, str, Any]] = []
    if settings.get("boom") == "model_trim":
        L = zero_bias_boom_length_m(model)
        if math.isfinite(L):
            cmds.append((0.0, "boom_length_m", round(L, 3)))
    elif isinstance(settings.get("boom"), (int, float)):
        cmds.append((0.0, "boom_length_m", float(settings["boom"])))
    if "rollyaw_error_bound_deg" in settings:
        cmds.append((0.0, "rollyaw_error_bound_deg", float(settings["rollyaw_error_bound_deg"])))
    return cmds


def with_default_commands(model: Params, user: list[tuple[float, str, Any]]) -> list[tuple[float, str, Any]]:
    """The user's commands with the flight's default power-on commands (``default_commands``) for every setting
    the user does not give at t = 0, in time order."""
    given0 = {n for t, n, _ in user if t == 0.0}
    return sorted([c for c in default_commands(model, flight_settings()) if c[1] not in given0] + list(user),
                  key=lambda c: c[0])


def generate_flight(effects: Mapping[str, Any], days: float, epoch_utc: str | None = None, seed: int = 0,
                    model: Params | None = None, commands: list[tuple[float, str, Any]] | None = None,
                    settings: Mapping[str, Any] | None = None, simulate: Any = None,
                    progress: Any = None, faults: list[dict[str, Any]] | None = None
                    ) -> tuple[FlightData, dict[str, Any]]:
    """Simulate the truth and make its telemetry. Returns (flight data, manifest dict).

    ``faults``: truth-only scheduled faults (``core.faults`` entries), e.g. a time-varying sensor bias; they go to
    the manifest, never into the telemetry.
    """
    if simulate is None:
        from ..sim import simulate as _sim
        simulate = _sim
    st = dict(flight_settings()) if settings is None else dict(settings)
    base = model if model is not None else nominal_params()
    if epoch_utc:
        try:
            parse_utc(epoch_utc)
        except ValueError:
            raise MagsatError(f"--epoch: {epoch_utc!r} is not an ISO-8601 UTC time (e.g. 1979-11-15T00:00:00)") from None
        base = base.replace(epoch_utc=epoch_utc)
    if not (0.0 < float(days) <= 60.0):
        raise MagsatError(f"--days: {days!r} is out of range (0, 60]")
    cmds = default_commands(base, st) if commands is None else list(commands)
    # the power-on boom length is the first boom command's (no deploy transient at t = 0)
    power_on: dict[str, Any] = {}
    for t, name, value in cmds:
        if t == 0.0 and name == "boom_length_m":
            power_on["trim_boom_length_initial_m"] = float(value)
    truth = base.replace(**power_on, **dict(effects))
    truth = truth.replace(dynamics_substeps=int(st.get("dynamics_substeps", 4)),
                          magnetic_table_step_s=float(st.get("magnetic_table_step_s", truth["magnetic_table_step_s"])))
    rec = int(st.get("record_every", 10))
    faults = sun_interference_faults(truth, float(days)) + [dict(f) for f in (faults or [])]
    res = simulate(truth, float(days), seeds=[int(seed)], record_every=rec, commands=cmds, progress=progress,
                   **({"faults": faults} if faults else {}))
    rng = np.random.default_rng([int(seed), 0x6D61_6773])   # telemetry noise stream, separate from the sensors'
    t = np.asarray(res.t_s, dtype=float)
    q = np.asarray(res.q_BN[0], dtype=float)
    sig = math.radians(float(truth["attitude_definitive_noise_arcsec"]) / 3600.0)
    rot = Rotation.from_quat(q) * Rotation.from_rotvec(rng.normal(0.0, sig, size=(t.size, 3)))
    q_def = rot.as_quat()
    q_def *= np.sign(q_def[:, 3:4] + 1e-300)
    tach = np.asarray(res.meas[0, :, 3], dtype=float)
    coil = np.asarray(res.act[0, :, 1:4], dtype=float)          # commanded coil dipole, A m^2 (0 = off)
    coil = np.where(np.isfinite(coil), coil, 0.0)
    boom = np.asarray(res.boom_length_m[0], dtype=float)
    keep = _gap_mask(t, rng, float(st.get("gaps_per_day", 0.0)), float(st.get("gap_min_s", 300.0)),
                     float(st.get("gap_max_s", 2400.0)))
    ok_t = keep & np.isfinite(tach)
    # the sensors' outputs the flight logic saw (noise, biases, quantization included), downlinked like the
    # attitude: IR scanner roll/pitch and the pitch gyro's rate at the same samples, with the same gaps
    ir = np.asarray(res.meas[0, :, 0:2], dtype=float)
    gyro = np.asarray(res.meas[0, :, 2], dtype=float)
    ok_i = keep & np.all(np.isfinite(ir), axis=1)
    ok_g = keep & np.isfinite(gyro)
    fd = FlightData(base.epoch, t[keep], q_def[keep], t[ok_t], tach[ok_t], t, coil, t, boom,
                    [(float(a), str(b), c) for a, b, c in cmds], "magsat flight",
                    ir_t_s=t[ok_i], ir_roll_pitch_rad=ir[ok_i], gyro_t_s=t[ok_g], gyro_rate_rad_s=gyro[ok_g])
    manifest = {"effects": {k: (v if not isinstance(v, (np.floating,)) else float(v)) for k, v in effects.items()},
                "days": float(days), "epoch_utc": base["epoch_utc"], "seed": int(seed), "commands": cmds,
                "truth_resolution": {"dynamics_substeps": truth["dynamics_substeps"],
                                     "magnetic_table_step_s": truth["magnetic_table_step_s"]},
                "faults": [dict(f) for f in faults],
                "gaps": int(np.count_nonzero(np.diff(keep.astype(int)) == -1)),
                "model": str(base.source)}
    return fd, manifest


def sun_interference_times(params: Params, days: float, step_s: float = 10.0) -> np.ndarray:
    """Times (s since epoch) at which the Sun enters the IR scanner's field of view, once per orbit.

    The scanner sweeps the Earth's horizon in the orbit plane; it sees the Sun when the Sun's direction, projected
    on the orbit plane (orbit frame O: x ahead, z nadir; ``core.frames.dcm_ON``), crosses the leading Earth limb,
    at the nadir angle rho = asin(R_E / r) ahead of nadir, plus ``ir_sun_limb_offset_deg``. The projection turns
    once per orbit in O, so the crossing recurs once per orbit at a slowly moving orbit phase (the Sun's motion).
    """
    from ..core import orbit as orb
    from ..core.environment import orbit_track
    from ..core.frames import dcm_ON

    t = np.arange(0.0, days * 86400.0 + step_s, step_s)
    tr = orbit_track(params, t)
    sun = orb.sun_unit_N(params.epoch, t)
    re = float(params["earth_radius_km"]) * 1e3
    d = np.empty(t.size)
    off = math.radians(float(params["ir_sun_limb_offset_deg"]))
    for k in range(t.size):
        r, v = np.ascontiguousarray(tr["r"][k]), np.ascontiguousarray(tr["v"][k])
        s_O = dcm_ON(r, v) @ sun[k]
        rho = math.asin(min(1.0, re / float(np.linalg.norm(r))))
        d[k] = math.atan2(s_O[0], s_O[2]) - (rho + off)
    d = (d + math.pi) % (2 * math.pi) - math.pi
    i = np.flatnonzero((np.sign(d[:-1]) != np.sign(d[1:])) & (np.abs(d[1:] - d[:-1]) < math.pi))
    return t[i] + step_s * d[i] / (d[i] - d[i + 1])         # linear interpolation of the crossing


def sun_interference_faults(params: Params, days: float) -> list[dict[str, Any]]:
    """The truth's IR Sun spikes as ``ir_interference`` faults (core/faults.py), one per orbit; [] when off."""
    roll, pitch = float(params["ir_sun_interference_roll_deg"]), float(params["ir_sun_interference_pitch_deg"])
    if roll == 0.0 and pitch == 0.0:
        return []
    dur = float(params["ir_sun_interference_duration_s"])
    out = []
    for tc in sun_interference_times(params, days):
        at = float(tc) - 0.5 * dur
        if at < 0.0 or at + dur > days * 86400.0:
            continue
        out.append({"fault": "ir_interference", "at": round(at, 3), "for": dur, "roll_deg": roll,
                    "pitch_deg": pitch, "shape": "half_sine"})
    return out


def _gap_mask(t: np.ndarray, rng: np.random.Generator, per_day: float, lo: float, hi: float) -> np.ndarray:
    keep = np.ones(t.size, dtype=bool)
    if per_day <= 0 or t.size == 0:
        return keep
    span = float(t[-1] - t[0])
    n = rng.poisson(per_day * span / 86400.0)
    for start in rng.uniform(t[0], t[-1], size=n):
        dur = rng.uniform(lo, hi)
        keep &= ~((t >= start) & (t < start + dur))
    keep[0] = True     # the first sample (initial state) is always there
    return keep


def write_manifest(manifest: Mapping[str, Any], path: str | Path) -> None:
    Path(path).write_text(json.dumps(manifest, indent=2, default=str) + "\n", encoding="utf-8")


def read_manifest(path: str | Path) -> dict[str, Any]:
    return json.loads(Path(path).read_text(encoding="utf-8"))
