"""Structure-of-arrays kernel, derivative stage: the state derivative of a block's lanes (sim/soa.py drives it).

``_deriv_block`` is dynamics.deriv_into for every lane of a block, one loop over the lanes per effect; each
loop is its own ``inline="always"`` function, which numba inlines at IR level, so the compiled stage is the
same sequence of whole loops LLVM vectorizes. The expressions are the scalar path's, operation for operation
and in the same order (sim/soa.py's docstring). This module also holds the block's scratch layout, shared
with the sensor and flight-logic stage (sim/soa_sense.py).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.aerodynamics import wind_angles_O
from ..core.dynamics import (E_B, E_ECL, E_LAM, E_R, E_RHO, E_SUN, E_V, E_WXR, P_AERO, P_CDA, P_DCOM, P_DENS,
                             P_FCOUL, P_FVISC, P_GG, P_JW, P_MAG, P_MU, P_N0, P_NL, P_NLLIN, P_PSRP, P_ROOT,
                             P_SRP, P_SRPA, P_SRPCP, P_SRPREFL, P_STUCK, P_SUPER, P_TWMAX, P_WMAX,
                             _panel_torque_packed)

__all__ = ["NW"]

# scratch rows per lane: stage state, RK4 sum, derivative, delivered dipole, wind angles, ...
W_MB, W_MOTOR, W_L0, W_LCMD, W_RATE, W_LM, W_LE = 0, 3, 4, 5, 6, 7, 8
W_THS, W_PSS = 9, 10          # theta*, psi* of the relative wind (per lane)
W_PX, W_PY, W_PZ = 11, 12, 13  # panel-model torque (lanes flying the panel model)
W_SPIKE = 14                  # IR interference profile at this step
W_IROK, W_ROLL, W_PITCH, W_GYRO, W_TACH = 15, 16, 17, 18, 19
W_IRDO, W_GDO, W_WASD = 20, 21, 22
W_C = 23                      # the nine elements of dcm_BN at the stage state
W_TX, W_TY, W_TZ = 32, 33, 34  # external torque sum
W_PHI, W_THE, W_PSI = 35, 36, 37  # 3-1-2 angles of B vs O at the stage state
W_AX, W_AY, W_AZ = 38, 39, 40  # aero torque (coefficient model)
W_CR, W_SR, W_CP, W_SP = 41, 42, 43, 44  # cos, sin of the held IR roll and pitch
W_HD = 45                     # wheel momentum rate
NW = 46


@njit(cache=True, inline="always", error_model="numpy")
def _dcm9(x, yy, z, w):
    return (w * w + x * x - yy * yy - z * z, 2.0 * (x * yy + w * z), 2.0 * (x * z - w * yy),
            2.0 * (x * yy - w * z), w * w - x * x + yy * yy - z * z, 2.0 * (yy * z + w * x),
            2.0 * (x * z + w * yy), 2.0 * (yy * z - w * x), w * w - x * x - yy * yy + z * z)


@njit(cache=True, inline="always", error_model="numpy")
def _dcm_loop(n, y, ws):
    """dcm_BN of every lane's stage state into ws[W_C..], the external torque sum cleared."""
    for i in range(n):
        c00, c01, c02, c10, c11, c12, c20, c21, c22 = _dcm9(y[0, i], y[1, i], y[2, i], y[3, i])
        ws[W_C + 0, i] = c00
        ws[W_C + 1, i] = c01
        ws[W_C + 2, i] = c02
        ws[W_C + 3, i] = c10
        ws[W_C + 4, i] = c11
        ws[W_C + 5, i] = c12
        ws[W_C + 6, i] = c20
        ws[W_C + 7, i] = c21
        ws[W_C + 8, i] = c22
        ws[W_TX, i] = 0.0
        ws[W_TY, i] = 0.0
        ws[W_TZ, i] = 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _gravity_gradient_loop(n, env, r, pv, mt, ws):
    """Gravity-gradient torque added to the sum (0.0 for the lanes without it)."""
    rx, ry, rz = env[r, E_R], env[r, E_R + 1], env[r, E_R + 2]
    for i in range(n):
        c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
        c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
        c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
        x = c00 * rx + c01 * ry + c02 * rz
        yb = c10 * rx + c11 * ry + c12 * rz
        z = c20 * rx + c21 * ry + c22 * rz
        r2 = x * x + yb * yb + z * z
        k = 3.0 * pv[P_MU, i] / (r2 * r2 * math.sqrt(r2))
        ix = mt[0, i] * x + mt[1, i] * yb + mt[2, i] * z
        iy = mt[3, i] * x + mt[4, i] * yb + mt[5, i] * z
        iz = mt[6, i] * x + mt[7, i] * yb + mt[8, i] * z
        on = pv[P_GG, i] > 0.0
        ws[W_TX, i] += k * (yb * iz - z * iy) if on else 0.0
        ws[W_TY, i] += k * (z * ix - x * iz) if on else 0.0
        ws[W_TZ, i] += k * (x * iy - yb * ix) if on else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _body_angles_loop(n, o, ws):
    """3-1-2 angles of B vs O of every lane into ws[W_PHI], ws[W_THE], ws[W_PSI] (libm calls: scalar loop)."""
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
    for i in range(n):
        c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
        c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
        c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
        b12 = c10 * o20 + c11 * o21 + c12 * o22
        b10 = c10 * o00 + c11 * o01 + c12 * o02
        b11 = c10 * o10 + c11 * o11 + c12 * o12
        b02 = c00 * o20 + c01 * o21 + c02 * o22
        b22 = c20 * o20 + c21 * o21 + c22 * o22
        ws[W_PHI, i] = math.asin(min(1.0, max(-1.0, b12)))
        ws[W_PSI, i] = math.atan2(-b10, b11)
        ws[W_THE, i] = math.atan2(-b02, b22)


@njit(cache=True, inline="always", error_model="numpy")
def _coefficient_aero_loop(n, y, env, r, uni, th_u, ps_u, pv, mt, ws):
    """Coefficient-model aero torque of every lane into ws[W_AX..W_AZ] (not yet added to the sum)."""
    vx, vy, vz = env[r, E_V], env[r, E_V + 1], env[r, E_V + 2]
    erho, elam = env[r, E_RHO], env[r, E_LAM]
    qx, qy, qz = env[r, E_WXR], env[r, E_WXR + 1], env[r, E_WXR + 2]
    for i in range(n):
        rho = erho * pv[P_DENS, i]
        lam = 1.0 + pv[P_SUPER, i] * (elam - 1.0)
        wx = vx - lam * qx
        wy = vy - lam * qy
        wz = vz - lam * qz
        theta_s = th_u if uni else ws[W_THS, i]
        psi_s = ps_u if uni else ws[W_PSS, i]
        pd = 0.5 * rho * (wx * wx + wy * wy + wz * wz)
        lb = max(y[8, i] + pv[P_ROOT, i], 0.0)
        a0 = ws[W_PHI, i]
        a1 = ws[W_THE, i] + theta_s
        a2 = ws[W_PSI, i] + psi_s
        ax = pd * (pv[P_N0, i] + pv[P_NLLIN, i] * lb + pv[P_NL, i] * lb * lb + mt[18, i] * a0
                   + mt[19, i] * a1 + mt[20, i] * a2)
        ay = pd * (pv[P_N0 + 1, i] + pv[P_NLLIN + 1, i] * lb + pv[P_NL + 1, i] * lb * lb + mt[21, i] * a0
                   + mt[22, i] * a1 + mt[23, i] * a2)
        az = pd * (pv[P_N0 + 2, i] + pv[P_NLLIN + 2, i] * lb + pv[P_NL + 2, i] * lb * lb + mt[24, i] * a0
                   + mt[25, i] * a1 + mt[26, i] * a2)
        ws[W_AX, i] = ax
        ws[W_AY, i] = ay
        ws[W_AZ, i] = az


@njit(cache=True, inline="always", error_model="numpy")
def _com_offset_loop(n, env, r, pv, ws):
    """Drag torque of a centre-of-mass offset added to ws[W_AX..W_AZ] (unchanged for the lanes without one)."""
    vx, vy, vz = env[r, E_V], env[r, E_V + 1], env[r, E_V + 2]
    erho, elam = env[r, E_RHO], env[r, E_LAM]
    qx, qy, qz = env[r, E_WXR], env[r, E_WXR + 1], env[r, E_WXR + 2]
    for i in range(n):
        c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
        c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
        c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
        rho = erho * pv[P_DENS, i]
        lam = 1.0 + pv[P_SUPER, i] * (elam - 1.0)
        wx = vx - lam * qx
        wy = vy - lam * qy
        wz = vz - lam * qz
        pd = 0.5 * rho * (wx * wx + wy * wy + wz * wz)
        v0 = c00 * wx + c01 * wy + c02 * wz
        v1 = c10 * wx + c11 * wy + c12 * wz
        v2 = c20 * wx + c21 * wy + c22 * wz
        d0, d1, d2 = pv[P_DCOM, i], pv[P_DCOM + 1, i], pv[P_DCOM + 2, i]
        cda = pv[P_CDA, i]
        vn = math.sqrt(v0 ** 2 + v1 ** 2 + v2 ** 2)
        kk = -pd * cda / vn
        fx0 = kk * v0
        fx1 = kk * v1
        fx2 = kk * v2
        com = cda > 0.0 and (d0 != 0.0 or d1 != 0.0 or d2 != 0.0)
        ws[W_AX, i] = ws[W_AX, i] + -(d1 * fx2 - d2 * fx1) if com else ws[W_AX, i]
        ws[W_AY, i] = ws[W_AY, i] + -(d2 * fx0 - d0 * fx2) if com else ws[W_AY, i]
        ws[W_AZ, i] = ws[W_AZ, i] + -(d0 * fx1 - d1 * fx0) if com else ws[W_AZ, i]


@njit(cache=True, inline="always", error_model="numpy")
def _aero_sum_loop(n, pv, ws):
    """The coefficient-model aero torque added to the sum (0.0 for the lanes flying another model or none)."""
    for i in range(n):
        on = pv[P_AERO, i] > 0.0 and pv[P_AERO, i] <= 1.5
        ws[W_TX, i] += ws[W_AX, i] if on else 0.0
        ws[W_TY, i] += ws[W_AY, i] if on else 0.0
        ws[W_TZ, i] += ws[W_AZ, i] if on else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _panel_aero_loop(n, y, env, r, pv, geom, ws):
    """Panel-model aero torque (seed Eq. 3) added to the sum: scalar per lane, not the vectorized path."""
    vx, vy, vz = env[r, E_V], env[r, E_V + 1], env[r, E_V + 2]
    erho, elam = env[r, E_RHO], env[r, E_LAM]
    qx, qy, qz = env[r, E_WXR], env[r, E_WXR + 1], env[r, E_WXR + 2]
    for i in range(n):
        if pv[P_AERO, i] > 1.5:
            c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
            c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
            c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
            lam = 1.0 + pv[P_SUPER, i] * (elam - 1.0)
            wx = vx - lam * qx
            wy = vy - lam * qy
            wz = vz - lam * qz
            vb = np.empty(3)
            vb[0] = c00 * wx + c01 * wy + c02 * wz
            vb[1] = c10 * wx + c11 * wy + c12 * wz
            vb[2] = c20 * wx + c21 * wy + c22 * wz
            t = _panel_torque_packed(vb, erho * pv[P_DENS, i], y[8, i], geom[0], geom[1])
            ws[W_TX, i] += t[0]
            ws[W_TY, i] += t[1]
            ws[W_TZ, i] += t[2]


@njit(cache=True, inline="always", error_model="numpy")
def _magnetic_loop(n, env, r, pv, ws):
    """Magnetic torque of the delivered dipole ws[W_MB..] added to the sum (0.0 for the lanes without it)."""
    bnx, bny, bnz = env[r, E_B], env[r, E_B + 1], env[r, E_B + 2]
    for i in range(n):
        c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
        c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
        c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
        b0 = c00 * bnx + c01 * bny + c02 * bnz
        b1 = c10 * bnx + c11 * bny + c12 * bnz
        b2 = c20 * bnx + c21 * bny + c22 * bnz
        m0, m1, m2 = ws[W_MB, i], ws[W_MB + 1, i], ws[W_MB + 2, i]
        on = pv[P_MAG, i] > 0.0
        ws[W_TX, i] += m1 * b2 - m2 * b1 if on else 0.0
        ws[W_TY, i] += m2 * b0 - m0 * b2 if on else 0.0
        ws[W_TZ, i] += m0 * b1 - m1 * b0 if on else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _srp_loop(n, env, r, pv, ws):
    """Solar radiation pressure torque added to the sum (0.0 for the lanes without it; the caller skips eclipse)."""
    snx, sny, snz = env[r, E_SUN], env[r, E_SUN + 1], env[r, E_SUN + 2]
    for i in range(n):
        c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
        c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
        c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
        kk = -pv[P_PSRP, i] * pv[P_SRPA, i] * (1.0 + pv[P_SRPREFL, i]) * pv[P_SRP, i]
        fx = kk * (c00 * snx + c01 * sny + c02 * snz)
        fy = kk * (c10 * snx + c11 * sny + c12 * snz)
        fz = kk * (c20 * snx + c21 * sny + c22 * snz)
        dx, dy, dz = pv[P_SRPCP, i], pv[P_SRPCP + 1, i], pv[P_SRPCP + 2, i]
        on = pv[P_SRP, i] != 0.0
        ws[W_TX, i] += dy * fz - dz * fy if on else 0.0
        ws[W_TY, i] += dz * fx - dx * fz if on else 0.0
        ws[W_TZ, i] += dx * fy - dy * fx if on else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _gyrostat_torque_loop(n, y, pv, mt, ws):
    """Wheel torque (dynamics._wheel_rate) and the gyroscopic term: the net body torque in ws[W_TX..W_TZ], the
    wheel momentum rate in ws[W_HD]."""
    for i in range(n):
        tx, ty, tz = ws[W_TX, i], ws[W_TY, i], ws[W_TZ, i]
        wx, wy, wz = y[4, i], y[5, i], y[6, i]
        h = y[7, i]
        jw = pv[P_JW, i]
        omega_rel = h / jw + wy
        tmax = pv[P_TWMAX, i]
        tm = min(tmax, max(-tmax, ws[W_MOTOR, i]))
        wmax = pv[P_WMAX, i]
        tm = 0.0 if (omega_rel >= wmax and tm > 0.0) or (omega_rel <= -wmax and tm < 0.0) else tm
        tf = -pv[P_FVISC, i] * omega_rel
        fc = pv[P_FCOUL, i]
        tf = tf - fc if omega_rel > 0.0 else (tf + fc if omega_rel < 0.0 else tf)
        stuck = pv[P_STUCK, i] > 0.5
        hdot = 0.0 if stuck else tm + tf
        hbx = mt[0, i] * wx + mt[1, i] * wy + mt[2, i] * wz
        hby = mt[3, i] * wx + mt[4, i] * wy + mt[5, i] * wz - h
        hbz = mt[6, i] * wx + mt[7, i] * wy + mt[8, i] * wz
        ws[W_TX, i] = tx - (wy * hbz - wz * hby)
        ws[W_TY, i] = ty - (wz * hbx - wx * hbz) + hdot
        ws[W_TZ, i] = tz - (wx * hby - wy * hbx)
        ws[W_HD, i] = hdot


@njit(cache=True, inline="always", error_model="numpy")
def _body_rate_loop(n, pv, mt, ws, out):
    """out[4..7]: the body rate's derivative (inverse inertia times the net torque) and the wheel momentum's."""
    for i in range(n):
        rrx, rry, rrz = ws[W_TX, i], ws[W_TY, i], ws[W_TZ, i]
        o1 = mt[12, i] * rrx + mt[13, i] * rry + mt[14, i] * rrz
        out[4, i] = mt[9, i] * rrx + mt[10, i] * rry + mt[11, i] * rrz
        out[5, i] = o1
        out[6, i] = mt[15, i] * rrx + mt[16, i] * rry + mt[17, i] * rrz
        out[7, i] = -pv[P_JW, i] * o1 if pv[P_STUCK, i] > 0.5 else ws[W_HD, i]


@njit(cache=True, inline="always", error_model="numpy")
def _kinematics_loop(n, y, out):
    """out[0..3]: the quaternion's derivative; out[8] = 0 (the boom length is ramped, not integrated)."""
    for i in range(n):
        q0, q1, q2, q3 = y[0, i], y[1, i], y[2, i], y[3, i]
        wx, wy, wz = y[4, i], y[5, i], y[6, i]
        out[0, i] = 0.5 * (q3 * wx + q1 * wz - q2 * wy)
        out[1, i] = 0.5 * (q3 * wy + q2 * wx - q0 * wz)
        out[2, i] = 0.5 * (q3 * wz + q0 * wy - q1 * wx)
        out[3, i] = -0.5 * (q0 * wx + q1 * wy + q2 * wz)
        out[8, i] = 0.0


@njit(cache=True, error_model="numpy")
def _deriv_block(n, y, env, r, o, uni, th_u, ps_u, pv, mt, geom, ws, flags, out):
    """out (NX, n) = x' at the stage states y (NX, n) with environment row r (dynamics.deriv_into).

    One loop over the lanes per effect, each skipped for the whole block when no lane needs it (``flags``:
    [any gravity gradient, any coefficient aero, any panel aero, any magnetic, any SRP, any com offset, any
    stuck wheel]); within a loop, a lane without the effect adds a selected 0.0. ``uni``: the lanes share the
    wind angles (th_u, ps_u), else they are in ws[W_THS], ws[W_PSS]. The sums run in the scalar order
    (gravity gradient, aero, magnetic, SRP)."""
    lit = env[r, E_ECL] < 0.5
    f_gg, f_co, f_pa, f_mag, f_srp, f_com = (flags[0], flags[1], flags[2], flags[3], flags[4], flags[5])
    _dcm_loop(n, y, ws)
    if f_gg:
        _gravity_gradient_loop(n, env, r, pv, mt, ws)
    if f_co:
        _body_angles_loop(n, o, ws)
        _coefficient_aero_loop(n, y, env, r, uni, th_u, ps_u, pv, mt, ws)
        if f_com:
            _com_offset_loop(n, env, r, pv, ws)
        _aero_sum_loop(n, pv, ws)
    if f_pa:
        _panel_aero_loop(n, y, env, r, pv, geom, ws)
    if f_mag:
        _magnetic_loop(n, env, r, pv, ws)
    if f_srp and lit:
        _srp_loop(n, env, r, pv, ws)
    # gyrostat with the wheel (dynamics.deriv_into, dynamics._wheel_rate), in three loops: few stores per
    # loop keep LLVM's runtime alias checks within its limits (a loop with more is left scalar)
    _gyrostat_torque_loop(n, y, pv, mt, ws)
    _body_rate_loop(n, pv, mt, ws, out)
    _kinematics_loop(n, y, out)


@njit(cache=True, error_model="numpy")
def _wind_block(n, env, r, o, pv, ws, uni):
    """theta*, psi* of the relative wind at row r: one pair for the block (uni) or one per lane."""
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
    elam = env[r, E_LAM]
    vv = np.empty(3)
    m = 1 if uni else n
    th = 0.0
    ps = 0.0
    for i in range(m):
        lam = 1.0 + pv[P_SUPER, i] * (elam - 1.0)
        wx = env[r, E_V] - lam * env[r, E_WXR]
        wy = env[r, E_V + 1] - lam * env[r, E_WXR + 1]
        wz = env[r, E_V + 2] - lam * env[r, E_WXR + 2]
        vv[0] = o00 * wx + o01 * wy + o02 * wz
        vv[1] = o10 * wx + o11 * wy + o12 * wz
        vv[2] = o20 * wx + o21 * wy + o22 * wz
        _, th, ps = wind_angles_O(vv)
        ws[W_THS, i] = th
        ws[W_PSS, i] = ps
    return th, ps
