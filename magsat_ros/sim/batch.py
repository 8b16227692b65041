"""Headless batched closed-loop simulator: plant + sensors + flight logic in one fused numba kernel.

``simulate(params, days, seeds=[...], member_overrides={key: array(B)}, record_every=N, commands=[...])``

The per-step loop (environment rows from the shared table, torques, RK4, sensors with pre-drawn noise,
flight logic) runs in ``_run_segment``, a numba kernel parallel over members (``prange``); each member's
arithmetic is ``plant.member_step``, the very function ``Plant`` + ``FlightLogic`` use, so a batch member is
bit-identical to a single Python-stepped plant with the same seed and commands.

Why numba: the loop is a long sequential recurrence per member with tiny 3-vectors, which numpy cannot
vectorize along time and pure Python runs at ~1e4 steps/s; numba compiles the same Python source to
machine code (no separate C/C++ build on a fresh machine, wheels on PyPI), keeps the core pure Python for
readers, parallelizes over members with ``prange`` and caches compiled code on disk.

The environment table is built once per run in chunks (plant.CHUNK_STEPS control steps each, shared by all
members; per-member density / superrotation scales are applied inside the loop), the noise per chunk per
member from each member's own generator.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
from numba import njit, prange

from ..core.dynamics import NA, NE, NKB, NWS, NX, mats_from_pv, panel_geometry, physics_vector
from ..core.errors import ParameterError
from ..core.faults import FaultSchedule, VectorFaults, filter_commands, parse_faults
from ..core.flight_logic import F_BIAS, F_DUMP, F_FIREX, F_FIREY, F_FIREZ, FlightLogic
from ..core.sensors import NM, NoiseStream, sensor_vector
from .memory import check_batch
from .plant import CHUNK_STEPS, SPECIAL_OVERRIDES, EnvironmentChunks, initial_state, member_step, run_length
from .results import SimResult, derive_records
from .thermal_boom import ThermalBoomBend

__all__ = ["simulate", "member_params_list", "KERNELS", "use_kernel"]

# which batch kernel ``simulate`` steps the members with: "soa" (structure of arrays, members in SIMD lanes,
# sim/soa.py), "scalar" (``_run_segment``: member after member through ``plant.member_step``) or "auto"
# (soa from SOA_MIN_MEMBERS members on); both give the same numbers (test/sim/test_soa.py)
KERNELS = ("auto", "soa", "scalar")
SOA_MIN_MEMBERS = 2
_kernel = {"name": "auto"}


class use_kernel:
    """``with use_kernel("scalar"): simulate(...)`` runs the enclosed simulations with that batch kernel."""

    def __init__(self, name: str) -> None:
        if name not in KERNELS:
            raise ParameterError(f"kernel: {name!r} is not one of {', '.join(KERNELS)}")
        self.name = name
        self._prev = None

    def __enter__(self) -> "use_kernel":
        self._prev = _kernel["name"]
        _kernel["name"] = self.name
        return self

    def __exit__(self, *exc: Any) -> None:
        _kernel["name"] = self._prev


def _kernel_for(n: int) -> str:
    name = _kernel["name"]
    if name == "auto":
        return "soa" if n >= SOA_MIN_MEMBERS else "scalar"
    return name

# in-kernel accumulators per member
A_STEPS, A_DUMP_STARTS, A_DUMP_STEPS, A_CX, A_CY, A_CZ, A_RPM_MIN, A_RPM_MAX = range(8)
NACC = 8
# recorded flags
NOISE_BLOCK = 4096   # control steps of noise drawn at a time per member (memory: B x 4096 x 3 floats)
NFLAGS = 5   # dump_active, coil_x, coil_y, coil_z firing, commanded pitch bias (rad)


@njit(parallel=True, cache=True)
def _run_segment(envc, j0, j1, k_base, x, pv, mats, geom, sp, noise, n0, hold, fst, fp, dt, substeps, rec_every,
                 rec_x, rec_meas, rec_act, rec_flags, acc):
    """Steps j0 <= j < j1 of the current environment chunk (global step k = k_base + j) for every member;
    ``noise[b, k - n0]`` is member b's noise row of step k."""
    nb = x.shape[0]
    r2 = 2 * substeps
    for b in prange(nb):
        eph = np.zeros(5)
        act = np.zeros(NA)
        ws = np.zeros(NWS)
        kb = np.zeros((NKB, NX))
        xb = x[b]
        pvb = pv[b]
        matsb = mats[b]
        spb = sp[b]
        holdb = hold[b]
        fstb = fst[b]
        fpb = fp[b]
        noiseb = noise[b]
        for j in range(j0, j1):
            k = k_base + j
            was_dump = fstb[F_DUMP]
            member_step(xb, envc[r2 * j: r2 * j + r2 + 1], pvb, matsb, geom, spb, noiseb[k - n0], k, holdb,
                        fstb, fpb, dt, substeps, eph, act, ws, kb)
            if k % rec_every == 0:
                i = k // rec_every
                if i < rec_x.shape[1]:
                    rec_meas[b, i] = hold[b]
                    rec_act[b, i] = act
                    rec_flags[b, i, 0] = fst[b, F_DUMP]
                    rec_flags[b, i, 1] = fst[b, F_FIREX]
                    rec_flags[b, i, 2] = fst[b, F_FIREY]
                    rec_flags[b, i, 3] = fst[b, F_FIREZ]
                    rec_flags[b, i, 4] = fst[b, F_BIAS]
            acc[b, A_STEPS] += 1.0
            if fst[b, F_DUMP] > 0.5:
                acc[b, A_DUMP_STEPS] += 1.0
                if was_dump < 0.5:
                    acc[b, A_DUMP_STARTS] += 1.0
            acc[b, A_CX] += fst[b, F_FIREX]
            acc[b, A_CY] += fst[b, F_FIREY]
            acc[b, A_CZ] += fst[b, F_FIREZ]
            rpm = hold[b, 3]
            if rpm < acc[b, A_RPM_MIN]:
                acc[b, A_RPM_MIN] = rpm
            if rpm > acc[b, A_RPM_MAX]:
                acc[b, A_RPM_MAX] = rpm
            # the state after the step is recorded at the next multiple of rec_every (state at t_k)
            if (k + 1) % rec_every == 0:
                i2 = (k + 1) // rec_every
                if i2 < rec_x.shape[1]:
                    rec_x[b, i2] = xb


def member_params_list(params: Any, n: int, member_overrides: Mapping[str, Any] | None) -> tuple[list[Any], dict]:
    """Per-member Params from {key: array(n)} (config keys; an array-valued key as array(n, ...), one row per
    member), plus the special (non-config) overrides."""
    ov = dict(member_overrides or {})
    special = {k: np.broadcast_to(np.asarray(ov.pop(k), dtype=float), (n,)) for k in SPECIAL_OVERRIDES if k in ov}
    arrays = {}
    for key, val in ov.items():
        if key not in params:
            raise ParameterError(f"member_overrides: unknown parameter {key!r}")
        a = np.asarray(val)
        if a.ndim == 0:
            a = np.broadcast_to(a, (n,))
        if a.shape[0] != n:
            raise ParameterError(f"member_overrides[{key!r}]: expected {n} values (one per member), got {a.shape[0]}")
        arrays[key] = a
    plist = []
    for i in range(n):
        kw = {k: (a[i].item() if np.ndim(a[i]) == 0 else np.asarray(a[i]).tolist()) for k, a in arrays.items()}
        plist.append(params.replace(**kw) if kw else params)
    return plist, special


def simulate(params: Any, days: float, seeds: Sequence[int] = (0,), member_overrides: Mapping[str, Any] | None = None,
             record_every: int = 1, commands: Iterable[tuple[float, str, Any]] = (),
             progress: Callable[[float], None] | None = None, batch: int | None = None,
             faults: FaultSchedule | Sequence[Any] | None = None,
             initial_x: np.ndarray | None = None, environment: EnvironmentChunks | None = None,
             member_commands: Sequence[Iterable[tuple[float, str, Any]]] | None = None) -> SimResult:
    """Run the closed loop for ``days`` days at ``control_period_s``; see module docstring.

    ``seeds``: one per member (a single seed is broadcast to ``batch`` members or the overrides' length).
    ``commands``: ground commands (t_s, name, value), applied to every member through
    ``FlightLogic.apply_command`` before the first control step with t >= t_s; verdicts are in the result.
    ``record_every``: keep every N-th control step (state at t_k = k dt for k = 0, N, 2N, ...).
    ``faults``: a ``core.faults.FaultSchedule`` (or a list of entries as in the scenario YAML), applied to
    every member at the boundary steps (kernel segments split there; docs/FAULTS.md); the fault start/end
    events are in ``SimResult.meta["fault_events"]``, commands lost in the uplink in the verdicts.
    ``initial_x``: each member's state at t = 0, shape (B, NX) (q_BN, omega_BN_B, wheel momentum, boom length;
    core.dynamics layout); None (default) builds it from each member's Params (``plant.initial_state``).
    ``environment``: a ``plant.EnvironmentChunks`` to take the environment rows from (its cached chunks are reused
    across calls; chunks before the current one are dropped as usual); it must have been built from params equal
    to the first member's in every environment key (epoch, orbit, atmosphere, magnetic and Sun models). None
    (default) builds it from the first member's params.
    ``member_commands``: one command list per member (B lists of (t_s, name, value)), each applied to its member
    only (``FlightLogic.apply_command(..., member=b)``), after the shared ``commands`` due at the same step; their
    verdicts carry ``member``. Lets one batched call fly different command sequences side by side.
    """
    n, seeds_n, plist, special = _check_members(params, days, seeds, member_overrides, record_every, batch)
    p0 = plist[0]
    dt = float(p0["control_period_s"])
    substeps = int(p0["dynamics_substeps"])
    n_steps, reentry = run_length(p0, int(round(float(days) * 86400.0 / dt)))
    if n_steps == 0:
        raise ParameterError(f"days: the run ends before its first step; {reentry.line()}")
    n_rec = n_steps // record_every + 1
    run = _setup(plist, special, seeds_n, n_rec, initial_x, environment)
    x, fl = run.x, run.fl

    fsched = faults if isinstance(faults, FaultSchedule) else (parse_faults(list(faults)) if faults else None)
    vf = None
    lost: list[dict[str, Any]] = []
    if fsched:
        commands, lost = filter_commands(commands, fsched, dt)
        vf = VectorFaults(fsched, run.pv, run.sp, run.mats, dt)
    # truth-only thermal bend of the trim boom (sim/thermal_boom.py; off unless boom_thermal_bend_cp_shift_m != 0)
    bend = ThermalBoomBend(p0, run.pv, dt, n_steps) if ThermalBoomBend.enabled(p0) else None
    sched, lost = _schedule(commands, member_commands, fsched, lost, n, dt)
    verdicts: list[dict[str, Any]] = list(lost)
    timing = _step_all(run, vf, bend, sched, verdicts, n_steps, record_every, n_rec, dt, substeps, progress)
    pv, rec_x, rec_meas, rec_act, rec_flags = run.pv, run.rec_x, run.rec_meas, run.rec_act, run.rec_flags
    acc, rec_env = run.acc, run.rec_env

    t_rec = np.arange(n_rec) * record_every * dt
    keep = t_rec <= n_steps * dt + 1e-9
    # the last recorded sample needs its measurement/actuator entries only if a step was taken from it
    res = derive_records(
        params=p0, seeds=seeds_n, t_s=t_rec[keep], x=rec_x[:, keep], meas=rec_meas[:, keep],
        act=rec_act[:, keep], flags=rec_flags[:, keep], env_rows=rec_env[keep], acc=acc, pv=pv,
        verdicts=verdicts, final_x=x.copy(), fsw_state=fl.state.copy(), dt=dt, n_steps=n_steps,
        record_every=record_every)
    res.meta["timing"] = timing
    res.meta["kernel"] = _kernel_for(n)
    res.meta["reentry"] = None if reentry is None else {"t_s": reentry.t_s, "utc": f"{reentry.utc:%Y-%m-%dT%H:%M:%SZ}",
                                                        "altitude_km": reentry.altitude_km, "line": reentry.line()}
    res.meta["fault_events"] = [] if vf is None else list(vf.log)
    if lost:
        res.command_verdicts.sort(key=lambda v: v["t_s"])
    return res


def _schedule(commands: Iterable[tuple[float, str, Any]],
              member_commands: Sequence[Iterable[tuple[float, str, Any]]] | None, fsched: FaultSchedule | None,
              lost: list[dict[str, Any]], n: int, dt: float) -> tuple[list[tuple[int, int, str, Any, int | None]],
                                                                      list[dict[str, Any]]]:
    """Ground commands by step: (step, 0 = shared / 1 = one member's, name, value, member or None), the shared ones
    first at a step; plus the verdicts of the commands lost in the uplink (faults), the per-member ones named."""
    if member_commands is not None and len(member_commands) != n:
        raise ParameterError(f"member_commands: expected {n} command lists (one per member), got {len(member_commands)}")
    per_member: list[tuple[int, list[tuple[float, str, Any]]]] = []
    for b, mc in enumerate(member_commands or ()):
        mc_kept, mc_lost = filter_commands(mc, fsched, dt) if fsched else (list(mc), [])
        lost = lost + [{**v, "member": b} for v in mc_lost]
        per_member.append((b, mc_kept))
    sched: list[tuple[int, int, str, Any, int | None]] = sorted(
        [(max(0, int(math.ceil(t / dt - 1e-9))), 0, name, value, None) for t, name, value in commands]
        + [(max(0, int(math.ceil(t / dt - 1e-9))), 1, name, value, b)
           for b, mc in per_member for t, name, value in mc],
        key=lambda c: (c[0], c[1]))
    return sched, lost


def _check_members(params: Any, days: float, seeds: Sequence[int], member_overrides: Mapping[str, Any] | None,
                   record_every: int, batch: int | None) -> tuple[int, list[int], list[Any], dict[str, Any]]:
    """simulate's argument checks: (members, one seed per member, per-member Params, special overrides)."""
    if not (isinstance(days, (int, float)) and 0.0 < float(days) <= 400.0):
        raise ParameterError(f"days: {days!r} is out of range (0, 400]")
    if not (isinstance(record_every, (int, np.integer)) and record_every >= 1):
        raise ParameterError(f"record_every: expected an integer >= 1, got {record_every!r}")
    ov_len = [len(v) for v in (member_overrides or {}).values() if np.ndim(v) > 0]   # array keys: (B, ...)
    n = max([len(seeds)] + ov_len) if batch is None else batch
    n_rec_planned = int(round(float(days) * 86400.0 / float(params["control_period_s"]))) // int(record_every) + 1
    n = check_batch(n, n_rec_planned)
    if len(seeds) not in (1, n):
        raise ParameterError(f"seeds: expected 1 or {n} seeds, got {len(seeds)}")
    seeds_n = [int(s) for s in (list(seeds) * n if len(seeds) == 1 else seeds)]
    plist, special = member_params_list(params, n, member_overrides)
    p0 = plist[0]
    for key in ("control_period_s", "dynamics_substeps", "epoch_utc"):
        if any(p[key] != p0[key] for p in plist):
            raise ParameterError(f"member_overrides: {key} must be the same for every member")
    return n, seeds_n, plist, special


@dataclass
class _Run:
    """The arrays one simulate() call steps: member vectors, state, flight logic, noise, records."""

    pv: np.ndarray
    mats: np.ndarray
    sp: np.ndarray
    geom: Any
    env: EnvironmentChunks
    x: np.ndarray
    fl: FlightLogic
    hold: np.ndarray
    noise_streams: list[NoiseStream]
    rec_x: np.ndarray
    rec_meas: np.ndarray
    rec_act: np.ndarray
    rec_flags: np.ndarray
    acc: np.ndarray
    rec_env: np.ndarray


def _setup(plist: list[Any], special: dict[str, Any], seeds_n: list[int], n_rec: int,
           initial_x: np.ndarray | None, environment: EnvironmentChunks | None) -> _Run:
    """Member vectors, environment, initial state, flight logic, noise streams and empty records."""
    p0 = plist[0]
    n = len(plist)
    dt = float(p0["control_period_s"])
    substeps = int(p0["dynamics_substeps"])
    srp = special.get("srp_scale")
    pv = np.stack([physics_vector(p, None if srp is None else float(srp[i])) for i, p in enumerate(plist)])
    mats = np.stack([mats_from_pv(v) for v in pv])
    sp = np.stack([sensor_vector(p) for p in plist])
    geom = panel_geometry(p0)
    w0 = special.get("wheel_speed_initial_rpm")
    if environment is None:
        env = EnvironmentChunks(p0)
    else:
        env = environment
        if env.dt != dt or env.substeps != substeps or env.params["epoch_utc"] != p0["epoch_utc"]:
            raise ParameterError("environment: built for another control period, substep count or epoch than "
                                 "the run's")
    row0 = env.chunk(0)[0].copy()
    if initial_x is None:
        x = np.stack([initial_state(p, None if w0 is None else float(w0[i]), row0) for i, p in enumerate(plist)])
    else:
        x = np.array(initial_x, dtype=float, copy=True)
        if x.shape != (n, NX) or not np.all(np.isfinite(x)):
            raise ParameterError(f"initial_x: expected a finite ({n}, {NX}) state array, got shape {x.shape}")
    boom_cmd = special.get("boom_length_cmd_m")
    fl = FlightLogic(p0, batch=n, member_params=plist, boom_cmd_m=boom_cmd)
    hold = np.zeros((n, NM))
    noise_streams = [NoiseStream(s) for s in seeds_n]

    rec_x = np.full((n, n_rec, NX), np.nan)
    rec_x[:, 0] = x
    rec_meas = np.full((n, n_rec, NM), np.nan)
    rec_act = np.full((n, n_rec, NA), np.nan)
    rec_flags = np.zeros((n, n_rec, NFLAGS))
    acc = np.zeros((n, NACC))
    acc[:, A_RPM_MIN] = np.inf
    acc[:, A_RPM_MAX] = -np.inf
    rec_env = np.zeros((n_rec, NE))
    return _Run(pv, mats, sp, geom, env, x, fl, hold, noise_streams, rec_x, rec_meas, rec_act, rec_flags, acc,
                rec_env)


def _step_all(run: _Run, vf: VectorFaults | None, bend: ThermalBoomBend | None,
              sched: list[tuple[int, int, str, Any, int | None]],
              verdicts: list[dict[str, Any]], n_steps: int, record_every: int, n_rec: int, dt: float,
              substeps: int, progress: Callable[[float], None] | None) -> dict[str, float]:
    """Every control step, chunk by chunk: faults, boom bend and ground commands at their steps, the kernel in
    between; fills the records and ``verdicts``; returns the timing."""
    env, x, pv, mats, geom, sp, hold, fl = run.env, run.x, run.pv, run.mats, run.geom, run.sp, run.hold, run.fl
    noise_streams, rec_env = run.noise_streams, run.rec_env
    rec_x, rec_meas, rec_act, rec_flags, acc = run.rec_x, run.rec_meas, run.rec_act, run.rec_flags, run.acc
    ci = 0
    n_chunks = (n_steps + CHUNK_STEPS - 1) // CHUNK_STEPS
    r2 = 2 * substeps
    timing = {"environment_s": 0.0, "noise_s": 0.0, "kernel_s": 0.0}
    kernel = _kernel_for(x.shape[0])
    if kernel == "soa":
        from . import soa
        from numba import get_num_threads

        lanes = soa.lanes_for(x.shape[0], get_num_threads())
    t_start = time.perf_counter()
    for c in range(n_chunks):
        t0 = time.perf_counter()
        envc = env.chunk(c)
        env.drop_before(c)
        timing["environment_s"] += time.perf_counter() - t0
        k_base = c * CHUNK_STEPS
        j_end = min(CHUNK_STEPS, n_steps - k_base)
        ks = np.arange(k_base, k_base + j_end + 1)
        sel = ks[ks % record_every == 0]
        sel = sel[sel // record_every < n_rec]
        rec_env[sel // record_every] = envc[r2 * (sel - k_base)]
        for jb in range(0, j_end, NOISE_BLOCK):
            jb_end = min(j_end, jb + NOISE_BLOCK)
            t1 = time.perf_counter()
            noise = np.ascontiguousarray(np.stack([s.next_rows(jb_end - jb) for s in noise_streams]))
            if kernel == "soa":
                noise = np.ascontiguousarray(noise.transpose(2, 1, 0))
            timing["noise_s"] += time.perf_counter() - t1
            n0 = k_base + jb
            j = jb
            while j < jb_end:
                if vf is not None and vf.next_step <= k_base + j:
                    vf.apply(k_base + j, x, pv, sp, mats)
                    if bend is not None:
                        bend.apply(k_base + j, pv, force=True)     # faults reset pv to its nominal copy
                if bend is not None and bend.next_step <= k_base + j:
                    bend.apply(k_base + j, pv)
                while ci < len(sched) and sched[ci][0] <= k_base + j:
                    _, _, name, value, mb = sched[ci]
                    ok, reason = fl.apply_command(name, value, member=mb)
                    verdicts.append({"t_s": (k_base + j) * dt, "name": name, "value": value, "accepted": ok,
                                     "reason": reason, **({} if mb is None else {"member": mb})})
                    ci += 1
                j_stop = jb_end
                if ci < len(sched):
                    j_stop = min(jb_end, max(j + 1, sched[ci][0] - k_base))
                if vf is not None and vf.next_step < math.inf:
                    j_stop = min(j_stop, max(j + 1, int(vf.next_step) - k_base))
                if bend is not None and bend.next_step < math.inf:
                    j_stop = min(j_stop, max(j + 1, int(bend.next_step) - k_base))
                t3 = time.perf_counter()
                if kernel == "soa":
                    soa.step_segment(envc, j, j_stop, k_base, x, pv, mats, geom, sp, noise, n0, hold, fl.state,
                                     fl.fp, dt, substeps, record_every, rec_x, rec_meas, rec_act, rec_flags, acc,
                                     lanes)
                else:
                    _run_segment(envc, j, j_stop, k_base, x, pv, mats, geom, sp, noise, n0, hold, fl.state,
                                 fl.fp, dt, substeps, record_every, rec_x, rec_meas, rec_act, rec_flags, acc)
                timing["kernel_s"] += time.perf_counter() - t3
                j = j_stop
            if progress is not None:
                progress((k_base + jb_end) / n_steps)

    timing["loop_total_s"] = time.perf_counter() - t_start
    return timing
