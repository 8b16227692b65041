"""Environment tables: everything that depends only on time, tabulated once per run on the control grid.

``build_environment(params, t_s)`` returns float64 arrays on the grid ``t_s`` (s since ``epoch_utc``) that the
engine's fused numba loop reads row by row; the attitude-dependent torques are the njit kernels of
``aerodynamics``, ``gravity_gradient`` and ``magnetics``. Per-member effect scales are NOT applied here:
- density: ``density_kg_m3`` is the model's density; the engine multiplies by atmosphere_density_scale.
- rotation: ``lambda_kh`` is the rotation model's Lambda (King-Hele Eq. 1 converted, or 1 if corotating);
  the engine forms Lambda = 1 + s (lambda_kh - 1) and v_rel_N = v_N - Lambda * omega_cross_r_N.

Costs: the orbit is closed-form (one Kepler solve per point); IGRF is called on a coarse grid
(``magnetic_table_step_s``) and interpolated; NRLMSIS on a coarse grid (``atmosphere_nrlmsis_table_step_s``),
its log-density interpolated (local quintic Lagrange, ``magnetics.lagrange_uniform``). Coarse grids are aligned to multiples of their step, so chunks of a long run built
separately see the same nodes. Nothing is cached on disk.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from . import atmosphere as atm
from . import magnetics as mag
from . import orbit as orb

__all__ = ["Environment", "build_environment", "orbit_track", "tabulation_reach_s"]


class Environment(NamedTuple):
    t_s: np.ndarray                   # (T,) s since epoch
    r_N_m: np.ndarray                 # (T,3)
    v_N_m_s: np.ndarray               # (T,3)
    altitude_km: np.ndarray           # (T,) |r| - earth_radius_km (seed's h)
    density_kg_m3: np.ndarray         # (T,) model density, density scale NOT applied
    lambda_kh: np.ndarray             # (T,) rotation-model Lambda before the superrotation scale
    omega_cross_r_N_m_s: np.ndarray   # (T,3) omega_E z_N x r_N
    b_N_T: np.ndarray                 # (T,3) geomagnetic field in N
    sun_N_unit: np.ndarray            # (T,3)
    in_eclipse: np.ndarray            # (T,) bool, cylindrical shadow
    true_anomaly_rad: np.ndarray      # (T,) in [0, 2 pi)
    arg_latitude_rad: np.ndarray      # (T,) argp + f in [0, 2 pi)
    mean_motion_rad_s: np.ndarray     # (T,) total mean-anomaly rate (n + J2 term)
    a_m: np.ndarray                   # (T,) mean semi-major axis
    e: np.ndarray                     # (T,)
    i_rad: np.ndarray                 # (T,)
    raan_rad: np.ndarray              # (T,)
    argp_rad: np.ndarray              # (T,)
    gmst_rad: np.ndarray              # (T,)
    lat_gc_rad: np.ndarray            # (T,) geocentric latitude
    lon_E_rad: np.ndarray             # (T,) Earth-fixed longitude in (-pi, pi]


def orbit_track(params: Any, t_s: np.ndarray) -> dict[str, np.ndarray]:
    """r, v, f and the elements on t_s: closed-form J2 secular drift, or (orbit_drag_decay_enabled) the
    integrated mean elements of ``orbit.mean_elements_history``."""
    t = np.asarray(t_s, dtype=np.float64)
    el = orb.elements_from_params(params)
    ones = np.ones_like(t)
    if params["orbit_drag_decay_enabled"]:
        if t[0] < 0.0:
            raise ValueError("drag-decay tables need t_s >= 0 (s since epoch_utc)")
        h = orb.mean_elements_history(params, t)
        a, e, inc, raan, argp, M = h.a_m, h.e, h.i_rad, h.raan_rad, h.argp_rad, h.M_rad
        n_tot, wd, pd = h.mean_motion_rad_s, h.raan_dot_rad_s * ones, h.argp_dot_rad_s * ones
    else:
        n = math.sqrt(el.mu_m3_s2 / el.a_m ** 3)
        wd0, pd0, md0 = (float(x) for x in orb.j2_secular_rates(el.a_m, el.e, el.i_rad, el.mu_m3_s2, el.j2,
                                                                el.earth_radius_m))
        a, e, inc = el.a_m * ones, el.e * ones, el.i_rad * ones
        raan, argp, M = el.raan_rad + wd0 * t, el.argp_rad + pd0 * t, el.M0_rad + (n + md0) * t
        n_tot, wd, pd = (n + md0) * ones, wd0 * ones, pd0 * ones
    r, v, f = orb._rv_arrays(np.ascontiguousarray(a), np.ascontiguousarray(e), np.ascontiguousarray(inc),
                             np.ascontiguousarray(raan), np.ascontiguousarray(argp), np.ascontiguousarray(M),
                             el.mu_m3_s2, np.ascontiguousarray(n_tot), np.ascontiguousarray(wd),
                             np.ascontiguousarray(pd))
    return {"r": r, "v": v, "f": np.mod(f, 2 * math.pi), "a": a, "e": e, "i": inc, "raan": np.mod(raan, 2 * math.pi),
            "argp": np.mod(argp, 2 * math.pi), "n": n_tot}


_TABLE_PAD = 3   # coarse-table nodes beyond each end of a requested span (quintic Lagrange interpolation)


def tabulation_reach_s(params: Any) -> float:
    """How far past the last requested time the environment's coarse tables (IGRF, NRLMSIS) evaluate the orbit:
    the padding nodes plus the alignment of the grid to multiples of its step."""
    steps = [0.0]
    if params["magnetic_model"] == "igrf":
        steps.append(float(params["magnetic_table_step_s"]))
    if params["atmosphere_density_model"] != "exponential":
        steps.append(float(params["atmosphere_nrlmsis_table_step_s"]))
    return (_TABLE_PAD + 1) * max(steps)


def _coarse_grid(t: np.ndarray, step_s: float, pad: int = _TABLE_PAD) -> np.ndarray:
    k0 = math.floor(t[0] / step_s) - pad
    k1 = math.ceil(t[-1] / step_s) + pad
    return np.arange(k0, k1 + 1, dtype=np.float64) * step_s


def _track_r(params: Any, tc: np.ndarray) -> np.ndarray:
    """Positions on a coarse grid that may reach before t = 0 (interpolation padding): with drag decay the mean
    elements start at the epoch, so the few padding nodes before it use the epoch elements without decay."""
    if not params["orbit_drag_decay_enabled"] or tc[0] >= 0.0:
        return orbit_track(params, tc)["r"]
    neg = tc < 0.0
    r = np.empty((tc.size, 3))
    r[neg] = orbit_track(params.replace(orbit_drag_decay_enabled=False), tc[neg])["r"]
    if np.any(~neg):
        r[~neg] = orbit_track(params, tc[~neg])["r"]
    return r


def _nrlmsis_density(params: Any, t: np.ndarray) -> np.ndarray:
    step = params["atmosphere_nrlmsis_table_step_s"]
    tc = _coarse_grid(t, step)
    rc = _track_r(params, tc)
    rE = mag.rotate_N_to_E(rc, orb.gmst_rad(params.epoch, tc))
    lat, lon, h_m = atm.geodetic_from_ecef(rE, params["earth_radius_km"] * 1e3, params["earth_flattening"])
    rho = atm.nrlmsis_density(atm.utc_datetime64(params.epoch, tc), np.degrees(lat), np.degrees(lon), h_m * 1e-3)
    return np.exp(mag.lagrange_uniform(tc, np.log(rho), t))


def build_environment(params: Any, t_s: Any) -> Environment:
    """Tabulate the environment on ``t_s`` (T,) seconds since epoch_utc (increasing). See the module doc."""
    t = np.ascontiguousarray(np.atleast_1d(np.asarray(t_s, dtype=np.float64)))
    if t.ndim != 1 or (t.size > 1 and np.any(np.diff(t) <= 0.0)):
        raise ValueError("build_environment: t_s must be a 1-D increasing array of seconds since epoch_utc")
    epoch = params.epoch
    re_m = params["earth_radius_km"] * 1e3
    w_e = params["earth_rate_rad_s"]
    tr = orbit_track(params, t)
    r, v = tr["r"], tr["v"]
    rn = np.linalg.norm(r, axis=1)
    alt_km = (rn - re_m) * 1e-3
    if params["atmosphere_density_model"] == "exponential":
        rho = atm.density_exponential(alt_km, params["atmosphere_density_k_kg_m3"],
                                      params["atmosphere_scale_height_km"])
    else:
        rho = _nrlmsis_density(params, t)
    if params["atmosphere_rotation_model"] == "corotating":
        lam = np.ones_like(t)
    else:
        lam = atm.king_hele_lambda(alt_km, *atm.king_hele_tuple(params), w_e)
    wxr = np.stack([-r[:, 1], r[:, 0], np.zeros_like(t)], axis=1) * w_e
    g = orb.gmst_rad(epoch, t)
    rE = mag.rotate_N_to_E(r, g)
    if params["magnetic_model"] == "igrf":
        def r_func(tc: np.ndarray) -> np.ndarray:
            return _track_r(params, tc)
        b = mag.field_table_N_T(epoch, t, r_func, params["magnetic_table_step_s"])
    else:
        b = mag.dipole_field_N_T(epoch, t, r, mag.dipole_gauss_T(params), params["magnetic_reference_radius_km"] * 1e3)
    sun = orb.sun_unit_N(epoch, t)
    ecl = orb.in_eclipse_cylindrical(r, sun, re_m)
    return Environment(
        t_s=t, r_N_m=r, v_N_m_s=v, altitude_km=alt_km, density_kg_m3=np.asarray(rho, dtype=np.float64),
        lambda_kh=np.asarray(lam, dtype=np.float64), omega_cross_r_N_m_s=wxr, b_N_T=b, sun_N_unit=sun,
        in_eclipse=ecl, true_anomaly_rad=tr["f"], arg_latitude_rad=np.mod(tr["argp"] + tr["f"], 2 * math.pi),
        mean_motion_rad_s=np.asarray(tr["n"], dtype=np.float64), a_m=np.asarray(tr["a"], dtype=np.float64),
        e=np.asarray(tr["e"], dtype=np.float64), i_rad=np.asarray(tr["i"], dtype=np.float64),
        raan_rad=tr["raan"], argp_rad=tr["argp"], gmst_rad=np.asarray(g, dtype=np.float64),
        lat_gc_rad=np.arcsin(np.clip(rE[:, 2] / rn, -1.0, 1.0)), lon_E_rad=np.arctan2(rE[:, 1], rE[:, 0]))
