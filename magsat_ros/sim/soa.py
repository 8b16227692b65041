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

Modules by stage: the derivative loops and the block's scratch layout are in sim/soa_deriv.py, the sensor and
flight-logic loops in sim/soa_sense.py; this module holds the RK4 integrator, the block driver and the entry
points. Each loop of a stage is an ``inline="always"`` function that numba inlines at IR level into its stage
function (``_deriv_block``, ``_sense_logic``), so the compiled stages are the same whole loops.
"""
from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from numba import njit, prange

from ..core.dynamics import (NA, NX, P_AERO, P_BOOMRATE, P_CDA, P_DCOM, P_GERR, P_GG, P_MAG, P_MMAX, P_MRES,
                             P_SRP, P_STUCK, P_SUPER, orbit_frame_elems)
from ..core.flight_logic import F_BIAS, F_DUMP, F_FIREX, F_FIREY, F_FIREZ, F_LROLL
from ..core.sensors import S_SPKN
from .soa_deriv import NW, W_L0, W_LCMD, W_LE, W_LM, W_MB, W_MOTOR, W_RATE, W_WASD, _deriv_block, _wind_block
from .soa_sense import _HEAD, NFH, _sense_logic

__all__ = ["run_segment_soa", "LANES", "NFH", "vector_width_report", "FLOPS_PER_MEMBER_STEP"]

LANES = 32          # members per block (a multiple of the 4 doubles of an AVX2 register)
# accumulator rows (batch.A_*)
A_STEPS, A_DUMP_STARTS, A_DUMP_STEPS, A_CX, A_CY, A_CZ, A_RPM_MIN, A_RPM_MAX = range(8)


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
# aero and magnetic torques on, the default configuration), counted by hand from the kernel's source (this
# module, soa_deriv, soa_sense) after common-subexpression elimination (each +, -, *, /, sqrt one operation;
# compares, selects, min/max and sign flips not counted; the libm calls counted apart, in
# TRANSCENDENTALS_PER_MEMBER_STEP); docs/SIMULATOR.md has the table. Per derivative evaluation: dcm_BN 31,
# gravity gradient 55, coefficient aero (body angles 25, torque 59) 84, magnetic 27, gyrostat and wheel 73 ->
# 270; RK4 (4 evaluations 1080, stage updates and sums 117, boom ramp 7, delivered dipole 9, quaternion norm
# 12) 1225; sensors 70; flight logic 55.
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
