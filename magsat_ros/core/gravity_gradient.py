"""Gravity-gradient torque on a rigid body, full inertia tensor (products of inertia included).

T_B = 3 mu / |r|^5 (r_B x I_B r_B)  (Hughes, *Spacecraft Attitude Dynamics*, (4.6.4); Wertz (17-43)),
with r_B the position of the centre of mass from the geocentre in body components.

Inertia convention (see docs/INTERFACES.md): the config's ``inertia_Ixy/Ixz/Iyz_kg_m2`` are the tensor's
off-diagonal ELEMENTS, I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]], as in seed Eq. 19 whose
circular-orbit pitch torque reads -3 w0^2 [-Ixz + (Ixx - Izz) theta].
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

__all__ = ["gg_torque_B", "inertia_from_params", "gg_torque_B_batch"]


@njit(cache=True)
def gg_torque_xyz(r_B_m: np.ndarray, I_B_kg_m2: np.ndarray, mu_m3_s2: float) -> tuple:
    """Gravity-gradient torque components (N m, B) as a tuple: 3 mu / |r|^5 (r x I r) (no allocation, for the
    simulator's inner loop)."""
    x = r_B_m[0]
    y = r_B_m[1]
    z = r_B_m[2]
    r2 = x * x + y * y + z * z
    k = 3.0 * mu_m3_s2 / (r2 * r2 * math.sqrt(r2))
    Ix = I_B_kg_m2[0, 0] * x + I_B_kg_m2[0, 1] * y + I_B_kg_m2[0, 2] * z
    Iy = I_B_kg_m2[1, 0] * x + I_B_kg_m2[1, 1] * y + I_B_kg_m2[1, 2] * z
    Iz = I_B_kg_m2[2, 0] * x + I_B_kg_m2[2, 1] * y + I_B_kg_m2[2, 2] * z
    return k * (y * Iz - z * Iy), k * (z * Ix - x * Iz), k * (x * Iy - y * Ix)


@njit(cache=True)
def gg_torque_B(r_B_m: np.ndarray, I_B_kg_m2: np.ndarray, mu_m3_s2: float) -> np.ndarray:
    """Gravity-gradient torque (N m) in B: 3 mu / |r|^5 (r x I r); r_B_m (3,), I_B_kg_m2 (3,3)."""
    out = np.empty(3)
    out[0], out[1], out[2] = gg_torque_xyz(r_B_m, I_B_kg_m2, mu_m3_s2)
    return out


def gg_torque_B_batch(r_B_m: np.ndarray, I_B_kg_m2: np.ndarray, mu_m3_s2: float) -> np.ndarray:
    """Numpy version over a leading axis: r_B_m (T,3) -> (T,3)."""
    r = np.atleast_2d(r_B_m)
    rn = np.linalg.norm(r, axis=1)
    return 3.0 * mu_m3_s2 / rn[:, None] ** 5 * np.cross(r, r @ np.asarray(I_B_kg_m2).T)


def inertia_from_params(params: Any) -> np.ndarray:
    """(3,3) inertia tensor in B, kg m^2, from inertia_I** (off-diagonal keys are tensor elements)."""
    ixx, iyy, izz = (params[f"inertia_I{a}_kg_m2"] for a in ("xx", "yy", "zz"))
    ixy, ixz, iyz = (params[f"inertia_I{a}_kg_m2"] for a in ("xy", "xz", "yz"))
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=np.float64)
