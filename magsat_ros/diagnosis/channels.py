"""Residual channels and their common time grid.

Channels (units in the name): pitch-axis right ascension and declination relative to the negative orbit normal
(``ra_deg``, ``dec_deg``), the 3-1-2 attitude of B in O (``roll_deg`` = phi, ``pitch_deg`` = theta, ``yaw_deg`` =
psi), wheel speed (``wheel_rpm``) and coil duty (``coil_duty``: fraction of the bin with any coil firing).
Sensor channels, where the telemetry holds the flight logic's own sensor outputs: ``ir_roll_minus_def_deg`` and
``ir_pitch_minus_def_deg`` (IR scanner roll / pitch minus the definitive attitude's roll / pitch at the same
sample) and ``gyro_minus_def_deg_s`` (pitch-gyro rate minus the definitive attitude's inertial pitch rate, the
rate of a central-difference fit to the definitive attitude, ``attitude_pitch_rate``). A sensor bias is a constant
in its own channel and nothing in the others; a torque moves the attitude, which both sensor and definitive
attitude see, and so leaves the sensor channels alone: this is how an operator separates a gyro bias from an IR
pitch bias, which hold the same true pitch (docs/DIAGNOSIS.md section 6).
Definitions and frames are those of ``core/frames.py``; this module only evaluates them on attitude samples and
averages samples into bins so that flight data and simulation are compared identically.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..core.frames import dcm_from_quat, dcm_ON, euler312_from_dcm, pitch_axis_ra_dec_rel_non

__all__ = ["CHANNELS", "FIT_CHANNELS", "SENSOR_CHANNELS", "attitude_channels", "attitude_pitch_rate",
           "sensor_minus_attitude", "bin_average", "bin_edges"]

CHANNELS = ("ra_deg", "dec_deg", "roll_deg", "pitch_deg", "yaw_deg", "wheel_rpm", "coil_duty",
            "ir_roll_minus_def_deg", "ir_pitch_minus_def_deg", "gyro_minus_def_deg_s")
#: the sensor channels (present only when the flight data carry the sensor outputs)
SENSOR_CHANNELS = ("ir_roll_minus_def_deg", "ir_pitch_minus_def_deg", "gyro_minus_def_deg_s")
#: channels the effect fit uses: the three attitude degrees of freedom once (RA, Dec, pitch) and the wheel.
#: roll and yaw are the same two degrees of freedom as RA and Dec (seed Eqs. 31-32), so fitting them too would
#: count the same information twice; they are still broken down in the "where" report.
FIT_CHANNELS = ("ra_deg", "dec_deg", "pitch_deg", "wheel_rpm") + SENSOR_CHANNELS


@njit(cache=True)
def _attitude_kernel(q_BN: np.ndarray, r_N: np.ndarray, v_N: np.ndarray) -> np.ndarray:
    n = q_BN.shape[0]
    out = np.empty((n, 5))
    for k in range(n):
        c_BN = dcm_from_quat(q_BN[k])
        c_ON = dcm_ON(r_N[k], v_N[k])
        c_BO = c_BN @ c_ON.T
        psi, phi, theta = euler312_from_dcm(c_BO)
        a, d = pitch_axis_ra_dec_rel_non(c_BN, r_N[k], v_N[k])
        out[k, 0] = a
        out[k, 1] = d
        out[k, 2] = phi
        out[k, 3] = theta
        out[k, 4] = psi
    return out


def attitude_channels(q_BN: np.ndarray, r_N_m: np.ndarray, v_N_m_s: np.ndarray) -> dict[str, np.ndarray]:
    """ra_deg, dec_deg, roll_deg, pitch_deg, yaw_deg from attitude quaternions and the orbit at the same times."""
    out = np.degrees(_attitude_kernel(np.ascontiguousarray(q_BN, dtype=np.float64),
                                      np.ascontiguousarray(r_N_m, dtype=np.float64),
                                      np.ascontiguousarray(v_N_m_s, dtype=np.float64)))
    return {"ra_deg": out[:, 0], "dec_deg": out[:, 1], "roll_deg": out[:, 2], "pitch_deg": out[:, 3],
            "yaw_deg": out[:, 4]}


@njit(cache=True)
def _rate_kernel(t: np.ndarray, q: np.ndarray, max_gap: float) -> np.ndarray:
    n = q.shape[0]
    out = np.full(n, np.nan)
    for k in range(1, n - 1):
        dt = t[k + 1] - t[k - 1]
        if dt <= 0.0 or dt > max_gap:
            continue
        m = dcm_from_quat(q[k - 1]) @ dcm_from_quat(q[k + 1]).T   # exp([phi x]), phi = omega dt (body axes)
        c = min(1.0, max(-1.0, 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)))
        ang = np.arccos(c)
        f = 0.5 if ang < 1e-8 else 0.5 * ang / np.sin(ang)
        out[k] = f * (m[0, 2] - m[2, 0]) / dt
    return out


def attitude_pitch_rate(t_s: np.ndarray, q_BN: np.ndarray) -> np.ndarray:
    """Inertial pitch rate omega_BN_B y (rad/s) of an attitude series, by central differences.

    At sample k: the rotation from sample k-1 to k+1 (rotation vector of dcm_BN(k-1) dcm_BN(k+1)^T, body axes,
    exact axis-angle) over t[k+1] - t[k-1]: the rate of a straight-line fit through the neighbours, second-order
    accurate at t[k] for even spacing. NaN at the ends and where the neighbours straddle a gap (spacing more than
    1.5 times the median).
    """
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    if t.size < 3:
        return np.full(t.size, np.nan)
    max_gap = 3.0 * float(np.median(np.diff(t))) * (1.0 + 1e-6)
    return _rate_kernel(t, np.ascontiguousarray(q_BN, dtype=np.float64), max_gap)


def sensor_minus_attitude(t_sensor: np.ndarray, x_sensor: np.ndarray, t_att: np.ndarray,
                          x_att: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sensor samples minus the attitude-derived quantity at the same time (within 1 ms); (t, difference)."""
    if t_sensor.size == 0 or t_att.size == 0:
        return np.zeros(0), np.zeros((0,) + np.shape(x_sensor)[1:])
    i = np.clip(np.searchsorted(t_att, t_sensor), 0, t_att.size - 1)
    j = np.clip(i - 1, 0, t_att.size - 1)
    k = np.where(np.abs(t_att[j] - t_sensor) < np.abs(t_att[i] - t_sensor), j, i)
    ok = np.abs(t_att[k] - t_sensor) < 1e-3
    d = np.asarray(x_sensor, dtype=float)[ok] - np.asarray(x_att, dtype=float)[k[ok]]
    keep = np.all(np.isfinite(d.reshape(d.shape[0], -1)), axis=1)
    return np.asarray(t_sensor)[ok][keep], d[keep]


def bin_edges(t0_s: float, t1_s: float, width_s: float) -> np.ndarray:
    n = max(int(np.floor((t1_s - t0_s) / width_s + 1e-9)), 1)
    return t0_s + width_s * np.arange(n + 1)


def bin_average(t_s: np.ndarray, x: np.ndarray, edges: np.ndarray, min_count: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Mean of x over [edges[i], edges[i+1]) (NaN where fewer than min_count finite samples) and the counts.

    x may be (n,) or (n, k).
    """
    x = np.asarray(x, dtype=float)
    idx = np.searchsorted(edges, t_s, side="right") - 1
    nb = edges.size - 1
    ok = (idx >= 0) & (idx < nb)
    x2 = x.reshape(x.shape[0], -1)
    fin = ok & np.all(np.isfinite(x2), axis=1)
    cnt = np.bincount(idx[fin], minlength=nb).astype(float)
    out = np.empty((nb, x2.shape[1]))
    for j in range(x2.shape[1]):
        out[:, j] = np.bincount(idx[fin], weights=x2[fin, j], minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = out / cnt[:, None]
    out[cnt < min_count] = np.nan
    return (out[:, 0] if x.ndim == 1 else out), cnt
