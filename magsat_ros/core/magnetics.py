"""Geomagnetic field (IGRF via ppigrf, or a tilted dipole) and the magnetic coil torque.

- IGRF: ``ppigrf.igrf_gc(r_km, colat_deg, lon_deg, date)`` takes GEOCENTRIC spherical coordinates and returns
  (B_r, B_theta, B_phi) in nT (theta = colatitude, southward; phi eastward). One call costs ~20 ms, so the field
  is evaluated vectorised on a coarse time grid along the orbit (``magnetic_table_step_s``) and interpolated
  onto the control grid by local quintic Lagrange polynomials in time, component-wise in N
  (``field_table_N_T``). The coefficients
  are evaluated once per UTC day (at its middle): the secular variation (< 100 nT/yr) moves the field by
  < 0.15 nT within half a day.
- N <-> E: E = R3(GMST) N (rotation about z by the IAU-1982 GMST; polar motion and precession ignored).
- Tilted dipole (degree-1 Gauss coefficients, ``dipole_g10/g11/h11_nT``): with g = [g11, h11, g10] in E and
  a the IGRF reference radius 6371.2 km (``magnetic_reference_radius_km``, not the equatorial radius),
  V = a^3 (g . r) / r^3, B = -grad V = (a/r)^3 [3 (g . r_hat) r_hat - g] (Langel 1987, Eq. 4 with n = 1).
- Coil torque: T = m x B (m in A m^2, B in T).
"""
from __future__ import annotations

import math
from datetime import datetime, timedelta, timezone
from typing import Any, Callable

import numpy as np
from numba import njit

from .orbit import gmst_rad

__all__ = ["coil_torque_B", "dipole_field_E_T", "dipole_gauss_T", "dipole_field_N_T", "igrf_field_N_T",
           "field_table_N_T", "lagrange_uniform", "rotate_N_to_E", "rotate_E_to_N"]

_NT = 1e-9


@njit(cache=True)
def coil_torque_xyz(m_B_A_m2: np.ndarray, b_B_T: np.ndarray) -> tuple:
    """Magnetic torque m x B (N m, B) as a tuple (no allocation, for the simulator's inner loop)."""
    return (m_B_A_m2[1] * b_B_T[2] - m_B_A_m2[2] * b_B_T[1],
            m_B_A_m2[2] * b_B_T[0] - m_B_A_m2[0] * b_B_T[2],
            m_B_A_m2[0] * b_B_T[1] - m_B_A_m2[1] * b_B_T[0])


@njit(cache=True)
def coil_torque_B(m_B_A_m2: np.ndarray, b_B_T: np.ndarray) -> np.ndarray:
    """Magnetic torque m x B (N m) in B."""
    out = np.empty(3)
    out[0], out[1], out[2] = coil_torque_xyz(m_B_A_m2, b_B_T)
    return out


@njit(cache=True)
def dipole_field_E_T(r_E_m: np.ndarray, g_T: np.ndarray, R_e_m: float) -> np.ndarray:
    """Tilted-dipole field in E (T): (a/r)^3 [3 (g . r_hat) r_hat - g], g = [g11, h11, g10] in T."""
    r = math.sqrt(r_E_m[0] ** 2 + r_E_m[1] ** 2 + r_E_m[2] ** 2)
    k = (R_e_m / r) ** 3
    gr = (g_T[0] * r_E_m[0] + g_T[1] * r_E_m[1] + g_T[2] * r_E_m[2]) / r
    out = np.empty(3)
    for j in range(3):
        out[j] = k * (3.0 * gr * r_E_m[j] / r - g_T[j])
    return out


def dipole_gauss_T(params: Any) -> np.ndarray:
    """[g11, h11, g10] in tesla from the config's nT values."""
    return np.array([params["dipole_g11_nT"], params["dipole_h11_nT"], params["dipole_g10_nT"]]) * _NT


def rotate_N_to_E(v_N: np.ndarray, gmst: np.ndarray) -> np.ndarray:
    c, s = np.cos(gmst), np.sin(gmst)
    return np.stack([c * v_N[..., 0] + s * v_N[..., 1], -s * v_N[..., 0] + c * v_N[..., 1], v_N[..., 2]], -1)


def rotate_E_to_N(v_E: np.ndarray, gmst: np.ndarray) -> np.ndarray:
    c, s = np.cos(gmst), np.sin(gmst)
    return np.stack([c * v_E[..., 0] - s * v_E[..., 1], s * v_E[..., 0] + c * v_E[..., 1], v_E[..., 2]], -1)


def dipole_field_N_T(epoch: datetime, t_s: Any, r_N_m: np.ndarray, g_T: np.ndarray, R_e_m: float) -> np.ndarray:
    """Tilted dipole along a track: (T,3) field in N, tesla."""
    g = gmst_rad(epoch, t_s)
    rE = rotate_N_to_E(np.atleast_2d(r_N_m), np.atleast_1d(g))
    rn = np.linalg.norm(rE, axis=1)
    gr = rE @ g_T / rn
    bE = (R_e_m / rn)[:, None] ** 3 * (3.0 * gr[:, None] * rE / rn[:, None] - g_T[None, :])
    return rotate_E_to_N(bE, np.atleast_1d(g))


def igrf_field_N_T(epoch: datetime, t_s: Any, r_N_m: np.ndarray, max_degree: int = 13) -> np.ndarray:
    """IGRF (ppigrf, geocentric) at the points r_N_m (T,3) and times t_s (T,): (T,3) field in N, tesla."""
    import ppigrf
    t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
    g = np.atleast_1d(gmst_rad(epoch, t))
    rE = rotate_N_to_E(np.atleast_2d(r_N_m), g)
    rn = np.linalg.norm(rE, axis=1)
    colat = np.arccos(np.clip(rE[:, 2] / rn, -1.0, 1.0))
    lon = np.arctan2(rE[:, 1], rE[:, 0])
    ep = epoch.astimezone(timezone.utc) if epoch.tzinfo else epoch.replace(tzinfo=timezone.utc)
    day0 = datetime(ep.year, ep.month, ep.day, tzinfo=timezone.utc)
    day_idx = np.floor(((ep - day0).total_seconds() + t) / 86400.0).astype(np.int64)
    br = np.empty(t.size)
    bt = np.empty(t.size)
    bp = np.empty(t.size)
    for d in np.unique(day_idx):
        sel = day_idx == d
        date = (day0 + timedelta(days=int(d), hours=12)).replace(tzinfo=None)
        Br, Bt, Bp = ppigrf.igrf_gc(rn[sel] * 1e-3, np.degrees(colat[sel]), np.degrees(lon[sel]), date,
                                    max_degree=max_degree)
        br[sel], bt[sel], bp[sel] = (np.asarray(x).reshape(-1) for x in (Br, Bt, Bp))
    st, ct = np.sin(colat), np.cos(colat)
    sp, cp = np.sin(lon), np.cos(lon)
    bE = np.stack([br * st * cp + bt * ct * cp - bp * sp,
                   br * st * sp + bt * ct * sp + bp * cp,
                   br * ct - bt * st], axis=-1) * _NT
    return rotate_E_to_N(bE, g)


def lagrange_uniform(tc: np.ndarray, yc: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Local 6-point (quintic) Lagrange interpolation on the uniform nodes tc (step h, at least 3 nodes
    beyond t on each side): y(t) from the nodes floor(t/h)-2 .. floor(t/h)+3. Purely local, so tables built
    in chunks agree with one table to rounding. Error ~ h^6 |y^(6)| / 700."""
    h = tc[1] - tc[0]
    u = (t - tc[0]) / h
    j = np.floor(u).astype(np.int64)
    s = u - j
    offs = np.arange(-2, 4)
    w = np.ones((t.size, 6))
    for a in range(6):
        for b in range(6):
            if a != b:
                w[:, a] *= (s - offs[b]) / (offs[a] - offs[b])
    idx = j[:, None] + offs[None, :]
    if idx.min() < 0 or idx.max() >= tc.size:
        raise ValueError("lagrange_uniform: t outside the padded node range")
    ys = yc[idx]
    return np.einsum("ta,ta...->t...", w, ys)


def field_table_N_T(epoch: datetime, t_s: np.ndarray, r_func: Callable[[np.ndarray], np.ndarray],
                    step_s: float, model: Callable[..., np.ndarray] | None = None) -> np.ndarray:
    """Field in N on the grid t_s (T,), tabulated every ``step_s`` along the track r_func(t) -> r_N (T,3) and
    interpolated by local quintic Lagrange polynomials in time (``lagrange_uniform``). The coarse grid is
    aligned to multiples of step_s (so chunks aligned to t = 0 see the same nodes) and padded by 3 nodes each
    side. ``model(epoch, t, r)`` defaults to ``igrf_field_N_T``."""
    model = model or igrf_field_N_T
    t = np.asarray(t_s, dtype=np.float64)
    k0 = math.floor(t[0] / step_s) - 3
    k1 = math.ceil(t[-1] / step_s) + 3
    tc = np.arange(k0, k1 + 1, dtype=np.float64) * step_s
    bc = model(epoch, tc, r_func(tc))
    return lagrange_uniform(tc, bc, t)
