"""Rigid body + momentum wheel (gyrostat) dynamics, fully nonlinear, with fixed-step RK4 in numba.

State per member ``x`` (9,): ``[q_BN (4, scalar-last), omega_BN_B_rad_s (3), h_wheel_Nms, boom_length_m]``.

Model (Hughes, "Spacecraft Attitude Dynamics", 1986, Sec. 3.4, gyrostat with one axial wheel):
the wheel spins about ``a = -y_B``; ``h_wheel_Nms`` is the wheel's absolute axial angular momentum
``J_w (a . omega + Omega_rel)``; ``I`` (config inertia, full tensor incl. products) is the spacecraft inertia
with the wheel's axial inertia excluded, so the total angular momentum is exactly ``H = I omega + a h``::

    I omega' = T_ext - omega x (I omega + a h) - a h'          (Euler's equation with the wheel)
    h'       = T_motor + T_friction(Omega_rel)                   (INTERFACES: dh/dt = +motor torque)
    q'       = 1/2 q (x)_Hamilton [omega, 0]                     (frames.py conventions)

The motor torque is limited to ``wheel_torque_max_Nm`` and cut when it would drive ``|Omega_rel|`` beyond
``wheel_speed_max_rpm``; friction is viscous + Coulomb on ``Omega_rel = h / J_w + omega_y``.
The trim boom length moves toward its command at ``trim_boom_rate_m_s`` (an exact ramp, applied per step).

External torques (``external_torque_B``): gravity gradient with the full inertia tensor
(``gravity_gradient.gg_torque_B``), aerodynamics (seed coefficient model ``aerodynamics.coefficient_torque_B``
plus the centre-of-mass offset drag torque, or the Eq. 3 panel model), magnetic ``m x B``
(``magnetics.coil_torque_B``) from the delivered coil dipole + residual dipole, and a cannonball solar
radiation pressure force acting at an offset centre of pressure (zero in eclipse), scaled per member.

Per-member physics parameters travel as one float64 vector ``pv`` (layout ``PV_*``), built by
``physics_vector(params)``; the environment at an instant is one packed row ``env`` (layout ``ENV_*``).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .frames import dcm_from_quat, quat_hamilton

__all__ = [
    "IQ", "IW", "IH", "IL", "NX", "NA", "NE", "ENV", "PV", "NPV", "physics_vector", "panel_geometry",
    "rigid_body_rhs", "wheel_net_torque", "external_torque_B", "delivered_dipole_B", "dynamics_rhs",
    "rk4_step", "rk4_into", "deriv_into", "torque_into", "mats_from_pv", "orbit_frame_elems",
    "angular_momentum_N", "kinetic_energy", "NWS", "NKB",
]

# state layout
IQ, IW, IH, IL = 0, 4, 7, 8
NX = 9
# actuator vector: [wheel_torque_cmd_Nm, m_x, m_y, m_z (A m^2), boom_length_cmd_m]
A_TW, A_M, A_L = 0, 1, 4
NA = 5

# packed environment row (one instant): see sim/plant.py pack_environment
ENV = dict(R=0, V=3, RHO=6, LAM=7, WXR=8, B=11, SUN=14, ECL=17, U=18, NMOT=19, F=20)
NE = 21
E_R, E_V, E_RHO, E_LAM, E_WXR, E_B, E_SUN, E_ECL = 0, 3, 6, 7, 8, 11, 14, 17

# physics vector layout
PV = dict(I=0, IINV=9, JW=18, TWMAX=19, FVISC=20, FCOUL=21, WMAX=22, MMAX=23, GERR=26, MRES=27,
          BOOMRATE=30, DENS=31, SUPER=32, GG=33, AERO=34, MAG=35, SRP=36, MU=37, N0=38, NL=41, NJ=44,
          NLLIN=53, ROOT=56, CDA=57, DCOM=58, SRPA=61, SRPREFL=62, SRPCP=63, PSRP=66, STUCK=67)
NPV = 68
P_I, P_IINV, P_JW, P_TWMAX, P_FVISC, P_FCOUL, P_WMAX = 0, 9, 18, 19, 20, 21, 22
P_MMAX, P_GERR, P_MRES, P_BOOMRATE, P_DENS, P_SUPER = 23, 26, 27, 30, 31, 32
P_GG, P_AERO, P_MAG, P_SRP, P_MU = 33, 34, 35, 36, 37
P_N0, P_NL, P_NJ, P_NLLIN, P_ROOT, P_CDA, P_DCOM = 38, 41, 44, 53, 56, 57, 58
P_SRPA, P_SRPREFL, P_SRPCP, P_PSRP = 61, 62, 63, 66
# fault injection (core/faults.py): 1 = wheel stuck to the body (mats[1] then holds (I + J_w a a^T)^-1)
P_STUCK = 67

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


def physics_vector(params: Any, srp_scale: float | None = None) -> np.ndarray:
    """Pack one member's physics parameters (a Params) into the float64 vector ``pv`` (layout ``PV``).

    ``srp_scale`` multiplies the SRP torque (default 1 if ``srp_enabled`` else 0).
    Inertia and aero coefficients come from the env layer's converters so both layers read them alike.
    """
    from .aerodynamics import aero_coefficients_from_params
    from .gravity_gradient import inertia_from_params

    p = params
    pv = np.zeros(NPV)
    inertia = np.asarray(inertia_from_params(p), dtype=float)
    pv[P_I:P_I + 9] = inertia.ravel()
    pv[P_IINV:P_IINV + 9] = np.linalg.inv(inertia).ravel()
    pv[P_JW] = p["wheel_inertia_kg_m2"]
    pv[P_TWMAX] = p["wheel_torque_max_Nm"]
    pv[P_FVISC] = p["wheel_friction_viscous_Nm_s"]
    pv[P_FCOUL] = p["wheel_friction_coulomb_Nm"]
    pv[P_WMAX] = p["wheel_speed_max_rpm"] / RPM_PER_RAD_S
    pv[P_MMAX:P_MMAX + 3] = [p["coil_dipole_max_x_A_m2"], p["coil_dipole_max_y_A_m2"], p["coil_dipole_max_z_A_m2"]]
    pv[P_GERR] = p["coil_gain_error_fraction"]
    pv[P_MRES:P_MRES + 3] = [p["residual_dipole_x_A_m2"], p["residual_dipole_y_A_m2"], p["residual_dipole_z_A_m2"]]
    pv[P_BOOMRATE] = p["trim_boom_rate_m_s"]
    pv[P_DENS] = p["atmosphere_density_scale"]
    pv[P_SUPER] = p["atmosphere_superrotation_scale"]
    pv[P_GG] = 1.0 if p["gravity_gradient_enabled"] else 0.0
    pv[P_AERO] = 0.0 if not p["aero_enabled"] else (1.0 if p["aero_model"] == "coefficient" else 2.0)
    pv[P_MAG] = 1.0 if p["magnetic_torque_enabled"] else 0.0
    pv[P_SRP] = (1.0 if p["srp_enabled"] else 0.0) if srp_scale is None else float(srp_scale)
    pv[P_MU] = p["earth_mu_km3_s2"] * 1e9
    n0, nl, nj, nl_lin, root, cda, d_b = aero_coefficients_from_params(p)
    pv[P_N0:P_N0 + 3] = n0
    pv[P_NL:P_NL + 3] = nl
    pv[P_NJ:P_NJ + 9] = np.asarray(nj, dtype=float).ravel()
    pv[P_NLLIN:P_NLLIN + 3] = nl_lin
    pv[P_ROOT] = root
    pv[P_CDA] = cda
    pv[P_DCOM:P_DCOM + 3] = d_b
    pv[P_SRPA] = p["srp_area_m2"]
    pv[P_SRPREFL] = p["srp_reflectivity"]
    pv[P_SRPCP:P_SRPCP + 3] = [p["srp_cp_offset_x_m"], p["srp_cp_offset_y_m"], p["srp_cp_offset_z_m"]]
    pv[P_PSRP] = p["solar_pressure_N_m2"]
    return pv


def panel_geometry(params: Any) -> tuple[np.ndarray, np.ndarray]:
    """The env layer's panel description (``aerodynamics.panel_geometry_from_params``) packed for the engine's
    kernels: ``(gbuf float64 (K,), gdims int64 [n_plates, n_cylinders])``. One flat buffer keeps the hot loop
    from passing (and reference-counting) thirteen arrays per torque evaluation."""
    from .aerodynamics import panel_geometry_from_params

    g = panel_geometry_from_params(params)
    n_p, n_c = int(np.asarray(g[2]).shape[0]), int(np.asarray(g[6]).shape[0])
    parts = [np.asarray(a, dtype=np.float64).ravel() for a in g[:10]] + [np.array([g[10], g[11], g[12]], dtype=float)]
    return np.ascontiguousarray(np.concatenate(parts)), np.array([n_p, n_c], dtype=np.int64)


@njit(cache=True)
def mv3(c: np.ndarray, v: np.ndarray) -> np.ndarray:
    """3x3 matrix times 3-vector without BLAS (numba's matmul calls BLAS, slow for 3x3)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = c[i, 0] * v[0] + c[i, 1] * v[1] + c[i, 2] * v[2]
    return out


@njit(cache=True)
def rigid_body_rhs(x: np.ndarray, inertia: np.ndarray, inertia_inv: np.ndarray, torque_ext_B: np.ndarray,
                   h_dot: float) -> np.ndarray:
    """Gyrostat derivative for a given external torque (N m, B) and wheel momentum rate h_dot (N m)."""
    q = x[IQ:IQ + 4]
    w = x[IW:IW + 3]
    h = x[IH]
    hb = mv3(inertia, w)
    hb[1] -= h                      # + a h, a = -y_B
    rhs = torque_ext_B - np.cross(w, hb)
    rhs[1] += h_dot                 # - a h'
    xd = np.zeros(NX)
    wq = np.zeros(4)
    wq[0:3] = w
    xd[IQ:IQ + 4] = 0.5 * quat_hamilton(q, wq)
    xd[IW:IW + 3] = mv3(inertia_inv, rhs)
    xd[IH] = h_dot
    return xd


@njit(cache=True)
def wheel_net_torque(x: np.ndarray, motor_cmd_Nm: float, pv: np.ndarray) -> float:
    """h' = limited motor torque + friction on the relative wheel speed (N m)."""
    return _wheel_rate(x[IH], x[IW + 1], motor_cmd_Nm, pv)


@njit(cache=True)
def delivered_dipole_B(m_cmd_B: np.ndarray, pv: np.ndarray) -> np.ndarray:
    """Coil dipole actually produced (A m^2, B): per-axis limit, gain error, plus the residual dipole."""
    m = np.empty(3)
    for k in range(3):
        mx = pv[P_MMAX + k]
        m[k] = min(mx, max(-mx, m_cmd_B[k])) * (1.0 + pv[P_GERR]) + pv[P_MRES + k]
    return m


from .aerodynamics import coefficient_torque_xyz, com_offset_torque_xyz, panel_torque_B, wind_angles_O  # noqa: E402
from .gravity_gradient import gg_torque_xyz  # noqa: E402
from .magnetics import coil_torque_xyz  # noqa: E402

NWS = 16          # scratch floats per member for torque_into / deriv_into
NKB = 6           # rows of the RK4 buffer: k1, k2, k3, k4, y_tmp, [delivered dipole]


@njit(cache=True)
def mats_from_pv(pv: np.ndarray) -> np.ndarray:
    """(3, 3, 3) per-member matrices: inertia, its inverse, aero N_J (from the physics vector)."""
    m = np.empty((3, 3, 3))
    for i in range(3):
        for j in range(3):
            m[0, i, j] = pv[P_I + 3 * i + j]
            m[1, i, j] = pv[P_IINV + 3 * i + j]
            m[2, i, j] = pv[P_NJ + 3 * i + j]
    return m


@njit(cache=True, inline="always")
def _dcm_elems(y: np.ndarray) -> tuple:
    """The nine elements of dcm_BN from the quaternion in y[0:4] (frames.dcm_from_quat, as scalars)."""
    x, yy, z, w = y[0], y[1], y[2], y[3]
    return (w * w + x * x - yy * yy - z * z, 2.0 * (x * yy + w * z), 2.0 * (x * z - w * yy),
            2.0 * (x * yy - w * z), w * w - x * x + yy * yy - z * z, 2.0 * (yy * z + w * x),
            2.0 * (x * z + w * yy), 2.0 * (yy * z - w * x), w * w - x * x - yy * yy + z * z)


@njit(cache=True, inline="always")
def orbit_frame_elems(env: np.ndarray) -> tuple:
    """The nine elements of dcm_ON (rows x_O, y_O, z_O in N) from an environment row (frames.dcm_ON)."""
    rx, ry, rz = env[E_R], env[E_R + 1], env[E_R + 2]
    vx, vy, vz = env[E_V], env[E_V + 1], env[E_V + 2]
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    zx, zy, zz = -rx / rn, -ry / rn, -rz / rn
    hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    yx, yy, yz = -hx / hn, -hy / hn, -hz / hn
    return (yy * zz - yz * zy, yz * zx - yx * zz, yx * zy - yy * zx, yx, yy, yz, zx, zy, zz)


@njit(cache=True)
def _panel_torque_packed(v_b: np.ndarray, rho: float, length_m: float, g: np.ndarray, dims: np.ndarray) -> np.ndarray:
    """aerodynamics.panel_torque_B on the packed geometry of ``panel_geometry``."""
    n_p, n_c = dims[0], dims[1]
    o = 0
    plate_c = g[o:o + 3 * n_p].reshape((n_p, 3))
    o += 3 * n_p
    plate_n = g[o:o + 3 * n_p].reshape((n_p, 3))
    o += 3 * n_p
    plate_a = g[o:o + n_p]
    o += n_p
    plate_two = g[o:o + n_p]
    o += n_p
    cyl_root = g[o:o + 3 * n_c].reshape((n_c, 3))
    o += 3 * n_c
    cyl_axis = g[o:o + 3 * n_c].reshape((n_c, 3))
    o += 3 * n_c
    cyl_len = g[o:o + n_c]
    o += n_c
    cyl_diam = g[o:o + n_c]
    o += n_c
    trim_root = g[o:o + 3]
    trim_axis = g[o + 3:o + 6]
    o += 6
    return panel_torque_B(v_b, rho, length_m, plate_c, plate_n, plate_a, plate_two, cyl_root, cyl_axis, cyl_len,
                          cyl_diam, trim_root, trim_axis, g[o], g[o + 1], g[o + 2])


@njit(cache=True, inline="always")
def _gg_part(c: tuple, env: np.ndarray, pv: np.ndarray, mats: np.ndarray, ws: np.ndarray) -> tuple:
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = c
    rx, ry, rz = env[E_R], env[E_R + 1], env[E_R + 2]
    ws[0] = c00 * rx + c01 * ry + c02 * rz
    ws[1] = c10 * rx + c11 * ry + c12 * rz
    ws[2] = c20 * rx + c21 * ry + c22 * rz
    return gg_torque_xyz(ws[0:3], mats[0], pv[P_MU])


@njit(cache=True, inline="always")
def _aero_part(c: tuple, y: np.ndarray, env: np.ndarray, pv: np.ndarray, mats: np.ndarray, geom: tuple,
               ws: np.ndarray) -> tuple:
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = c
    rho = env[E_RHO] * pv[P_DENS]
    lam = 1.0 + pv[P_SUPER] * (env[E_LAM] - 1.0)
    wx = env[E_V] - lam * env[E_WXR]
    wy = env[E_V + 1] - lam * env[E_WXR + 1]
    wz = env[E_V + 2] - lam * env[E_WXR + 2]
    ws[3] = c00 * wx + c01 * wy + c02 * wz
    ws[4] = c10 * wx + c11 * wy + c12 * wz
    ws[5] = c20 * wx + c21 * wy + c22 * wz
    if pv[P_AERO] > 1.5:
        t = _panel_torque_packed(ws[3:6], rho, y[IL], geom[0], geom[1])
        return t[0], t[1], t[2]
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = orbit_frame_elems(env)
    ws[6] = o00 * wx + o01 * wy + o02 * wz
    ws[7] = o10 * wx + o11 * wy + o12 * wz
    ws[8] = o20 * wx + o21 * wy + o22 * wz
    _, theta_s, psi_s = wind_angles_O(ws[6:9])
    # 3-1-2 angles of dcm_BO = dcm_BN dcm_ON^T (frames.euler312_from_dcm)
    b12 = c10 * o20 + c11 * o21 + c12 * o22
    b10 = c10 * o00 + c11 * o01 + c12 * o02
    b11 = c10 * o10 + c11 * o11 + c12 * o12
    b02 = c00 * o20 + c01 * o21 + c02 * o22
    b22 = c20 * o20 + c21 * o21 + c22 * o22
    phi = math.asin(min(1.0, max(-1.0, b12)))
    psi = math.atan2(-b10, b11)
    theta = math.atan2(-b02, b22)
    pd = 0.5 * rho * (wx * wx + wy * wy + wz * wz)
    tx, ty, tz = coefficient_torque_xyz(pd, phi, theta, psi, theta_s, psi_s, y[IL], pv[P_N0:P_N0 + 3],
                                        pv[P_NL:P_NL + 3], mats[2], pv[P_NLLIN:P_NLLIN + 3], pv[P_ROOT])
    if pv[P_CDA] > 0.0 and (pv[P_DCOM] != 0.0 or pv[P_DCOM + 1] != 0.0 or pv[P_DCOM + 2] != 0.0):
        dx, dy, dz = com_offset_torque_xyz(pd, ws[3:6], pv[P_CDA], pv[P_DCOM:P_DCOM + 3])
        tx += dx
        ty += dy
        tz += dz
    return tx, ty, tz


@njit(cache=True, inline="always")
def _mag_part(c: tuple, env: np.ndarray, mb: np.ndarray, ws: np.ndarray) -> tuple:
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = c
    bx, by, bz = env[E_B], env[E_B + 1], env[E_B + 2]
    ws[9] = c00 * bx + c01 * by + c02 * bz
    ws[10] = c10 * bx + c11 * by + c12 * bz
    ws[11] = c20 * bx + c21 * by + c22 * bz
    return coil_torque_xyz(mb, ws[9:12])


@njit(cache=True)
def _srp_part(c: tuple, env: np.ndarray, pv: np.ndarray) -> tuple:
    """Cannonball SRP: F = -P A (1 + refl) s_hat (away from the Sun) at the cp offset d: T = d x F."""
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = c
    sx, sy, sz = env[E_SUN], env[E_SUN + 1], env[E_SUN + 2]
    k = -pv[P_PSRP] * pv[P_SRPA] * (1.0 + pv[P_SRPREFL]) * pv[P_SRP]
    fx = k * (c00 * sx + c01 * sy + c02 * sz)
    fy = k * (c10 * sx + c11 * sy + c12 * sz)
    fz = k * (c20 * sx + c21 * sy + c22 * sz)
    dx, dy, dz = pv[P_SRPCP], pv[P_SRPCP + 1], pv[P_SRPCP + 2]
    return dy * fz - dz * fy, dz * fx - dx * fz, dx * fy - dy * fx


@njit(cache=True, inline="always")
def torque_into(y: np.ndarray, env: np.ndarray, mb: np.ndarray, pv: np.ndarray, mats: np.ndarray, geom: tuple,
                ws: np.ndarray) -> tuple:
    """External torque (N m, B) as a 3-tuple: gravity gradient, aero, coil + residual m x B, SRP.

    ``mb`` (3,) delivered dipole (A m^2, B); ``ws`` scratch (NWS,). Torque models are the env layer's kernels
    (gravity_gradient.gg_torque_B, aerodynamics.coefficient_torque_B / com_offset_torque_B / panel_torque_B,
    magnetics.coil_torque_B); the SRP cannonball is this module's. Each effect is its own (non-inlined)
    function so a switched-off effect costs nothing."""
    c = _dcm_elems(y)
    tx = 0.0
    ty = 0.0
    tz = 0.0
    if pv[P_GG] > 0.0:
        a0, a1, a2 = _gg_part(c, env, pv, mats, ws)
        tx += a0
        ty += a1
        tz += a2
    if pv[P_AERO] > 0.0:
        a0, a1, a2 = _aero_part(c, y, env, pv, mats, geom, ws)
        tx += a0
        ty += a1
        tz += a2
    if pv[P_MAG] > 0.0:
        a0, a1, a2 = _mag_part(c, env, mb, ws)
        tx += a0
        ty += a1
        tz += a2
    if pv[P_SRP] != 0.0 and env[E_ECL] < 0.5:
        a0, a1, a2 = _srp_part(c, env, pv)
        tx += a0
        ty += a1
        tz += a2
    return tx, ty, tz


@njit(cache=True, inline="always")
def _wheel_rate(h: float, w_y: float, motor_cmd_Nm: float, pv: np.ndarray) -> float:
    """h' = limited motor torque + friction on the relative wheel speed Omega_rel = h/J_w + omega_y (N m)."""
    omega_rel = h / pv[P_JW] + w_y
    tmax = pv[P_TWMAX]
    tm = min(tmax, max(-tmax, motor_cmd_Nm))
    if (omega_rel >= pv[P_WMAX] and tm > 0.0) or (omega_rel <= -pv[P_WMAX] and tm < 0.0):
        tm = 0.0
    tf = -pv[P_FVISC] * omega_rel
    if omega_rel > 0.0:
        tf -= pv[P_FCOUL]
    elif omega_rel < 0.0:
        tf += pv[P_FCOUL]
    return tm + tf


@njit(cache=True, inline="always")
def deriv_into(y: np.ndarray, env: np.ndarray, mb: np.ndarray, motor: float, pv: np.ndarray, mats: np.ndarray,
               geom: tuple, ws: np.ndarray, out: np.ndarray) -> None:
    """out = x' (9,) of the gyrostat at state y (boom rate left 0: the boom ramps exactly, see rk4)."""
    tx, ty, tz = torque_into(y, env, mb, pv, mats, geom, ws)
    wx, wy, wz = y[IW], y[IW + 1], y[IW + 2]
    h = y[IH]
    stuck = pv[P_STUCK] > 0.5
    hdot = 0.0 if stuck else _wheel_rate(h, wy, motor, pv)
    im = mats[0]
    hbx = im[0, 0] * wx + im[0, 1] * wy + im[0, 2] * wz
    hby = im[1, 0] * wx + im[1, 1] * wy + im[1, 2] * wz - h          # + a h, a = -y_B
    hbz = im[2, 0] * wx + im[2, 1] * wy + im[2, 2] * wz
    rx = tx - (wy * hbz - wz * hby)
    ry = ty - (wz * hbx - wx * hbz) + hdot                          # - a h'
    rz = tz - (wx * hby - wy * hbx)
    ii = mats[1]
    out[IW] = ii[0, 0] * rx + ii[0, 1] * ry + ii[0, 2] * rz
    out[IW + 1] = ii[1, 0] * rx + ii[1, 1] * ry + ii[1, 2] * rz
    out[IW + 2] = ii[2, 0] * rx + ii[2, 1] * ry + ii[2, 2] * rz
    if stuck:
        # wheel locked to the body (fault wheel_stuck): h = J_w a.w = -J_w w_y, so
        # (I + J_w a a^T) w' = T - w x (I w + a h) (mats[1] holds that inverse) and h' = -J_w w_y'
        hdot = -pv[P_JW] * out[IW + 1]
    q0, q1, q2, q3 = y[0], y[1], y[2], y[3]                          # q' = 1/2 q (x) [w, 0]
    out[0] = 0.5 * (q3 * wx + q1 * wz - q2 * wy)
    out[1] = 0.5 * (q3 * wy + q2 * wx - q0 * wz)
    out[2] = 0.5 * (q3 * wz + q0 * wy - q1 * wx)
    out[3] = -0.5 * (q0 * wx + q1 * wy + q2 * wz)
    out[IH] = hdot
    out[IL] = 0.0


@njit(cache=True)
def external_torque_B(x: np.ndarray, env: np.ndarray, m_B: np.ndarray, pv: np.ndarray, geom: tuple) -> np.ndarray:
    """Sum of external torques (N m, B) at state x, environment row env, delivered dipole m_B (A m^2)."""
    tx, ty, tz = torque_into(x, env, m_B, pv, mats_from_pv(pv), geom, np.zeros(NWS))
    return np.array([tx, ty, tz])


@njit(cache=True)
def dynamics_rhs(x: np.ndarray, env: np.ndarray, act: np.ndarray, pv: np.ndarray, geom: tuple) -> np.ndarray:
    """Full nonlinear RHS x' = f(x, env, act): torques, gyrostat, boom ramp rate (for linearization)."""
    m_b = delivered_dipole_B(act[A_M:A_M + 3], pv)
    xd = np.zeros(NX)
    deriv_into(x, env, m_b, act[A_TW], pv, mats_from_pv(pv), geom, np.zeros(NWS), xd)
    dl = act[A_L] - x[IL]
    xd[IL] = pv[P_BOOMRATE] if dl > 0.0 else (-pv[P_BOOMRATE] if dl < 0.0 else 0.0)
    return xd


@njit(cache=True, inline="always")
def _boom_at(l0: float, l_cmd: float, rate: float, tau: float) -> float:
    d = l_cmd - l0
    s = rate * tau
    return l0 + min(s, max(-s, d))


@njit(cache=True, inline="always")
def rk4_into(x: np.ndarray, env_rows: np.ndarray, act: np.ndarray, pv: np.ndarray, mats: np.ndarray,
             geom: tuple, dt: float, substeps: int, ws: np.ndarray, kb: np.ndarray) -> None:
    """Advance x in place by one control period dt (s): ``substeps`` RK4 steps, quaternion renormalized.

    ``env_rows`` (2*substeps+1, NE): the environment at t, t + h/2, t + h, ... (h = dt/substeps). Actuator
    commands are held over the period (zero-order hold); the boom ramps exactly toward act[4].
    ``ws`` (NWS,) and ``kb`` (NKB, NX) are scratch buffers (no allocation in the loop)."""
    k1 = kb[0]
    k2 = kb[1]
    k3 = kb[2]
    k4 = kb[3]
    yt = kb[4]
    mb = kb[5, 0:3]
    for k in range(3):
        mx = pv[P_MMAX + k]
        mb[k] = min(mx, max(-mx, act[A_M + k])) * (1.0 + pv[P_GERR]) + pv[P_MRES + k]
    motor = act[A_TW]
    h = dt / substeps
    l0 = x[IL]
    rate = pv[P_BOOMRATE]
    for j in range(substeps):
        x[IL] = _boom_at(l0, act[A_L], rate, j * h)
        lm = _boom_at(l0, act[A_L], rate, (j + 0.5) * h)
        le = _boom_at(l0, act[A_L], rate, (j + 1.0) * h)
        deriv_into(x, env_rows[2 * j], mb, motor, pv, mats, geom, ws, k1)
        for i in range(NX):
            yt[i] = x[i] + 0.5 * h * k1[i]
        yt[IL] = lm
        deriv_into(yt, env_rows[2 * j + 1], mb, motor, pv, mats, geom, ws, k2)
        for i in range(NX):
            yt[i] = x[i] + 0.5 * h * k2[i]
        yt[IL] = lm
        deriv_into(yt, env_rows[2 * j + 1], mb, motor, pv, mats, geom, ws, k3)
        for i in range(NX):
            yt[i] = x[i] + h * k3[i]
        yt[IL] = le
        deriv_into(yt, env_rows[2 * j + 2], mb, motor, pv, mats, geom, ws, k4)
        for i in range(NX):
            x[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        qn = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3])
        for i in range(4):
            x[i] = x[i] / qn
        x[IL] = le


@njit(cache=True)
def rk4_step(x: np.ndarray, env_rows: np.ndarray, act: np.ndarray, pv: np.ndarray, geom: tuple, dt: float,
             substeps: int) -> np.ndarray:
    """Functional form of ``rk4_into``: returns the state one control period later (x unchanged)."""
    y = x.copy()
    rk4_into(y, env_rows, act, pv, mats_from_pv(pv), geom, dt, substeps, np.zeros(NWS), np.zeros((NKB, NX)))
    return y


def angular_momentum_N(x: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Total angular momentum H = I omega + a h, in N components (N m s)."""
    c_bn = dcm_from_quat(np.ascontiguousarray(x[IQ:IQ + 4]))
    hb = inertia @ x[IW:IW + 3]
    hb[1] -= x[IH]
    return c_bn.T @ hb


def kinetic_energy(x: np.ndarray, inertia: np.ndarray, wheel_inertia: float) -> float:
    """Rotational kinetic energy (J) of the gyrostat, exactly 1/2 w.I w + h^2 / (2 J_w) (Hughes 1986 Sec. 3.4).

    With no motor or friction torque h is constant, so both parts are conserved separately."""
    w = x[IW:IW + 3]
    return 0.5 * float(w @ inertia @ w) + 0.5 * x[IH] ** 2 / wheel_inertia
