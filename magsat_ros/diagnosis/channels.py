"""Residual channels and their common time grid.

Channels (units in the name): pitch-axis right ascension and declination relative to the negative orbit normal
(``ra_deg``, ``dec_deg``), the 3-1-2 attitude of B in O (``roll_deg`` = phi, ``pitch_deg`` = theta, ``yaw_deg`` =
psi), wheel speed (``wheel_rpm``) and coil duty (``coil_duty``: fraction of the bin with any coil firing).
Definitions and frames are those of ``core/frames.py``; this module only evaluates them on attitude samples and
averages samples into bins so that flight data and simulation are compared identically.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..core.frames import dcm_from_quat, dcm_ON, euler312_from_dcm, pitch_axis_ra_dec_rel_non

__all__ = ["CHANNELS", "FIT_CHANNELS", "attitude_channels", "bin_average", "bin_edges"]

CHANNELS = ("ra_deg", "dec_deg", "roll_deg", "pitch_deg", "yaw_deg", "wheel_rpm", "coil_duty")
#: channels the effect fit uses: the three attitude degrees of freedom once (RA, Dec, pitch) and the wheel.
#: roll and yaw are the same two degrees of freedom as RA and Dec (seed Eqs. 31-32), so fitting them too would
#: count the same information twice; they are still broken down in the "where" report.
FIT_CHANNELS = ("ra_deg", "dec_deg", "pitch_deg", "wheel_rpm")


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
