"""Structure-of-arrays batch kernel: the members of a block side by side in SIMD lanes.

The scalar kernel (``batch._run_segment``) steps one member after the other through ``plant.member_step``;
every member runs the same scalar code. This kernel steps a block of members together: state, parameters
and scratch are laid out (field, member), every stage of a control step is one loop over the block's
members, and the per-member branches of the physics, the sensors and the flight logic are selects. LLVM then
emits 4-wide AVX2 code for the loop bodies (``vector_width_report`` reads it back from the compiled code);
the libm calls (asin, atan2, sin, cos) stay scalar calls inside the vector loops.

The same numbers: every expression is the scalar path's, operation for operation and in the same order
(no fast-math, no fused multiply-add: LLVM only contracts under fast-math flags), and quantities that depend
only on the environment row (the orbit frame, the on-board ephemeris, the relative wind's angles when the
members share their super-rotation scale) are computed once per block and used by every lane. A batch run
through this kernel is bit-identical to the scalar kernel (test/sim/test_soa.py checks it with every effect,
fault and flight-logic branch exercised). Member data that are the same for every member (environment rows,
panel geometry) are broadcast scalars.

Layout (member axis last, C order): x (NX, B), pv (NPV, B), mats (27, B) = inertia, its inverse, aero N_J,
sp (NSP, B), fp (NFP, B), hold (NM, B), fsw state (NFS, B), accumulators (NACC, B), noise (3, steps, B).
``prange`` runs over blocks of ``lanes`` members; a block copies its columns into local (field, lanes)
arrays for a segment and writes them back at its end.
"""
from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from numba import njit, prange

from ..core.aerodynamics import wind_angles_O
from ..core.dynamics import (E_B, E_ECL, E_LAM, E_R, E_RHO, E_SUN, E_V, E_WXR, NA, NX, P_AERO, P_BOOMRATE,
                             P_CDA, P_DCOM, P_DENS, P_FCOUL, P_FVISC, P_GERR, P_GG, P_JW, P_MAG, P_MMAX,
                             P_MRES, P_MU, P_N0, P_NL, P_NLLIN, P_PSRP, P_ROOT, P_SRP, P_SRPA, P_SRPCP,
                             P_SRPREFL, P_STUCK, P_SUPER, P_TWMAX, P_WMAX, RPM_PER_RAD_S, _panel_torque_packed,
                             orbit_frame_elems)
from ..core.flight_logic import (F_BAND, F_BIAS, F_BOOM, F_BOUND, F_COILS, F_DUMP, F_FIREX, F_FIREY, F_FIREZ,
                                 F_LROLL, F_MODE, F_RCOUNT, F_RFILT, F_RIDX, F_RING,
                                 F_RSUM, F_RYERR, F_RYKIND, _wrap)
from ..core.flight_logic import P_AUTH as FP_AUTH
from ..core.flight_logic import P_EQWIN as FP_EQWIN
from ..core.flight_logic import P_GAIN as FP_GAIN
from ..core.flight_logic import P_IYY as FP_IYY
from ..core.flight_logic import P_JW as FP_JW
from ..core.flight_logic import P_MX as FP_MX
from ..core.flight_logic import P_MY as FP_MY
from ..core.flight_logic import P_MZ as FP_MZ
from ..core.flight_logic import P_NAVG as FP_NAVG
from ..core.flight_logic import P_NOM as FP_NOM
from ..core.flight_logic import P_POLEWIN as FP_POLEWIN
from ..core.flight_logic import P_SINI as FP_SINI
from ..core.flight_logic import P_STOP as FP_STOP
from ..core.flight_logic import P_WN as FP_WN
from ..core.flight_logic import P_ZETA as FP_ZETA
from ..core.sensors import (S_DROP, S_GB, S_GDR, S_GHOLD, S_GK0, S_GSIG, S_IRHOLD, S_IRQ, S_IRSIG, S_JW,
                            S_PITCHB, S_ROLLB, S_SPK0, S_SPKN, S_SPKP, S_SPKR, S_SPKSH, S_TQ, _spike_shape)

__all__ = ["run_segment_soa", "LANES", "NFH", "vector_width_report", "FLOPS_PER_MEMBER_STEP"]

LANES = 32          # members per block (a multiple of the 4 doubles of an AVX2 register)
# fsw state entries held per lane in the block (the ring buffer of IR roll samples stays in the global array)
NFH = F_RING + 4
_HEAD = F_RING      # entries 0 .. F_RING-1 map to themselves; F_LROLL.. F_LTACH to F_RING .. F_RING+3
H_LROLL, H_LPITCH, H_LGYRO, H_LTACH = F_RING, F_RING + 1, F_RING + 2, F_RING + 3
# accumulator rows (batch.A_*)
A_STEPS, A_DUMP_STARTS, A_DUMP_STEPS, A_CX, A_CY, A_CZ, A_RPM_MIN, A_RPM_MAX = range(8)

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


@njit(cache=True, error_model="numpy")
def _deriv_block(n, y, env, r, o, uni, th_u, ps_u, pv, mt, geom, ws, flags, out):
    """out (NX, n) = x' at the stage states y (NX, n) with environment row r (dynamics.deriv_into).

    One loop over the lanes per effect, each skipped for the whole block when no lane needs it (``flags``:
    [any gravity gradient, any coefficient aero, any panel aero, any magnetic, any SRP, any com offset, any
    stuck wheel]); within a loop, a lane without the effect adds a selected 0.0. ``uni``: the lanes share the
    wind angles (th_u, ps_u), else they are in ws[W_THS], ws[W_PSS]. The sums run in the scalar order
    (gravity gradient, aero, magnetic, SRP)."""
    rx, ry, rz = env[r, E_R], env[r, E_R + 1], env[r, E_R + 2]
    vx, vy, vz = env[r, E_V], env[r, E_V + 1], env[r, E_V + 2]
    erho, elam = env[r, E_RHO], env[r, E_LAM]
    qx, qy, qz = env[r, E_WXR], env[r, E_WXR + 1], env[r, E_WXR + 2]
    bnx, bny, bnz = env[r, E_B], env[r, E_B + 1], env[r, E_B + 2]
    snx, sny, snz = env[r, E_SUN], env[r, E_SUN + 1], env[r, E_SUN + 2]
    lit = env[r, E_ECL] < 0.5
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
    f_gg, f_co, f_pa, f_mag, f_srp, f_com = (flags[0], flags[1], flags[2], flags[3], flags[4], flags[5])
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
    if f_gg:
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
    if f_co:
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
        for i in range(n):
            c00, c01, c02 = ws[W_C + 0, i], ws[W_C + 1, i], ws[W_C + 2, i]
            c10, c11, c12 = ws[W_C + 3, i], ws[W_C + 4, i], ws[W_C + 5, i]
            c20, c21, c22 = ws[W_C + 6, i], ws[W_C + 7, i], ws[W_C + 8, i]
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
        if f_com:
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
        for i in range(n):
            on = pv[P_AERO, i] > 0.0 and pv[P_AERO, i] <= 1.5
            ws[W_TX, i] += ws[W_AX, i] if on else 0.0
            ws[W_TY, i] += ws[W_AY, i] if on else 0.0
            ws[W_TZ, i] += ws[W_AZ, i] if on else 0.0
    if f_pa:
        # panel model (seed Eq. 3): scalar per lane, not the vectorized path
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
    if f_mag:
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
    if f_srp and lit:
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
    # gyrostat with the wheel (dynamics.deriv_into, dynamics._wheel_rate), in three loops: few stores per
    # loop keep LLVM's runtime alias checks within its limits (a loop with more is left scalar)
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
    for i in range(n):
        rrx, rry, rrz = ws[W_TX, i], ws[W_TY, i], ws[W_TZ, i]
        o1 = mt[12, i] * rrx + mt[13, i] * rry + mt[14, i] * rrz
        out[4, i] = mt[9, i] * rrx + mt[10, i] * rry + mt[11, i] * rrz
        out[5, i] = o1
        out[6, i] = mt[15, i] * rrx + mt[16, i] * rry + mt[17, i] * rrz
        out[7, i] = -pv[P_JW, i] * o1 if pv[P_STUCK, i] > 0.5 else ws[W_HD, i]
    for i in range(n):
        q0, q1, q2, q3 = y[0, i], y[1, i], y[2, i], y[3, i]
        wx, wy, wz = y[4, i], y[5, i], y[6, i]
        out[0, i] = 0.5 * (q3 * wx + q1 * wz - q2 * wy)
        out[1, i] = 0.5 * (q3 * wy + q2 * wx - q0 * wz)
        out[2, i] = 0.5 * (q3 * wz + q0 * wy - q1 * wx)
        out[3, i] = -0.5 * (q0 * wx + q1 * wy + q2 * wz)
        out[8, i] = 0.0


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


@njit(cache=True, inline="always", error_model="numpy")
def _quantize(v, step):
    return v if step <= 0.0 else step * math.floor(v / step + 0.5)


@njit(cache=True, error_model="numpy")
def _sense_logic(n, b0, k, x, env, r, nz, jn, sp, fp, fh, fglob, hold, act, ws, any_spike):
    """Sensors (sensors._measure_core), ephemeris and flight logic (flight_logic.fsw_step_member) of step k
    for the block's lanes: hold (NM, n), act (NA, n) and the fsw state fh (NFH, n) / ring in fglob updated."""
    o = orbit_frame_elems(env[r])
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
    # on-board ephemeris (plant.ephemeris_from_row): the same for every member
    erx, ery, erz = env[r, E_R], env[r, E_R + 1], env[r, E_R + 2]
    evx, evy, evz = env[r, E_V], env[r, E_V + 1], env[r, E_V + 2]
    hx, hy, hz = ery * evz - erz * evy, erz * evx - erx * evz, erx * evy - ery * evx
    u = env[r, 18]
    w0 = math.sqrt(hx * hx + hy * hy + hz * hz) / (erx * erx + ery * ery + erz * erz)
    bx_, by_, bz_ = env[r, E_B], env[r, E_B + 1], env[r, E_B + 2]
    bo0 = o00 * bx_ + o01 * by_ + o02 * bz_
    bo1 = o10 * bx_ + o11 * by_ + o12 * bz_
    bo2 = o20 * bx_ + o21 * by_ + o22 * bz_
    du_node = min(abs(_wrap(u)), abs(_wrap(u - math.pi)))
    du_pole = min(abs(_wrap(u - 0.5 * math.pi)), abs(_wrap(u + 0.5 * math.pi)))
    cu, su = math.cos(u), math.sin(u)
    sin_u = su
    # sample holds (integer modulo: not a vector operation, its own loop)
    for i in range(n):
        ws[W_IRDO, i] = 1.0 if k % int(sp[S_IRHOLD, i]) == 0 else 0.0
        ws[W_GDO, i] = 1.0 if k % int(sp[S_GHOLD, i]) == 0 else 0.0
    if any_spike:
        for i in range(n):
            ws[W_SPIKE, i] = _spike_shape((k - sp[S_SPK0, i]) / sp[S_SPKN, i], sp[S_SPKSH, i]) \
                if sp[S_SPKN, i] > 0.0 else 0.0
    fk = float(k)
    for i in range(n):
        c00, c01, c02, c10, c11, c12, c20, c21, c22 = _dcm9(x[0, i], x[1, i], x[2, i], x[3, i])
        b12 = c10 * o20 + c11 * o21 + c12 * o22
        b02 = c00 * o20 + c01 * o21 + c02 * o22
        b22 = c20 * o20 + c21 * o21 + c22 * o22
        ws[W_PHI, i] = math.asin(min(1.0, max(-1.0, b12)))
        ws[W_THE, i] = math.atan2(-b02, b22)
    if any_spike:
        for i in range(n):
            spk = sp[S_SPKN, i] > 0.0
            f = ws[W_SPIKE, i]
            ws[W_PHI, i] = ws[W_PHI, i] + sp[S_SPKR, i] * f if spk else ws[W_PHI, i]
            ws[W_THE, i] = ws[W_THE, i] + sp[S_SPKP, i] * f if spk else ws[W_THE, i]
    for i in range(n):
        phi = ws[W_PHI, i]
        theta = ws[W_THE, i]
        irdo = ws[W_IRDO, i] > 0.5
        irq = sp[S_IRQ, i]
        m0 = _quantize(phi + sp[S_ROLLB, i] + sp[S_IRSIG, i] * nz[0, jn, b0 + i], irq)
        m1 = _quantize(theta + sp[S_PITCHB, i] + sp[S_IRSIG, i] * nz[1, jn, b0 + i], irq)
        m0 = m0 if irdo else hold[0, i]
        m1 = m1 if irdo else hold[1, i]
        g = x[5, i] + sp[S_GB, i] + sp[S_GSIG, i] * nz[2, jn, b0 + i]
        gdr = sp[S_GDR, i]
        g = g + gdr * (fk - sp[S_GK0, i]) if gdr != 0.0 else g
        m2 = g if ws[W_GDO, i] > 0.5 else hold[2, i]
        omr = x[7, i] / sp[S_JW, i] + x[5, i]
        m3 = _quantize(omr * RPM_PER_RAD_S, sp[S_TQ, i])
        bits = int(sp[S_DROP, i])
        m0 = math.nan if bits & 1 else m0
        m1 = math.nan if bits & 1 else m1
        m2 = math.nan if bits & 2 else m2
        m3 = math.nan if bits & 4 else m3
        hold[0, i] = m0
        hold[1, i] = m1
        hold[2, i] = m2
        hold[3, i] = m3
        # flight logic: invalid (NaN) measurements -> the last valid value is held
        ir_ok = m0 == m0 and m1 == m1
        roll = m0 if ir_ok else fh[H_LROLL, i]
        pitch = m1 if ir_ok else fh[H_LPITCH, i]
        fh[H_LROLL, i] = roll
        fh[H_LPITCH, i] = pitch
        gyro = m2 if m2 == m2 else fh[H_LGYRO, i]
        fh[H_LGYRO, i] = gyro
        tach = m3 if m3 == m3 else fh[H_LTACH, i]
        fh[H_LTACH, i] = tach
        ws[W_IROK, i] = 1.0 if ir_ok else 0.0
        ws[W_ROLL, i] = roll
        ws[W_PITCH, i] = pitch
        ws[W_GYRO, i] = gyro
        ws[W_TACH, i] = tach
    # ring buffer of IR roll samples (a gather/scatter per lane: scalar)
    for i in range(n):
        if ws[W_IROK, i] > 0.5:
            n_avg = int(fp[FP_NAVG, i])
            idx = int(fh[F_RIDX, i])
            if fh[F_RCOUNT, i] >= n_avg:
                fh[F_RSUM, i] -= fglob[F_RING + idx, b0 + i]
            else:
                fh[F_RCOUNT, i] += 1.0
            roll = ws[W_ROLL, i]
            fglob[F_RING + idx, b0 + i] = roll
            fh[F_RSUM, i] += roll
            fh[F_RIDX, i] = float((idx + 1) % n_avg)
    for i in range(n):
        ws[W_CR, i] = math.cos(ws[W_ROLL, i])
        ws[W_SR, i] = math.sin(ws[W_ROLL, i])
        ws[W_CP, i] = math.cos(ws[W_PITCH, i])
        ws[W_SP, i] = math.sin(ws[W_PITCH, i])
    for i in range(n):
        ir_ok = ws[W_IROK, i] > 0.5
        roll, pitch, gyro, tach = ws[W_ROLL, i], ws[W_PITCH, i], ws[W_GYRO, i], ws[W_TACH, i]
        rcount = fh[F_RCOUNT, i]
        roll_avg = fh[F_RSUM, i] / rcount if rcount > 0.0 else math.nan
        fh[F_RFILT, i] = roll_avg
        mode = fh[F_MODE, i]
        standby = mode == 2.0
        wn, zeta = fp[FP_WN, i], fp[FP_ZETA, i]
        cr, sr = ws[W_CR, i], ws[W_SR, i]
        rate = gyro + w0 * cr
        a0 = fp[FP_IYY, i] * (-wn * wn * (pitch - fh[F_BIAS, i]) - 2.0 * zeta * wn * rate)
        cp, sp_ = ws[W_CP, i], ws[W_SP, i]
        t1 = cr * bo1 + sr * bo2
        t2 = -sr * bo1 + cr * bo2
        bx = cp * bo0 - sp_ * t2
        by = t1
        bz = sp_ * bo0 + cp * t2
        b2 = bx * bx + by * by + bz * bz
        dev = tach - fp[FP_NOM, i]
        band = fh[F_BAND, i]
        dump = fh[F_DUMP, i]
        if dump < 0.5:
            dump = 1.0 if abs(dev) > band else dump
        else:
            dump = 0.0 if abs(dev) < fp[FP_STOP, i] * band else dump
        coils = fh[F_COILS, i] > 0.5
        ty = fp[FP_GAIN, i] * dev / RPM_PER_RAD_S * fp[FP_JW, i]
        mx = -bz * ty / b2
        mz = bx * ty / b2
        s = 1.0
        lmx, lmz = fp[FP_MX, i], fp[FP_MZ, i]
        s = min(s, lmx / abs(mx)) if abs(mx) > lmx else s
        s = min(s, lmz / abs(mz)) if abs(mz) > lmz else s
        dumping = dump > 0.5 and coils and b2 > 0.0
        a1 = mx * s if dumping else 0.0
        a3 = mz * s if dumping else 0.0
        fx_ = (1.0 if a1 != 0.0 else 0.0) if dumping else 0.0
        fz_ = (1.0 if a3 != 0.0 else 0.0) if dumping else 0.0
        # roll-yaw correction by the pitch coil
        ry = mode == 0.0 and coils
        n_avg = fp[FP_NAVG, i]
        full = not (fh[F_RCOUNT, i] < int(n_avg) or not ir_ok)
        k1 = full and du_node < fp[FP_EQWIN, i]
        k2 = full and not k1 and du_pole < fp[FP_POLEWIN, i]
        err = roll_avg / (fp[FP_SINI, i] * cu) if k1 else (-roll_avg / sin_u if k2 else 0.0)
        kind = 1.0 if k1 else (2.0 if k2 else 0.0)
        auth_a = bx * cu - bz * su
        auth_d = -bx * su - bz * cu
        auth = auth_a if k1 else auth_d
        other = auth_d if k1 else auth_a
        fire = ry and (k1 or k2) and abs(err) > fh[F_BOUND, i] and auth != 0.0 and \
            abs(auth) >= fp[FP_AUTH, i] * abs(other)
        sgn = 1.0 if err * auth > 0.0 else -1.0
        a2 = -sgn * fp[FP_MY, i] if fire else 0.0
        on = not standby
        act[0, i] = a0 if on else 0.0
        act[1, i] = a1 if on else 0.0
        act[2, i] = a2 if on else 0.0
        act[3, i] = a3 if on else 0.0
        act[4, i] = fh[F_BOOM, i]
        fh[F_DUMP, i] = dump if on else 0.0
        fh[F_FIREX, i] = fx_ if on else 0.0
        fh[F_FIREY, i] = (1.0 if fire else 0.0) if on else 0.0
        fh[F_FIREZ, i] = fz_ if on else 0.0
        fh[F_RYKIND, i] = kind if (on and ry) else 0.0
        fh[F_RYERR, i] = err if (on and ry) else 0.0


@njit(cache=True, error_model="numpy")
def _rk4_block(n, x, env, r0, act, pv, mt, geom, dt, substeps, ws, yt, s, kk, flags, uni):
    """rk4_into for the block's lanes (dynamics.rk4_into, the same operations in the same order)."""
    for i in range(n):
        for c in range(3):
            mx = pv[P_MMAX + c, i]
            ws[W_MB + c, i] = min(mx, max(-mx, act[1 + c, i])) * (1.0 + pv[P_GERR, i]) + pv[P_MRES + c, i]
        ws[W_MOTOR, i] = act[0, i]
        ws[W_L0, i] = x[8, i]
        ws[W_LCMD, i] = act[4, i]
        ws[W_RATE, i] = pv[P_BOOMRATE, i]
    h = dt / substeps
    f_co = flags[1]
    for j in range(substeps):
        ta = j * h
        tb = (j + 0.5) * h
        tc = (j + 1.0) * h
        for i in range(n):
            l0, lc, rt = ws[W_L0, i], ws[W_LCMD, i], ws[W_RATE, i]
            d = lc - l0
            sa = rt * ta
            x[8, i] = l0 + min(sa, max(-sa, d))
            sb = rt * tb
            ws[W_LM, i] = l0 + min(sb, max(-sb, d))
            sc = rt * tc
            ws[W_LE, i] = l0 + min(sc, max(-sc, d))
        ra = r0 + 2 * j
        o = orbit_frame_elems(env[ra])
        th, ps = _wind_block(n, env, ra, o, pv, ws, uni) if f_co else (0.0, 0.0)
        _deriv_block(n, x, env, ra, o, uni, th, ps, pv, mt, geom, ws, flags, kk)
        for f in range(NX):
            for i in range(n):
                s[f, i] = kk[f, i]
                yt[f, i] = x[f, i] + 0.5 * h * kk[f, i]
        for i in range(n):
            yt[8, i] = ws[W_LM, i]
        o = orbit_frame_elems(env[ra + 1])
        th, ps = _wind_block(n, env, ra + 1, o, pv, ws, uni) if f_co else (0.0, 0.0)
        _deriv_block(n, yt, env, ra + 1, o, uni, th, ps, pv, mt, geom, ws, flags, kk)
        for f in range(NX):
            for i in range(n):
                s[f, i] = s[f, i] + 2.0 * kk[f, i]
                yt[f, i] = x[f, i] + 0.5 * h * kk[f, i]
        for i in range(n):
            yt[8, i] = ws[W_LM, i]
        _deriv_block(n, yt, env, ra + 1, o, uni, th, ps, pv, mt, geom, ws, flags, kk)
        for f in range(NX):
            for i in range(n):
                s[f, i] = s[f, i] + 2.0 * kk[f, i]
                yt[f, i] = x[f, i] + h * kk[f, i]
        for i in range(n):
            yt[8, i] = ws[W_LE, i]
        o = orbit_frame_elems(env[ra + 2])
        th, ps = _wind_block(n, env, ra + 2, o, pv, ws, uni) if f_co else (0.0, 0.0)
        _deriv_block(n, yt, env, ra + 2, o, uni, th, ps, pv, mt, geom, ws, flags, kk)
        h6 = h / 6.0
        for f in range(NX):
            for i in range(n):
                x[f, i] = x[f, i] + h6 * (s[f, i] + kk[f, i])
        for i in range(n):
            qn = math.sqrt(x[0, i] * x[0, i] + x[1, i] * x[1, i] + x[2, i] * x[2, i] + x[3, i] * x[3, i])
            x[0, i] = x[0, i] / qn
            x[1, i] = x[1, i] / qn
            x[2, i] = x[2, i] / qn
            x[3, i] = x[3, i] / qn
            x[8, i] = ws[W_LE, i]


@njit(parallel=True, cache=True, error_model="numpy")
def run_segment_soa(envc, j0, j1, k_base, X, PV, MT, geom, SP, NZ, n0, HOLD, FST, FP, dt, substeps, rec_every,
                    rec_x, rec_meas, rec_act, rec_flags, ACC, lanes):
    """Steps j0 <= j < j1 of the current environment chunk (global step k = k_base + j) for every member, in
    blocks of ``lanes`` members (batch._run_segment's contract, member axis last; NZ[c, k - n0, b])."""
    nb = X.shape[1]
    nblk = (nb + lanes - 1) // lanes
    r2 = 2 * substeps
    n_rec = rec_x.shape[1]
    for blk in prange(nblk):
        b0 = blk * lanes
        n = min(lanes, nb - b0)
        x = np.empty((NX, n))
        pv = np.empty((PV.shape[0], n))
        mt = np.empty((27, n))
        sp = np.empty((SP.shape[0], n))
        fp = np.empty((FP.shape[0], n))
        hold = np.empty((4, n))
        fh = np.empty((NFH, n))
        acc = np.empty((ACC.shape[0], n))
        for i in range(n):
            b = b0 + i
            for f in range(NX):
                x[f, i] = X[f, b]
            for f in range(PV.shape[0]):
                pv[f, i] = PV[f, b]
            for f in range(27):
                mt[f, i] = MT[f, b]
            for f in range(SP.shape[0]):
                sp[f, i] = SP[f, b]
            for f in range(FP.shape[0]):
                fp[f, i] = FP[f, b]
            for f in range(4):
                hold[f, i] = HOLD[f, b]
            for f in range(_HEAD):
                fh[f, i] = FST[f, b]
            for f in range(4):
                fh[_HEAD + f, i] = FST[F_LROLL + f, b]
            for f in range(ACC.shape[0]):
                acc[f, i] = ACC[f, b]
        # which effects any lane of the block needs (branches skipped for the whole block when none does)
        flags = np.zeros(7, dtype=np.bool_)
        uni = True
        any_spike = False
        for i in range(n):
            if pv[P_GG, i] > 0.0:
                flags[0] = True
            if pv[P_AERO, i] > 0.0 and pv[P_AERO, i] <= 1.5:
                flags[1] = True
            if pv[P_AERO, i] > 1.5:
                flags[2] = True
            if pv[P_MAG, i] > 0.0:
                flags[3] = True
            if pv[P_SRP, i] != 0.0:
                flags[4] = True
            if pv[P_CDA, i] > 0.0 and (pv[P_DCOM, i] != 0.0 or pv[P_DCOM + 1, i] != 0.0
                                       or pv[P_DCOM + 2, i] != 0.0):
                flags[5] = True
            if pv[P_STUCK, i] > 0.5:
                flags[6] = True
            if pv[P_SUPER, i] != pv[P_SUPER, 0]:
                uni = False
            if sp[S_SPKN, i] > 0.0:
                any_spike = True
        ws = np.zeros((NW, n))
        yt = np.empty((NX, n))
        s = np.empty((NX, n))
        kk = np.empty((NX, n))
        act = np.zeros((NA, n))
        for j in range(j0, j1):
            k = k_base + j
            r = r2 * j
            for i in range(n):
                ws[W_WASD, i] = fh[F_DUMP, i]
            _sense_logic(n, b0, k, x, envc, r, NZ, k - n0, sp, fp, fh, FST, hold, act, ws, any_spike)
            if k % rec_every == 0:
                ii = k // rec_every
                if ii < n_rec:
                    for i in range(n):
                        b = b0 + i
                        for f in range(4):
                            rec_meas[b, ii, f] = hold[f, i]
                        for f in range(NA):
                            rec_act[b, ii, f] = act[f, i]
                        rec_flags[b, ii, 0] = fh[F_DUMP, i]
                        rec_flags[b, ii, 1] = fh[F_FIREX, i]
                        rec_flags[b, ii, 2] = fh[F_FIREY, i]
                        rec_flags[b, ii, 3] = fh[F_FIREZ, i]
                        rec_flags[b, ii, 4] = fh[F_BIAS, i]
            for i in range(n):
                dmp = fh[F_DUMP, i]
                acc[A_STEPS, i] += 1.0
                acc[A_DUMP_STEPS, i] += 1.0 if dmp > 0.5 else 0.0
                acc[A_DUMP_STARTS, i] += 1.0 if dmp > 0.5 and ws[W_WASD, i] < 0.5 else 0.0
                acc[A_CX, i] += fh[F_FIREX, i]
                acc[A_CY, i] += fh[F_FIREY, i]
                acc[A_CZ, i] += fh[F_FIREZ, i]
                rpm = hold[3, i]
                acc[A_RPM_MIN, i] = rpm if rpm < acc[A_RPM_MIN, i] else acc[A_RPM_MIN, i]
                acc[A_RPM_MAX, i] = rpm if rpm > acc[A_RPM_MAX, i] else acc[A_RPM_MAX, i]
            _rk4_block(n, x, envc, r, act, pv, mt, geom, dt, substeps, ws, yt, s, kk, flags, uni)
            if (k + 1) % rec_every == 0:
                i2 = (k + 1) // rec_every
                if i2 < n_rec:
                    for i in range(n):
                        for f in range(NX):
                            rec_x[b0 + i, i2, f] = x[f, i]
        for i in range(n):
            b = b0 + i
            for f in range(NX):
                X[f, b] = x[f, i]
            for f in range(4):
                HOLD[f, b] = hold[f, i]
            for f in range(_HEAD):
                FST[f, b] = fh[f, i]
            for f in range(4):
                FST[F_LROLL + f, b] = fh[_HEAD + f, i]
            for f in range(ACC.shape[0]):
                ACC[f, b] = acc[f, i]


def lanes_for(n_members: int, threads: int) -> int:
    """Block size: at most LANES, at least 4 (one AVX2 register of doubles), about one block per thread for
    small batches."""
    per_thread = -(-n_members // max(1, threads))
    return int(min(LANES, max(4, -(-per_thread // 4) * 4)))


def step_segment(envc: np.ndarray, j0: int, j1: int, k_base: int, x: np.ndarray, pv: np.ndarray,
                 mats: np.ndarray, geom: Any, sp: np.ndarray, noise_t: np.ndarray, n0: int, hold: np.ndarray,
                 fst: np.ndarray, fp: np.ndarray, dt: float, substeps: int, rec_every: int, rec_x: np.ndarray,
                 rec_meas: np.ndarray, rec_act: np.ndarray, rec_flags: np.ndarray, acc: np.ndarray,
                 lanes: int) -> None:
    """``batch._run_segment`` on the member-major arrays of ``simulate`` (x (B, NX), ...), through the
    structure-of-arrays kernel: the arrays are transposed to member-last for the segment and back after it.
    ``noise_t``: the noise block as (3, steps, B)."""
    n = x.shape[0]
    X = np.ascontiguousarray(x.T)
    PV = np.ascontiguousarray(pv.T)
    MT = np.ascontiguousarray(mats.reshape(n, 27).T)
    SP = np.ascontiguousarray(sp.T)
    FP = np.ascontiguousarray(fp.T)
    HOLD = np.ascontiguousarray(hold.T)
    FST = np.ascontiguousarray(fst.T)
    ACC = np.ascontiguousarray(acc.T)
    run_segment_soa(envc, j0, j1, k_base, X, PV, MT, geom, SP, noise_t, n0, HOLD, FST, FP, float(dt),
                    int(substeps), int(rec_every), rec_x, rec_meas, rec_act, rec_flags, ACC, int(lanes))
    x[:] = X.T
    hold[:] = HOLD.T
    fst[:] = FST.T
    acc[:] = ACC.T


# floating-point operations per member and control step (dynamics_substeps = 1; gravity gradient, coefficient
# aero and magnetic torques on, the default configuration), counted by hand from this module's source after
# common-subexpression elimination (each +, -, *, /, sqrt one operation; compares, selects, min/max and sign
# flips not counted; the libm calls counted apart, in TRANSCENDENTALS_PER_MEMBER_STEP); docs/SIMULATOR.md has
# the table. Per derivative evaluation: dcm_BN 31, gravity gradient 55, coefficient aero (body angles 25, torque
# 59) 84, magnetic 27, gyrostat and wheel 73 -> 270; RK4 (4 evaluations 1080, stage updates and sums 117,
# boom ramp 7, delivered dipole 9, quaternion norm 12) 1225; sensors 70; flight logic 55.
FLOPS_PER_EVALUATION = 270
FLOPS_PER_MEMBER_STEP = 1225 + 70 + 55
TRANSCENDENTALS_PER_MEMBER_STEP = 4 * 3 + 2 + 4      # body angles per evaluation, IR angles, fsw cos/sin


def _signatures() -> dict[str, tuple]:
    from numba import types as t

    a2 = t.float64[:, ::1]
    i8, f8, b1 = t.int64, t.float64, t.boolean
    geom = t.Tuple((t.float64[::1], t.int64[::1]))
    return {
        "_deriv_block": (i8, a2, a2, i8, t.UniTuple(f8, 9), b1, f8, f8, a2, a2, geom, a2, t.boolean[::1], a2),
        "_sense_logic": (i8, i8, i8, a2, a2, i8, t.float64[:, :, ::1], i8, a2, a2, a2, a2, a2, a2, a2, b1),
        "_rk4_block": (i8, a2, a2, i8, a2, a2, a2, geom, f8, i8, a2, a2, a2, a2, t.boolean[::1], b1),
    }


def vector_width_report() -> dict[str, Any]:
    """The vector width the compiler actually used in the kernel's stage functions, read from their machine code.

    The cached kernel's code cannot be inspected, so each stage function is compiled once more (same source,
    same options, no cache) and its assembly and LLVM IR are read: packed double arithmetic on ymm registers
    (vaddpd/vsubpd/vmulpd/vdivpd/vsqrtpd/vfmadd*pd with %ymm) = 4 doubles per instruction, scalar *sd forms = 1;
    ``<4 x double>`` counts the 4-wide vector values in the IR. Scalar forms remain for the loop remainders, the
    libm calls and the loops that stay scalar (the ring buffer, the libm loops)."""
    from numba import njit as _njit

    out: dict[str, Any] = {}
    packed_re = re.compile(r"\bv(?:add|sub|mul|div|sqrt|fn?m(?:add|sub)\d*)pd\b[^\n]*%ymm")
    scalar_re = re.compile(r"\bv(?:add|sub|mul|div|sqrt|fn?m(?:add|sub)\d*)sd\b")
    fma_re = re.compile(r"\bvfn?m(?:add|sub)\d*[ps]d\b")
    tot_p = tot_s = 0
    for name, sig in _signatures().items():
        fn = globals()[name]
        g = _njit(fn.py_func, error_model="numpy")
        g.compile(sig)
        asm = g.inspect_asm(sig)
        ll = g.inspect_llvm(sig)
        p, s_ = len(packed_re.findall(asm)), len(scalar_re.findall(asm))
        tot_p += p
        tot_s += s_
        out[name] = {"packed_ymm_double_arith": p, "scalar_double_arith": s_, "fma": len(fma_re.findall(asm)),
                     "llvm_4_x_double": ll.count("<4 x double>"), "llvm_8_x_double": ll.count("<8 x double>")}
    width = 4 if tot_p > 0 else 1
    # per static instruction: share of the double arithmetic done 4-wide, and the mean lanes per instruction
    out["vector_width_doubles"] = width
    out["packed_share_of_static_double_arith"] = tot_p / max(tot_p + tot_s, 1)
    return out
