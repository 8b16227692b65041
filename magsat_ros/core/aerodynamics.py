"""Aerodynamic torque: the seed's coefficient model (Eqs. 4-14) and a free-molecular panel model (Eq. 3).

Frames (docs/INTERFACES.md): O the seed's orbit frame (z to the geocentre, y along the negative orbit normal),
B body (3-1-2 from O: psi about z, phi about x, theta about y), W wind frame: x_W along the relative velocity of
the spacecraft through the air ("points into the relative wind"), z_W towards the geocentre (made orthogonal
to x_W), y_W = z_W x x_W. O is obtained from W by the same 3-1-2 sequence with angles (psi*, phi*, theta*).

Coefficient model (seed Eqs. 4-12):  T_a = P_d [N0 + N~_L L + N_L L^2 + N_J (Phi + Phi*)], P_d = rho V^2 / 2,
Phi = [phi, theta, psi], Phi* = [phi*, theta*, psi*] (Eq. 12). N~_L is the linear boom term of Eq. 5 (zero in
the seed's fit; the effect parameter ``aero_boom_linear_m2``), L is replaced by L_eff = max(L + offset, 0)
(``aero_boom_root_offset_m``). A centre-of-mass offset d from the aerodynamic reference point changes the
torque by -d x F, F = -P_d Cd A v_rel_hat (``aero_force_cd_area_m2``).

Wind angles: ``wind_angles_O`` gives phi*, theta*, psi* EXACTLY from the relative velocity in O; to first
order the relative velocity direction in O is (1, -psi*, theta*). The seed's Eqs. 13-14,
theta* = -e sin f / (1 + e cos f),  psi* = (omega_a / omega_0) sin i (1 - 2 e cos f) cos(D + f),
are their small-e / small-(omega_a/omega_0) approximations (test/core/test_aerodynamics.py).

Panel model (seed Eq. 3), flow direction e_v = -v_rel_hat (the air's velocity relative to the body):
F_i = -rho V^2 A_i [(2 - s_n - s_t) (n_i . e_v)^2 n_i + s_t (n_i . e_v) e_v] for each plate the flow hits
(n_i . e_v < 0; two-sided plates use the wetted side). Cylinders (the two booms) are integrated over their
windward half in closed form: with sin g = |e_v x a| (a the axis) and p the unit flow component normal to the
axis, F = rho V^2 D l [s_t sin g e_v + (2/3)(2 - s_n - s_t) sin^2 g p], acting at mid-length. NO
self-shadowing is modelled (the body does not hide the booms, panels or platform from the flow, nor they each
other), and the surfaces are the *assumed* geometry in config: a body box, four solar panels as two-sided
fins on the +-y and +-z faces, a magnetometer boom along -x ending in a cubic platform, and the trim boom of
length L and diameter 1.3 cm along -y. Torques are about the centre of mass (the body-frame origin).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

__all__ = ["wind_angles_O", "wind_angles_O_batch", "wind_angles_eq13_14", "coefficient_torque_B",
           "com_offset_torque_B", "aero_coefficients_from_params", "bias_torque_per_pa_m3", "zero_bias_boom_length_m", "panel_geometry_from_params",
           "panel_force_torque_B", "panel_torque_B", "plate_force", "cylinder_force", "dcm_BO_312",
           "fit_coefficients", "panel_fit_report", "SEED_N0_M3", "SEED_NL_M", "SEED_NJ_M3_RAD"]

# the seed's fitted coefficients, Eqs. 8-10 (also the config defaults; kept here only for the fit report)
SEED_N0_M3 = np.array([0.0, 2.6490e-3, 0.7593])
SEED_NL_M = np.array([0.0, 0.0, -0.0156])
SEED_NJ_M3_RAD = np.array([[0.0, -0.1249, 0.0024], [0.0, -0.9354, 0.0042], [0.0, 0.0094, -0.8827]])


# ------------------------------------------------------------------------------------------- wind angles
@njit(cache=True)
def wind_angles_O(v_rel_O_m_s: np.ndarray) -> tuple[float, float, float]:
    """Exact (phi*, theta*, psi*) of O relative to W (3-1-2: dcm_OW = R_y(theta*) R_x(phi*) R_z(psi*)),
    from the relative velocity in O components (x_W along it, z_W towards the geocentre = +z_O)."""
    vn = math.sqrt(v_rel_O_m_s[0] ** 2 + v_rel_O_m_s[1] ** 2 + v_rel_O_m_s[2] ** 2)
    x0 = v_rel_O_m_s[0] / vn
    x1 = v_rel_O_m_s[1] / vn
    x2 = v_rel_O_m_s[2] / vn
    # z_W = e3 - (e3 . x) x, normalised
    z0 = -x2 * x0
    z1 = -x2 * x1
    z2 = 1.0 - x2 * x2
    zn = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    z0 /= zn
    z1 /= zn
    z2 /= zn
    # y_W = z_W x x_W
    y1 = z2 * x0 - z0 * x2
    # dcm_OW columns are x_W, y_W, z_W in O; for R_y R_x R_z:
    # C[1,2] = sin phi, C[1,0] = -cos phi sin psi, C[1,1] = cos phi cos psi, C[0,2] = -sin th cos phi,
    # C[2,2] = cos th cos phi
    phi = math.asin(max(-1.0, min(1.0, z1)))
    psi = math.atan2(-x1, y1)
    theta = math.atan2(-z0, z2)
    return phi, theta, psi


def wind_angles_O_batch(v_rel_O_m_s: np.ndarray) -> np.ndarray:
    """(T,3) relative wind in O -> (T,3) [phi*, theta*, psi*]."""
    v = np.atleast_2d(v_rel_O_m_s)
    out = np.empty((v.shape[0], 3))
    for k in range(v.shape[0]):
        out[k] = wind_angles_O(np.ascontiguousarray(v[k]))
    return out


def wind_angles_eq13_14(f_rad: Any, e: float, i_rad: float, argp_rad: Any,
                        omega_a_over_omega_0: Any) -> tuple[np.ndarray, np.ndarray]:
    """Seed Eqs. 13-14: theta* = -e sin f/(1 + e cos f); psi* = (w_a/w_0) sin i (1 - 2 e cos f) cos(D + f)."""
    f = np.asarray(f_rad, dtype=np.float64)
    theta = -e * np.sin(f) / (1.0 + e * np.cos(f))
    psi = omega_a_over_omega_0 * math.sin(i_rad) * (1.0 - 2.0 * e * np.cos(f)) * np.cos(argp_rad + f)
    return theta, psi


# ------------------------------------------------------------------------------------------- coefficient model
@njit(cache=True)
def coefficient_torque_xyz(P_d: float, euler_phi: float, euler_theta: float, euler_psi: float,
                           theta_star: float, psi_star: float, L_m: float, N0: np.ndarray, NL: np.ndarray,
                           NJ: np.ndarray, NL_linear: np.ndarray, root_offset: float) -> tuple:
    """`coefficient_torque_B` as a tuple of components (no allocation, for the simulator's inner loop)."""
    L = max(L_m + root_offset, 0.0)
    a0 = euler_phi
    a1 = euler_theta + theta_star
    a2 = euler_psi + psi_star
    return (P_d * (N0[0] + NL_linear[0] * L + NL[0] * L * L + NJ[0, 0] * a0 + NJ[0, 1] * a1 + NJ[0, 2] * a2),
            P_d * (N0[1] + NL_linear[1] * L + NL[1] * L * L + NJ[1, 0] * a0 + NJ[1, 1] * a1 + NJ[1, 2] * a2),
            P_d * (N0[2] + NL_linear[2] * L + NL[2] * L * L + NJ[2, 0] * a0 + NJ[2, 1] * a1 + NJ[2, 2] * a2))


@njit(cache=True)
def coefficient_torque_B(P_d: float, euler_phi: float, euler_theta: float, euler_psi: float,
                         theta_star: float, psi_star: float, L_m: float, N0: np.ndarray, NL: np.ndarray,
                         NJ: np.ndarray, NL_linear: np.ndarray, root_offset: float) -> np.ndarray:
    """Seed Eqs. 4-12 (N m in B): P_d [N0 + NL_linear L_eff + NL L_eff^2 + NJ (Phi + Phi*)], Phi* = [0,
    theta*, psi*] (NJ's first column is zero for Magsat, so phi* is not needed), L_eff = max(L + offset, 0).
    P_d in Pa, angles in rad, N0 m^3, NL m, NJ (3,3) m^3/rad, NL_linear m^2."""
    out = np.empty(3)
    out[0], out[1], out[2] = coefficient_torque_xyz(P_d, euler_phi, euler_theta, euler_psi, theta_star, psi_star,
                                                    L_m, N0, NL, NJ, NL_linear, root_offset)
    return out


@njit(cache=True)
def com_offset_torque_xyz(P_d: float, v_rel_B_m_s: np.ndarray, cd_area_m2: float, d_B_m: np.ndarray) -> tuple:
    """`com_offset_torque_B` as a tuple of components (no allocation, for the simulator's inner loop)."""
    vn = math.sqrt(v_rel_B_m_s[0] ** 2 + v_rel_B_m_s[1] ** 2 + v_rel_B_m_s[2] ** 2)
    k = -P_d * cd_area_m2 / vn
    F0 = k * v_rel_B_m_s[0]
    F1 = k * v_rel_B_m_s[1]
    F2 = k * v_rel_B_m_s[2]
    return (-(d_B_m[1] * F2 - d_B_m[2] * F1), -(d_B_m[2] * F0 - d_B_m[0] * F2), -(d_B_m[0] * F1 - d_B_m[1] * F0))


@njit(cache=True)
def com_offset_torque_B(P_d: float, v_rel_B_m_s: np.ndarray, cd_area_m2: float, d_B_m: np.ndarray) -> np.ndarray:
    """Torque change from a centre-of-mass offset d (m, B) from the aero reference point: -d x F with the drag
    F = -P_d Cd A v_rel_hat (N)."""
    out = np.empty(3)
    out[0], out[1], out[2] = com_offset_torque_xyz(P_d, v_rel_B_m_s, cd_area_m2, d_B_m)
    return out


def aero_coefficients_from_params(params: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float,
                                                        float, np.ndarray]:
    """(N0 (3,), NL (3,), NJ (3,3), NL_linear (3,) = [0, 0, aero_boom_linear_m2], root_offset_m,
    cd_area_m2, d_B_m (3,) = com offset) as plain float64."""
    N0 = np.asarray(params["aero_N0_m3"], dtype=np.float64)
    NL = np.asarray(params["aero_NL_m"], dtype=np.float64)
    NJ = np.asarray(params["aero_NJ_m3_rad"], dtype=np.float64).reshape(3, 3)
    NLl = np.array([0.0, 0.0, params["aero_boom_linear_m2"]])
    d = np.array([params["com_offset_x_m"], params["com_offset_y_m"], params["com_offset_z_m"]])
    return N0, NL, NJ, NLl, float(params["aero_boom_root_offset_m"]), float(params["aero_force_cd_area_m2"]), d


def bias_torque_per_pa_m3(params: Any, boom_length_m: float) -> np.ndarray:
    """Attitude-independent torque over dynamic pressure (m^3, B) at zero attitude and wind angles, boom length
    L: the coefficient law (Eqs. 4-12) P_d [N0 + N~_L L_eff + N_L L_eff^2] plus the centre-of-mass lever arm on
    the drag (wind along -x_B). Its y component is the pitch bias N_B2, its z component the yaw bias of Eq. 28."""
    n0, nl, nj, nl_lin, root, cda, d_b = aero_coefficients_from_params(params)
    t = coefficient_torque_B(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, float(boom_length_m), n0, nl, nj, nl_lin, float(root))
    v_rel_B = np.array([1.0, 0.0, 0.0])   # spacecraft velocity along +x_B: drag along -x_B
    return np.asarray(t + com_offset_torque_B(1.0, v_rel_B, float(cda), np.asarray(d_b, dtype=float)))


def zero_bias_boom_length_m(params: Any) -> float:
    """Boom length (m) that zeroes the yaw bias torque (``bias_torque_per_pa_m3`` z), the seed's trim (Eqs. 8-9
    for the printed law: sqrt(-N03 / N_L3)); NaN if there is no root in [0, trim_boom_length_max_m]. The yaw
    bias is N03' + N~_L3 L_eff + N_L3 L_eff^2 (N03' including the centre-of-mass term): the smallest root of
    that quadratic in L_eff inside the range, by bracketing on a grid and scipy brentq."""
    from scipy.optimize import brentq

    hi = float(params["trim_boom_length_max_m"])
    c0 = float(bias_torque_per_pa_m3(params, -1e9)[2])        # L_eff = 0: the constant term
    n_lin, n_sq, root = float(params["aero_boom_linear_m2"]), float(params["aero_NL_m"][2]), \
        float(params["aero_boom_root_offset_m"])

    def f(L: float) -> float:
        le = max(L + root, 0.0)
        return c0 + n_lin * le + n_sq * le * le
    grid = np.linspace(0.0, hi, 121)
    vals = np.array([f(L) for L in grid])
    s = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)
    if s.size == 0:
        return math.nan
    i = int(s[0])
    if vals[i] == 0.0:
        return float(grid[i])
    return float(brentq(f, grid[i], grid[i + 1], xtol=1e-9))


# ------------------------------------------------------------------------------------------- panel model
@njit(cache=True)
def plate_force(e_v: np.ndarray, n: np.ndarray, area_m2: float, two_sided: bool, rhoV2: float,
                sigma_n: float, sigma_t: float) -> np.ndarray:
    """Seed Eq. 3 for one flat plate: flow direction e_v (unit), outward normal n (unit); rhoV2 = rho V^2."""
    c = n[0] * e_v[0] + n[1] * e_v[1] + n[2] * e_v[2]
    s = 1.0
    if c > 0.0:
        if not two_sided:
            return np.zeros(3)
        s = -1.0
        c = -c
    out = np.empty(3)
    kn = (2.0 - sigma_n - sigma_t) * c * c * s
    kt = sigma_t * c
    for j in range(3):
        out[j] = -rhoV2 * area_m2 * (kn * n[j] + kt * e_v[j])
    return out


@njit(cache=True)
def cylinder_force(e_v: np.ndarray, axis: np.ndarray, length_m: float, diameter_m: float, rhoV2: float,
                   sigma_n: float, sigma_t: float) -> np.ndarray:
    """Eq. 3 integrated over a cylinder's windward half (closed form, see module doc); axis unit."""
    ca = e_v[0] * axis[0] + e_v[1] * axis[1] + e_v[2] * axis[2]
    u0 = e_v[0] - ca * axis[0]
    u1 = e_v[1] - ca * axis[1]
    u2 = e_v[2] - ca * axis[2]
    sg = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    out = np.zeros(3)
    if sg < 1e-300 or length_m <= 0.0:
        return out
    k = rhoV2 * diameter_m * length_m
    kt = sigma_t * sg
    kn = (2.0 / 3.0) * (2.0 - sigma_n - sigma_t) * sg  # times sin^2 g * p_hat = sg * u
    out[0] = k * (kt * e_v[0] + kn * u0)
    out[1] = k * (kt * e_v[1] + kn * u1)
    out[2] = k * (kt * e_v[2] + kn * u2)
    return out


@njit(cache=True)
def panel_force_torque_B(v_rel_B_m_s: np.ndarray, density_kg_m3: float, L_m: float, plate_c: np.ndarray,
                         plate_n: np.ndarray, plate_a: np.ndarray, plate_two_sided: np.ndarray,
                         cyl_root: np.ndarray, cyl_axis: np.ndarray, cyl_len: np.ndarray, cyl_diam: np.ndarray,
                         trim_root: np.ndarray, trim_axis: np.ndarray, trim_diam: float, sigma_n: float,
                         sigma_t: float) -> tuple[np.ndarray, np.ndarray]:
    """Panel model (Eq. 3): total force (N) and torque about the centre of mass (N m) in B for the relative
    velocity v_rel_B (m/s), density (kg/m^3) and trim-boom length L (m)."""
    V = math.sqrt(v_rel_B_m_s[0] ** 2 + v_rel_B_m_s[1] ** 2 + v_rel_B_m_s[2] ** 2)
    F = np.zeros(3)
    T = np.zeros(3)
    if V <= 0.0:
        return F, T
    e_v = np.empty(3)
    for j in range(3):
        e_v[j] = -v_rel_B_m_s[j] / V
    rhoV2 = density_kg_m3 * V * V
    for p in range(plate_a.shape[0]):
        f = plate_force(e_v, plate_n[p], plate_a[p], plate_two_sided[p] > 0.5, rhoV2, sigma_n, sigma_t)
        c = plate_c[p]
        F += f
        T[0] += c[1] * f[2] - c[2] * f[1]
        T[1] += c[2] * f[0] - c[0] * f[2]
        T[2] += c[0] * f[1] - c[1] * f[0]
    for q in range(cyl_len.shape[0] + 1):
        if q < cyl_len.shape[0]:
            root = cyl_root[q]
            ax = cyl_axis[q]
            ln = cyl_len[q]
            dm = cyl_diam[q]
        else:
            root = trim_root
            ax = trim_axis
            ln = max(L_m, 0.0)
            dm = trim_diam
        f = cylinder_force(e_v, ax, ln, dm, rhoV2, sigma_n, sigma_t)
        c0 = root[0] + 0.5 * ln * ax[0]
        c1 = root[1] + 0.5 * ln * ax[1]
        c2 = root[2] + 0.5 * ln * ax[2]
        F += f
        T[0] += c1 * f[2] - c2 * f[1]
        T[1] += c2 * f[0] - c0 * f[2]
        T[2] += c0 * f[1] - c1 * f[0]
    return F, T


@njit(cache=True)
def panel_torque_B(v_rel_B_m_s: np.ndarray, density_kg_m3: float, L_m: float, plate_c: np.ndarray,
                   plate_n: np.ndarray, plate_a: np.ndarray, plate_two_sided: np.ndarray, cyl_root: np.ndarray,
                   cyl_axis: np.ndarray, cyl_len: np.ndarray, cyl_diam: np.ndarray, trim_root: np.ndarray,
                   trim_axis: np.ndarray, trim_diam: float, sigma_n: float, sigma_t: float) -> np.ndarray:
    """Torque only (N m, B) of ``panel_force_torque_B``; call as ``panel_torque_B(v, rho, L, *geom)``."""
    _F, T = panel_force_torque_B(v_rel_B_m_s, density_kg_m3, L_m, plate_c, plate_n, plate_a, plate_two_sided,
                                 cyl_root, cyl_axis, cyl_len, cyl_diam, trim_root, trim_axis, trim_diam,
                                 sigma_n, sigma_t)
    return T


def _box_plates(centre: np.ndarray, size: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], list[float]]:
    cs, ns, As = [], [], []
    for ax in range(3):
        for sgn in (1.0, -1.0):
            n = np.zeros(3)
            n[ax] = sgn
            c = centre.copy()
            c[ax] += sgn * 0.5 * size[ax]
            o = [k for k in range(3) if k != ax]
            cs.append(c)
            ns.append(n)
            As.append(float(size[o[0]] * size[o[1]]))
    return cs, ns, As


def panel_geometry_from_params(params: Any) -> tuple[Any, ...]:
    """The panel model's geometry as plain float64 arrays, in the order ``panel_torque_B`` takes after L:
    (plate_c (P,3), plate_n (P,3), plate_a (P,), plate_two_sided (P,), cyl_root (C,3), cyl_axis (C,3),
    cyl_len (C,), cyl_diam (C,), trim_root (3,), trim_axis (3,), trim_diam, sigma_n, sigma_t)."""
    size = np.asarray(params["aero_body_size_m"], dtype=np.float64)
    bc = np.asarray(params["aero_body_centre_m"], dtype=np.float64)
    cs, ns, As = _box_plates(bc, size)
    two = [0.0] * 6
    chord = params["aero_panel_chord_m"]
    cx = params["aero_panel_centre_x_m"]
    for ax, other in ((1, 2), (2, 1)):          # fins along +-y (normal z) and along +-z (normal y)
        span = 0.5 * (params["panel_tip_to_tip_m"] - size[ax])
        if span <= 0.0:
            continue
        for sgn in (1.0, -1.0):
            c = np.array([cx, bc[1], bc[2]])
            c[ax] = bc[ax] + sgn * (0.5 * size[ax] + 0.5 * span)
            n = np.zeros(3)
            n[other] = 1.0
            cs.append(c)
            ns.append(n)
            As.append(span * chord)
            two.append(1.0)
    lmag = params["magnetometer_boom_length_m"]
    mroot = bc + np.array([-0.5 * size[0], 0.0, 0.0])
    edge = params["aero_mag_platform_size_m"]
    if edge > 0.0:
        pc, pn, pa = _box_plates(mroot + np.array([-(lmag + 0.5 * edge), 0.0, 0.0]), np.full(3, edge))
        cs += pc
        ns += pn
        As += pa
        two += [0.0] * 6
    return (np.array(cs), np.array(ns), np.array(As), np.array(two),
            np.array([mroot]), np.array([[-1.0, 0.0, 0.0]]), np.array([lmag]),
            np.array([params["aero_mag_boom_diameter_m"]]),
            np.asarray(params["aero_trim_boom_root_m"], dtype=np.float64), np.array([0.0, -1.0, 0.0]),
            float(params["trim_boom_diameter_m"]), float(params["aero_sigma_n"]), float(params["aero_sigma_t"]))


def dcm_BO_312(psi: float, phi: float, theta: float) -> np.ndarray:
    """dcm_BO = R_y(theta) R_x(phi) R_z(psi), passive rotations (docs/INTERFACES.md)."""
    c, s = math.cos, math.sin
    Rz = np.array([[c(psi), s(psi), 0.0], [-s(psi), c(psi), 0.0], [0.0, 0.0, 1.0]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, c(phi), s(phi)], [0.0, -s(phi), c(phi)]])
    Ry = np.array([[c(theta), 0.0, -s(theta)], [0.0, 1.0, 0.0], [s(theta), 0.0, c(theta)]])
    return Ry @ Rx @ Rz


# ------------------------------------------------------------------------------------------- fit (Eqs. 7-10)
def fit_coefficients(params: Any, linear_boom_term: bool = False, n_angles: int = 5) -> dict[str, Any]:
    """Least-squares fit of the coefficient model T/P_d = N0 [+ N~_L L] + N_L L^2 + N_J Phi to the panel
    model at the seed's reference conditions (rho = aero_reference_density_kg_m3, V = aero_reference_speed_m_s,
    relative wind along +x_O, so Phi* = 0), over an attitude grid of ``n_angles``^3 points within
    +- aero_fit_max_angle_deg in (phi, theta, psi) and the boom lengths aero_fit_boom_lengths_m.

    Returns N0 (3,), NL (3,), NJ (3,3), NL_linear (3,) (zeros unless ``linear_boom_term``), rms and max
    residual torque over P_d (m^3), and the sample count."""
    geom = panel_geometry_from_params(params)
    rho = params["aero_reference_density_kg_m3"]
    V = params["aero_reference_speed_m_s"]
    P_d = 0.5 * rho * V * V
    amax = math.radians(params["aero_fit_max_angle_deg"])
    grid = np.linspace(-amax, amax, n_angles)
    rows, ys = [], []
    v_O = np.array([V, 0.0, 0.0])
    for L in params["aero_fit_boom_lengths_m"]:
        for phi in grid:
            for th in grid:
                for ps in grid:
                    vB = dcm_BO_312(ps, phi, th) @ v_O
                    T = panel_torque_B(vB, rho, float(L), *geom)
                    row = [1.0, L * L, phi, th, ps] + ([L] if linear_boom_term else [])
                    rows.append(row)
                    ys.append(T / P_d)
    A = np.array(rows)
    Y = np.array(ys)
    X, *_ = np.linalg.lstsq(A, Y, rcond=None)
    res = Y - A @ X
    return {"N0_m3": X[0], "NL_m": X[1], "NJ_m3_rad": X[2:5].T.copy(),
            "NL_linear_m2": X[5] if linear_boom_term else np.zeros(3),
            "rms_residual_m3": np.sqrt(np.mean(res ** 2, axis=0)), "max_residual_m3": np.abs(res).max(axis=0),
            "n_samples": int(A.shape[0]), "P_d_Pa": P_d}


def panel_fit_report(params: Any) -> dict[str, Any]:
    """The panel-model fit beside the seed's Eqs. 8-10 (plain lists, JSON-ready), plus the fit with the linear
    boom term of Eq. 5 and the boom length at which N0_z + N_L,z L^2 = 0 for both."""
    f = fit_coefficients(params)
    fl = fit_coefficients(params, linear_boom_term=True)

    def zero_yaw_L(n0: float, nl: float, nll: float = 0.0) -> float | None:
        roots = np.roots([nl, nll, n0]) if nl != 0.0 else np.array([-n0 / nll]) if nll else np.array([])
        good = [float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and r.real >= 0.0]
        return min(good) if good else None

    return {
        "conditions": {"density_kg_m3": params["aero_reference_density_kg_m3"],
                       "speed_m_s": params["aero_reference_speed_m_s"],
                       "max_angle_deg": params["aero_fit_max_angle_deg"],
                       "boom_lengths_m": list(params["aero_fit_boom_lengths_m"]),
                       "sigma_n": params["aero_sigma_n"], "sigma_t": params["aero_sigma_t"],
                       "self_shadowing": False},
        "seed": {"N0_m3": SEED_N0_M3.tolist(), "NL_m": SEED_NL_M.tolist(), "NJ_m3_rad": SEED_NJ_M3_RAD.tolist(),
                 "zero_yaw_boom_length_m": zero_yaw_L(SEED_N0_M3[2], SEED_NL_M[2])},
        "panel_fit": {"N0_m3": f["N0_m3"].tolist(), "NL_m": f["NL_m"].tolist(),
                      "NJ_m3_rad": f["NJ_m3_rad"].tolist(), "rms_residual_m3": f["rms_residual_m3"].tolist(),
                      "zero_yaw_boom_length_m": zero_yaw_L(f["N0_m3"][2], f["NL_m"][2])},
        "panel_fit_with_linear_term": {
            "N0_m3": fl["N0_m3"].tolist(), "NL_linear_m2": fl["NL_linear_m2"].tolist(), "NL_m": fl["NL_m"].tolist(),
            "NJ_m3_rad": fl["NJ_m3_rad"].tolist(), "rms_residual_m3": fl["rms_residual_m3"].tolist(),
            "zero_yaw_boom_length_m": zero_yaw_L(fl["N0_m3"][2], fl["NL_m"][2], fl["NL_linear_m2"][2])},
        "n_samples": f["n_samples"],
        # N_J fitted at each boom length alone: shows the L-dependence (cross terms L^2 Phi) that the seed's
        # structure (Eq. 7) leaves out and the joint fit averages
        "NJ_by_boom_length_m3_rad": {
            f"{L:g}": fit_coefficients(params.replace(aero_fit_boom_lengths_m=[float(L)] * 5))["NJ_m3_rad"].tolist()
            for L in params["aero_fit_boom_lengths_m"]},
    }
