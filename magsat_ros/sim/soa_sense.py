"""Structure-of-arrays kernel, sensor and flight-logic stage of a control step (sim/soa.py drives it).

``_sense_logic`` is sensors._measure_core, the on-board ephemeris and flight_logic.fsw_step_member for every
lane of a block, one loop over the lanes per stage; each loop is its own ``inline="always"`` function, which
numba inlines at IR level, so the compiled stage is the same sequence of whole loops LLVM vectorizes. The
expressions are the scalar path's, operation for operation and in the same order (sim/soa.py's docstring).
"""
from __future__ import annotations

import math

from numba import njit

from ..core.dynamics import E_B, E_R, E_V, RPM_PER_RAD_S, orbit_frame_elems
from ..core.flight_logic import (F_BAND, F_BIAS, F_BOOM, F_BOUND, F_COILS, F_DUMP, F_FIREX, F_FIREY, F_FIREZ,
                                 F_MODE, F_RCOUNT, F_RFILT, F_RIDX, F_RING, F_RSUM, F_RYERR, F_RYKIND, _wrap)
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
from .soa_deriv import (W_CP, W_CR, W_GDO, W_GYRO, W_IRDO, W_IROK, W_PHI, W_PITCH, W_ROLL, W_SP, W_SPIKE, W_SR,
                        W_TACH, W_THE, _dcm9)

__all__ = ["NFH"]

# fsw state entries held per lane in the block (the ring buffer of IR roll samples stays in the global array)
NFH = F_RING + 4
_HEAD = F_RING      # entries 0 .. F_RING-1 map to themselves; F_LROLL.. F_LTACH to F_RING .. F_RING+3
H_LROLL, H_LPITCH, H_LGYRO, H_LTACH = F_RING, F_RING + 1, F_RING + 2, F_RING + 3


@njit(cache=True, inline="always", error_model="numpy")
def _quantize(v, step):
    return v if step <= 0.0 else step * math.floor(v / step + 0.5)


@njit(cache=True, inline="always", error_model="numpy")
def _ephemeris(env, r, o):
    """On-board ephemeris (plant.ephemeris_from_row), the same for every member: the orbit rate, the field in
    the orbit frame, the distances to the nodes and the poles, cos and sin of the argument of latitude."""
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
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
    return w0, bo0, bo1, bo2, du_node, du_pole, cu, su


@njit(cache=True, inline="always", error_model="numpy")
def _hold_flags_loop(n, k, sp, ws):
    """Whether each lane samples its IR and gyro at step k (integer modulo: not a vector operation, its own loop)."""
    for i in range(n):
        ws[W_IRDO, i] = 1.0 if k % int(sp[S_IRHOLD, i]) == 0 else 0.0
        ws[W_GDO, i] = 1.0 if k % int(sp[S_GHOLD, i]) == 0 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _spike_profile_loop(n, k, sp, ws):
    """IR interference profile of each lane at step k into ws[W_SPIKE] (0.0 without the fault)."""
    for i in range(n):
        ws[W_SPIKE, i] = _spike_shape((k - sp[S_SPK0, i]) / sp[S_SPKN, i], sp[S_SPKSH, i]) \
            if sp[S_SPKN, i] > 0.0 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _ir_angles_loop(n, x, o, ws):
    """True roll and pitch of B vs O of each lane into ws[W_PHI], ws[W_THE] (libm calls: scalar loop)."""
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
    for i in range(n):
        c00, c01, c02, c10, c11, c12, c20, c21, c22 = _dcm9(x[0, i], x[1, i], x[2, i], x[3, i])
        b12 = c10 * o20 + c11 * o21 + c12 * o22
        b02 = c00 * o20 + c01 * o21 + c02 * o22
        b22 = c20 * o20 + c21 * o21 + c22 * o22
        ws[W_PHI, i] = math.asin(min(1.0, max(-1.0, b12)))
        ws[W_THE, i] = math.atan2(-b02, b22)


@njit(cache=True, inline="always", error_model="numpy")
def _spike_add_loop(n, sp, ws):
    """The interference profile added to the IR angles (unchanged for the lanes without the fault)."""
    for i in range(n):
        spk = sp[S_SPKN, i] > 0.0
        f = ws[W_SPIKE, i]
        ws[W_PHI, i] = ws[W_PHI, i] + sp[S_SPKR, i] * f if spk else ws[W_PHI, i]
        ws[W_THE, i] = ws[W_THE, i] + sp[S_SPKP, i] * f if spk else ws[W_THE, i]


@njit(cache=True, inline="always", error_model="numpy")
def _measure_loop(n, b0, k, x, nz, jn, sp, fh, hold, ws):
    """Measurements (sample holds, noise, bias, drift, quantization, dropouts) into hold, and the flight logic's
    inputs: invalid (NaN) measurements -> the last valid value is held (fh), the inputs in ws."""
    fk = float(k)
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


@njit(cache=True, inline="always", error_model="numpy")
def _ring_loop(n, b0, fp, fh, fglob, ws):
    """Ring buffer of IR roll samples and its running sum (a gather/scatter per lane: scalar)."""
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


@njit(cache=True, inline="always", error_model="numpy")
def _attitude_trig_loop(n, ws):
    """cos and sin of the held IR roll and pitch (libm calls: scalar loop)."""
    for i in range(n):
        ws[W_CR, i] = math.cos(ws[W_ROLL, i])
        ws[W_SR, i] = math.sin(ws[W_ROLL, i])
        ws[W_CP, i] = math.cos(ws[W_PITCH, i])
        ws[W_SP, i] = math.sin(ws[W_PITCH, i])


@njit(cache=True, inline="always", error_model="numpy")
def _control_loop(n, eph, fp, fh, act, ws):
    """Flight logic of each lane (flight_logic.fsw_step_member after its inputs): pitch loop, momentum dump with
    hysteresis and coil scaling, roll-yaw correction in the node and pole windows, modes; act and fh updated.
    ``eph``: the block's ephemeris (``_ephemeris``)."""
    w0, bo0, bo1, bo2, du_node, du_pole, cu, su = eph
    sin_u = su
    for i in range(n):
        ir_ok = ws[W_IROK, i] > 0.5
        pitch, gyro, tach = ws[W_PITCH, i], ws[W_GYRO, i], ws[W_TACH, i]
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
def _sense_logic(n, b0, k, x, env, r, nz, jn, sp, fp, fh, fglob, hold, act, ws, any_spike):
    """Sensors (sensors._measure_core), ephemeris and flight logic (flight_logic.fsw_step_member) of step k
    for the block's lanes: hold (NM, n), act (NA, n) and the fsw state fh (NFH, n) / ring in fglob updated."""
    o = orbit_frame_elems(env[r])
    eph = _ephemeris(env, r, o)
    _hold_flags_loop(n, k, sp, ws)
    if any_spike:
        _spike_profile_loop(n, k, sp, ws)
    _ir_angles_loop(n, x, o, ws)
    if any_spike:
        _spike_add_loop(n, sp, ws)
    _measure_loop(n, b0, k, x, nz, jn, sp, fh, hold, ws)
    _ring_loop(n, b0, fp, fh, fglob, ws)
    _attitude_trig_loop(n, ws)
    _control_loop(n, eph, fp, fh, act, ws)
