"""``SimResult``: the arrays of a closed-loop run, with a leading batch axis, and its summary."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.dynamics import IH, IL, IQ, IW, P_GERR, P_JW, P_MMAX, P_MRES, RPM_PER_RAD_S

__all__ = ["SimResult", "derive_records", "dcm_from_quat_np", "dcm_ON_np"]

ENV_COLUMNS = {"r_N_m": slice(0, 3), "v_N_m_s": slice(3, 6), "density_kg_m3": 6, "lambda_kh": 7,
               "omega_cross_r_N_m_s": slice(8, 11), "b_N_T": slice(11, 14), "sun_N_unit": slice(14, 17),
               "in_eclipse": 17, "arg_latitude_rad": 18, "mean_motion_rad_s": 19, "true_anomaly_rad": 20}


def dcm_from_quat_np(q: np.ndarray) -> np.ndarray:
    """Vectorized frames.dcm_from_quat over leading axes: (..., 4) -> (..., 3, 3)."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    c = np.empty(q.shape[:-1] + (3, 3))
    c[..., 0, 0] = w * w + x * x - y * y - z * z
    c[..., 0, 1] = 2.0 * (x * y + w * z)
    c[..., 0, 2] = 2.0 * (x * z - w * y)
    c[..., 1, 0] = 2.0 * (x * y - w * z)
    c[..., 1, 1] = w * w - x * x + y * y - z * z
    c[..., 1, 2] = 2.0 * (y * z + w * x)
    c[..., 2, 0] = 2.0 * (x * z + w * y)
    c[..., 2, 1] = 2.0 * (y * z - w * x)
    c[..., 2, 2] = w * w - x * x - y * y + z * z
    return c


def dcm_ON_np(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectorized frames.dcm_ON: (T, 3) -> (T, 3, 3)."""
    z = -r / np.linalg.norm(r, axis=-1, keepdims=True)
    h = np.cross(r, v)
    y = -h / np.linalg.norm(h, axis=-1, keepdims=True)
    return np.stack([np.cross(y, z), y, z], axis=-2)


@dataclass
class SimResult:
    """Closed-loop time series. Per-member arrays are (B, T, ...); ``t_s`` is (T,)."""

    t_s: np.ndarray
    q_BN: np.ndarray
    omega_BN_B_rad_s: np.ndarray
    h_wheel_Nms: np.ndarray
    wheel_speed_rpm: np.ndarray
    boom_length_m: np.ndarray
    euler_BO_rad: np.ndarray            # (B, T, 3) = (psi, phi, theta) of B vs O
    ra_rel_non_rad: np.ndarray
    dec_rel_non_rad: np.ndarray
    meas: np.ndarray                    # (B, T, 4) [ir_roll_rad, ir_pitch_rad, gyro_rate_y_rad_s, tach_rpm]
    act: np.ndarray                     # (B, T, 5) [wheel_torque_cmd_Nm, m_x, m_y, m_z, boom_length_cmd_m]
    wheel_torque_Nm: np.ndarray         # commanded (the plant limits it)
    coil_dipole_A_m2: np.ndarray        # (B, T, 3) delivered: limited, gain error, + residual
    dump_active: np.ndarray             # (B, T) bool
    coil_firing: np.ndarray             # (B, T, 3) bool
    pitch_bias_cmd_rad: np.ndarray      # (B, T)
    env: dict[str, np.ndarray]          # environment samples at t_s (density WITHOUT member scales)
    seeds: list[int]
    counts: dict[str, np.ndarray]       # every-step counters per member (B,)
    command_verdicts: list[dict[str, Any]]
    final_x: np.ndarray                 # (B, 9) state at the end
    fsw_state: np.ndarray               # (B, NFS) flight-logic state at the end
    dt_s: float
    n_steps: int
    record_every: int
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def batch(self) -> int:
        return int(self.q_BN.shape[0])

    def arrays(self) -> dict[str, np.ndarray]:
        out = {k: getattr(self, k) for k in (
            "t_s", "q_BN", "omega_BN_B_rad_s", "h_wheel_Nms", "wheel_speed_rpm", "boom_length_m", "euler_BO_rad",
            "ra_rel_non_rad", "dec_rel_non_rad", "meas", "act", "wheel_torque_Nm", "coil_dipole_A_m2",
            "dump_active", "coil_firing", "pitch_bias_cmd_rad", "final_x", "fsw_state")}
        out.update({f"env_{k}": v for k, v in self.env.items()})
        out.update({f"count_{k}": v for k, v in self.counts.items()})
        out["seeds"] = np.asarray(self.seeds)
        return out

    def save_npz(self, path: str | Path) -> Path:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(p, **self.arrays())
        return p

    def summary(self) -> dict[str, Any]:
        """Per-member and batch figures: pitch error vs commanded bias, wheel range, dumps, coil duty, RA/Dec."""
        d = 180.0 / math.pi
        ok = np.isfinite(self.meas[..., 0])    # samples where a control step was taken
        err = np.where(ok, self.euler_BO_rad[..., 2] - self.pitch_bias_cmd_rad, np.nan) * d
        steps = np.maximum(self.counts["steps"], 1)
        members = []
        for b in range(self.batch):
            e = err[b][np.isfinite(err[b])]
            members.append({
                "seed": self.seeds[b],
                "pitch_error_mean_deg": float(np.mean(e)), "pitch_error_std_deg": float(np.std(e)),
                "pitch_error_max_abs_deg": float(np.max(np.abs(e))),
                "wheel_speed_min_rpm": float(self.counts["rpm_min"][b]),
                "wheel_speed_max_rpm": float(self.counts["rpm_max"][b]),
                "dump_count": int(self.counts["dump_starts"][b]),
                "dump_duty": float(self.counts["dump_steps"][b] / steps[b]),
                "coil_duty_x": float(self.counts["coil_x_steps"][b] / steps[b]),
                "coil_duty_y": float(self.counts["coil_y_steps"][b] / steps[b]),
                "coil_duty_z": float(self.counts["coil_z_steps"][b] / steps[b]),
                "ra_rel_non_min_deg": float(np.nanmin(self.ra_rel_non_rad[b]) * d),
                "ra_rel_non_max_deg": float(np.nanmax(self.ra_rel_non_rad[b]) * d),
                "dec_rel_non_min_deg": float(np.nanmin(self.dec_rel_non_rad[b]) * d),
                "dec_rel_non_max_deg": float(np.nanmax(self.dec_rel_non_rad[b]) * d),
                "boom_length_final_m": float(self.final_x[b, IL]),
            })
        return {"days": self.n_steps * self.dt_s / 86400.0, "control_period_s": self.dt_s, "steps": self.n_steps,
                "batch": self.batch, "record_every": self.record_every, "members": members,
                "commands": self.command_verdicts}


def derive_records(*, params: Any, seeds: list[int], t_s: np.ndarray, x: np.ndarray, meas: np.ndarray,
                   act: np.ndarray, flags: np.ndarray, env_rows: np.ndarray, acc: np.ndarray, pv: np.ndarray,
                   verdicts: list[dict[str, Any]], final_x: np.ndarray, fsw_state: np.ndarray, dt: float,
                   n_steps: int, record_every: int) -> SimResult:
    """Raw recorded arrays -> SimResult (Euler angles vs O, RA/Dec vs NON, wheel speed, delivered dipoles)."""
    q = x[..., IQ:IQ + 4]
    c_bn = dcm_from_quat_np(q)                                   # (B, T, 3, 3)
    r, v = env_rows[:, 0:3], env_rows[:, 3:6]
    c_on = dcm_ON_np(r, v)                                       # (T, 3, 3)
    c_bo = np.einsum("btij,tkj->btik", c_bn, c_on)
    psi = np.arctan2(-c_bo[..., 1, 0], c_bo[..., 1, 1])
    phi = np.arcsin(np.clip(c_bo[..., 1, 2], -1.0, 1.0))
    theta = np.arctan2(-c_bo[..., 0, 2], c_bo[..., 2, 2])
    y_b = c_bn[..., 1, :]
    non = -np.cross(r, v)
    non = non / np.linalg.norm(non, axis=-1, keepdims=True)
    ra_y, dec_y = np.arctan2(y_b[..., 1], y_b[..., 0]), np.arcsin(np.clip(y_b[..., 2], -1, 1))
    ra_n, dec_n = np.arctan2(non[:, 1], non[:, 0]), np.arcsin(np.clip(non[:, 2], -1, 1))
    alpha = np.angle(np.exp(1j * (ra_y - ra_n[None, :])))
    delta = dec_y - dec_n[None, :]
    jw = pv[:, P_JW][:, None]
    rpm = (x[..., IH] / jw + x[..., IW + 1]) * RPM_PER_RAD_S
    mmax = pv[:, None, P_MMAX:P_MMAX + 3]
    m_del = np.clip(act[..., 1:4], -mmax, mmax) * (1.0 + pv[:, None, P_GERR:P_GERR + 1]) + pv[:, None, P_MRES:P_MRES + 3]
    env = {k: env_rows[:, s] for k, s in ENV_COLUMNS.items()}
    env["in_eclipse"] = env["in_eclipse"] > 0.5
    counts = {"steps": acc[:, 0], "dump_starts": acc[:, 1], "dump_steps": acc[:, 2], "coil_x_steps": acc[:, 3],
              "coil_y_steps": acc[:, 4], "coil_z_steps": acc[:, 5], "rpm_min": acc[:, 6], "rpm_max": acc[:, 7]}
    return SimResult(
        t_s=t_s, q_BN=q, omega_BN_B_rad_s=x[..., IW:IW + 3], h_wheel_Nms=x[..., IH], wheel_speed_rpm=rpm,
        boom_length_m=x[..., IL], euler_BO_rad=np.stack([psi, phi, theta], axis=-1), ra_rel_non_rad=alpha,
        dec_rel_non_rad=delta, meas=meas, act=act, wheel_torque_Nm=act[..., 0], coil_dipole_A_m2=m_del,
        dump_active=flags[..., 0] > 0.5, coil_firing=flags[..., 1:4] > 0.5, pitch_bias_cmd_rad=flags[..., 4],
        env=env, seeds=seeds, counts=counts, command_verdicts=verdicts, final_x=final_x, fsw_state=fsw_state,
        dt_s=dt, n_steps=n_steps, record_every=record_every,
        meta={"params_source": getattr(params, "source", "")})
