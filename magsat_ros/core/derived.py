"""Display quantities derived from the truth telemetry (ROS-free): what `magsat bag plot` draws and what the
Foxglove bridge publishes besides the graph's own topics.

From one truth odometry sample (q_BN scalar last, r_N m, v_N m/s; docs/ROS_INTERFACE.md):

- ``frame_quaternions``: the rotations of the frame-transform tree N -> B and N -> O, as the ROS/Foxglove
  "orientation of the child in the parent" quaternion ``[x, y, z, w]``. The graph's odometry carries q_BN with the
  same four numbers (core/frames.py: the passive q_BN equals the Hamilton orientation of B in N), so N -> B is
  q_BN itself; N -> O is ``quat_from_dcm(dcm_ON)``.
- ``attitude_sample``: the pitch axis's right ascension and declination relative to the negative orbit normal and
  the seed's 3-1-2 roll, pitch, yaw of B in O, deg (the same definitions as the diagnoser's channels,
  core/frames.py).
- ``attitude_arrays``: the same for arrays of samples.
"""
from __future__ import annotations

import math

import numpy as np

from .frames import dcm_from_quat, dcm_ON, euler312_from_dcm, pitch_axis_ra_dec_rel_non, quat_from_dcm

__all__ = ["frame_quaternions", "attitude_sample", "attitude_arrays", "ATTITUDE_FIELDS"]

ATTITUDE_FIELDS = ("ra_deg", "dec_deg", "roll_deg", "pitch_deg", "yaw_deg")
_DEG = 180.0 / math.pi


def frame_quaternions(q_BN: np.ndarray, r_N_m: np.ndarray, v_N_m_s: np.ndarray) -> dict[str, np.ndarray]:
    """{"B": orientation of B in N (q_BN as given), "O": orientation of O in N (w >= 0)}, each [x, y, z, w]."""
    return {"B": np.array(q_BN, dtype=float),
            "O": quat_from_dcm(dcm_ON(np.asarray(r_N_m, dtype=float), np.asarray(v_N_m_s, dtype=float)))}


def attitude_sample(q_BN: np.ndarray, r_N_m: np.ndarray, v_N_m_s: np.ndarray) -> dict[str, float]:
    """ra_deg, dec_deg (pitch axis +y_B minus NON), roll_deg, pitch_deg, yaw_deg (3-1-2 of B in O)."""
    r = np.asarray(r_N_m, dtype=float)
    v = np.asarray(v_N_m_s, dtype=float)
    c_BN = dcm_from_quat(np.asarray(q_BN, dtype=float))
    c_BO = c_BN @ dcm_ON(r, v).T
    psi, phi, theta = euler312_from_dcm(c_BO)
    a, d = pitch_axis_ra_dec_rel_non(c_BN, r, v)
    return {"ra_deg": a * _DEG, "dec_deg": d * _DEG, "roll_deg": phi * _DEG, "pitch_deg": theta * _DEG,
            "yaw_deg": psi * _DEG}


def attitude_arrays(q_BN: np.ndarray, r_N_m: np.ndarray, v_N_m_s: np.ndarray) -> dict[str, np.ndarray]:
    """``attitude_sample`` of every row, as arrays."""
    rows = [attitude_sample(q, r, v) for q, r, v in zip(q_BN, r_N_m, v_N_m_s)]
    return {k: np.array([row[k] for row in rows], dtype=float) for k in ATTITUDE_FIELDS}
