"""`magsat bench core`: closed-loop headless control steps per wall second (one day at a 1 s control period).

Measured, each after a warm-up run so numba's compile time (reported separately) is excluded:
- single scenario: one member, one day (``--quick``: 0.1 day), with the scalar kernel and the
  structure-of-arrays kernel (sim/soa.py);
- batch: 256 members (distinct seeds and Ixz), one day (``--quick``: 0.02 day), in member-steps per second,
  with both batch kernels in the same run (the ratio soa / scalar is the kernel's gain), per core (process CPU
  seconds) and as a fraction of the machine's peak double-precision rate (flops per member-step counted in
  sim/soa.py, peak = cores x 4 doubles x 2 FMA units x 2 flops x clock);
- the vector width the compiler used, read from the stage functions' assembly and LLVM IR;
- the first start: a fresh process that imports the plant and steps it once (a node's physics start, caches warm);
- Basilisk (when ``Basilisk`` from the ``bsk`` wheel imports): a comparable plant, spacecraft hub + gravity
  gradient effector, RK4 at 1 s, same duration, no flight software; the ratio ours / Basilisk is printed.
Wall time includes building the environment table; the figures without it are reported beside.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.params import load_params
from ..sim.batch import simulate, use_kernel

__all__ = ["bench_core", "basilisk_steps_per_s"]

PACKAGE = "magsat_ros"
TARGET_SINGLE = 49_000.0
TARGET_BATCH = 1_000_000.0
BATCH = 256


def basilisk_steps_per_s(params: Any, seconds: float) -> dict[str, Any] | None:
    """Basilisk spacecraft hub + gravity gradient, RK4 (its default) at 1 s; None if Basilisk is absent."""
    from ..sim import basilisk

    if not basilisk.available():
        return None
    from ..core.environment import build_environment
    from ..core.gravity_gradient import inertia_from_params

    env = build_environment(params, np.array([0.0]))
    dt_s = float(params["control_period_s"])
    n = float(np.linalg.norm(np.cross(env.r_N_m[0], env.v_N_m_s[0])) / np.dot(env.r_N_m[0], env.r_N_m[0]))
    scene = basilisk.gravity_gradient_scene(
        params["earth_mu_km3_s2"] * 1e9, params["earth_radius_km"] * 1e3, params["mass_kg"],
        inertia_from_params(params), env.r_N_m[0], env.v_N_m_s[0], (0.0, 0.0, 0.0), (0.0, -n, 0.0), dt_s)
    scene.initialize(seconds)
    t0 = time.perf_counter()
    scene.sim.ExecuteSimulation()
    wall = time.perf_counter() - t0
    return {"steps": int(round(seconds / dt_s)), "wall_s": wall, "steps_per_s": seconds / dt_s / wall,
            "plant": "Basilisk spacecraft hub + GravityGradientEffector, RK4, 1 s, no flight software"}


def _run(params: Any, days: float, seeds: list[int], overrides: dict[str, Any] | None,
         kernel: str = "auto") -> dict[str, Any]:
    t0 = time.perf_counter()
    c0 = time.process_time()
    with use_kernel(kernel):
        res = simulate(params, days, seeds=seeds, member_overrides=overrides, record_every=60)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    tm = res.meta["timing"]
    member_steps = res.n_steps * res.batch
    return {"members": res.batch, "steps": res.n_steps, "wall_s": wall, "environment_s": tm["environment_s"],
            "kernel_s": tm["kernel_s"], "member_steps_per_s": member_steps / wall,
            "member_steps_per_s_excluding_environment": member_steps / max(wall - tm["environment_s"], 1e-9),
            "member_steps_per_s_kernel_only": member_steps / max(tm["kernel_s"], 1e-9),
            "process_cpu_s": cpu, "member_steps_per_cpu_s": member_steps / max(cpu, 1e-9),
            "kernel": res.meta.get("kernel")}


def _clock_ghz() -> float | None:
    """The CPU clock (GHz) from /proc/cpuinfo (the largest 'cpu MHz'), None where it is not readable."""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            mhz = [float(line.split(":")[1]) for line in f if line.startswith("cpu MHz")]
        return max(mhz) / 1000.0 if mhz else None
    except (OSError, ValueError):
        return None


FIRST_STEP_CODE = ("import time, numpy as np; from magsat_ros.core.params import load_params; "
                   "from magsat_ros.sim.plant import Plant; pl = Plant(load_params()); pl.measure(); "
                   "pl.step(np.zeros(5)); print(time.time())")


def first_step_s(env: dict[str, str] | None = None, cwd: str | None = None) -> dict[str, Any]:
    """Wall seconds from starting a fresh Python process to the plant's first control step (caches as installed)."""
    t0 = time.time()
    r = subprocess.run([sys.executable, "-c", FIRST_STEP_CODE], capture_output=True, text=True, timeout=600,
                       env=env, cwd=cwd)
    if r.returncode != 0:
        return {"first_step_s": None, "error": r.stderr.strip().splitlines()[-1:]}
    return {"first_step_s": float(r.stdout.strip().splitlines()[-1]) - t0,
            "what": "fresh process: import, config, environment chunk, plant measure + one step (no ROS graph)"}


def colcon_build(repo: Path, work: Path, timeout_s: float = 900.0) -> subprocess.CompletedProcess[str] | None:
    """`colcon build` of the source tree ``repo`` into ``work``/install (logs and build space beside it), with
    this interpreter's bin directory first on PATH; None when colcon is not installed."""
    colcon = shutil.which("colcon", path=str(Path(sys.executable).parent)) or shutil.which("colcon")
    if colcon is None:
        return None
    env = dict(os.environ, PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    return subprocess.run([colcon, "--log-base", str(work / "log"), "build", "--base-paths", str(repo),
                           "--build-base", str(work / "build"), "--install-base", str(work / "install")],
                          cwd=work, env=env, capture_output=True, text=True, timeout=timeout_s)


def install_env(install: Path) -> dict[str, str]:
    """What sourcing a colcon install space gives a process for this one ament_python package."""
    prefix = install / PACKAGE
    site = next(prefix.glob("lib/python3*/site-packages"))
    return dict(os.environ, AMENT_PREFIX_PATH=str(prefix), PYTHONPATH=str(site),
                MAGSAT_CONFIG_DIR=str(prefix / "share" / PACKAGE / "config"))


def first_step_installed_s() -> dict[str, Any]:
    """The same first start from a colcon install space built for the purpose (the package as `ros2 run` runs it:
    the installed copy, its config, the kernel cache the build shipped)."""
    import tempfile

    repo = Path(__file__).resolve().parents[2]
    if not (repo / "setup.py").is_file():
        return {"first_step_s": None, "error": "needs the source tree (setup.py)"}
    with tempfile.TemporaryDirectory(prefix="magsat_first_start_") as tmp:
        t0 = time.perf_counter()
        b = colcon_build(repo, Path(tmp))
        build_s = time.perf_counter() - t0
        if b is None:
            return {"first_step_s": None, "error": "colcon is not installed"}
        if b.returncode != 0:
            return {"first_step_s": None, "error": (b.stderr or b.stdout).strip().splitlines()[-1:]}
        env = install_env(Path(tmp, "install"))
        shipped = sum(1 for _ in Path(env["PYTHONPATH"], PACKAGE).rglob("*.nbi"))
        out = first_step_s(env, cwd=tmp)
        out.update(colcon_build_s=build_s, kernel_cache_entries_shipped=shipped,
                   what="colcon build, then a fresh process from the install space to the plant's first step")
        return out


def _first_start_lines(start: dict[str, Any], installed: dict[str, Any]) -> list[str]:
    out = []
    if start.get("first_step_s") is not None:
        out.append(f"  first start (fresh process to the plant's first step): {start['first_step_s']:.1f} s "
                   f"(target <= 10 s)")
    if installed.get("first_step_s") is not None:
        out.append(f"  first start from a colcon install space: {installed['first_step_s']:.1f} s "
                   f"({installed['kernel_cache_entries_shipped']} kernel cache entries shipped by the build; "
                   f"target <= 10 s)")
    elif installed.get("error"):
        out.append(f"  first start from a colcon install space: not measured ({installed['error']})")
    return out


def bench_core(args: Any) -> tuple[dict[str, Any], str]:
    """The `magsat bench core` report (dict) and its text."""
    quick = bool(getattr(args, "quick", False))
    params = load_params()
    if params["control_period_s"] != 1.0:
        params = params.replace(control_period_s=1.0)
    days_single = 0.1 if quick else 1.0
    days_batch = 0.02 if quick else 1.0
    seeds = list(range(BATCH))
    overrides = {"inertia_Ixz_kg_m2": np.linspace(-2.0, 2.0, BATCH)}

    t0 = time.perf_counter()
    simulate(params, 64 / 86400.0, seeds=[0, 1], member_overrides={"inertia_Ixz_kg_m2": [0.0, 1.0]},
             record_every=60)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate(params, 64 / 86400.0, seeds=[0, 1], member_overrides={"inertia_Ixz_kg_m2": [0.0, 1.0]},
             record_every=60)
    warm = time.perf_counter() - t0
    compile_s = max(first - warm, 0.0)

    with use_kernel("soa"):
        simulate(params, 64 / 86400.0, seeds=[0, 1], record_every=60)      # warm the other kernel's cache
    with use_kernel("scalar"):
        simulate(params, 64 / 86400.0, seeds=[0, 1], record_every=60)
    single = _run(params, days_single, [0], None, "scalar")
    single_soa = _run(params, days_single, [0], None, "soa")
    batch = _run(params, days_batch, seeds, overrides, "soa")
    batch_scalar = _run(params, days_batch, seeds, overrides, "scalar")
    bsk = basilisk_steps_per_s(params, days_single * 86400.0)
    from ..sim import soa

    vec = soa.vector_width_report()
    start = first_step_s()
    start_installed = first_step_installed_s()
    report: dict[str, Any] = {
        "control_period_s": 1.0, "days_single": days_single, "days_batch": days_batch, "quick": quick,
        "numba_compile_s": compile_s, "threads": int(os.environ.get("NUMBA_NUM_THREADS", 0)) or _threads(),
        "cpu_count": os.cpu_count(), "load_average_1min": _load(),
        "single": single, "single_soa": single_soa, "batch": batch, "batch_scalar_kernel": batch_scalar,
        "single_steps_per_s": single["member_steps_per_s"],
        "batch_member_steps_per_s": batch["member_steps_per_s"],
        "target_single_steps_per_s": TARGET_SINGLE, "target_batch_member_steps_per_s": TARGET_BATCH,
        "single_meets_target": single["member_steps_per_s"] > TARGET_SINGLE,
        "batch_meets_target": batch["member_steps_per_s"] > TARGET_BATCH,
        "basilisk": bsk,
        "ratio_single_vs_basilisk": (single["member_steps_per_s"] / bsk["steps_per_s"]) if bsk else None,
        "compiler": "numba (LLVM JIT, on-disk cache): the per-member recurrence is sequential in time, so it "
                    "needs compiled loops, not numpy vectorization; numba compiles the readable Python source, "
                    "ships as wheels and runs members in parallel with prange",
    }
    lines = [
        f"magsat bench core ({'quick' if quick else 'full'}): closed loop, 1 s control period",
        f"  numba compile (excluded): {compile_s:.1f} s; threads {report['threads']} on {report['cpu_count']} CPUs, "
        f"load average {report['load_average_1min']:.1f} (other processes share these CPUs)",
        f"  single : {single['member_steps_per_s']:>12,.0f} steps/s        ({single['steps']} steps in "
        f"{single['wall_s']:.2f} s; without environment build {single['member_steps_per_s_excluding_environment']:,.0f})"
        f"  target > {TARGET_SINGLE:,.0f}: {'yes' if report['single_meets_target'] else 'NO'}",
        f"  batch  : {batch['member_steps_per_s']:>12,.0f} member-steps/s ({batch['members']} x {batch['steps']} in "
        f"{batch['wall_s']:.2f} s; kernel only {batch['member_steps_per_s_kernel_only']:,.0f})"
        f"  target > {TARGET_BATCH:,.0f}: {'yes' if report['batch_meets_target'] else 'NO'}",
    ]
    n_cpu = os.cpu_count() or 1
    cores = min(n_cpu, report["threads"])
    ghz = _clock_ghz()
    peak = None if ghz is None else n_cpu * 4 * 2 * 2 * ghz * 1e9
    flops = soa.FLOPS_PER_MEMBER_STEP
    ratio_kernel = batch["member_steps_per_s_kernel_only"] / max(batch_scalar["member_steps_per_s_kernel_only"], 1e-9)
    ratio_cpu = batch["member_steps_per_cpu_s"] / max(batch_scalar["member_steps_per_cpu_s"], 1e-9)
    report["soa"] = {
        "batch_kernel_only_soa_over_scalar": ratio_kernel,
        "batch_per_cpu_second_soa_over_scalar": ratio_cpu,
        "batch_wall_soa_over_scalar": batch["member_steps_per_s"] / max(batch_scalar["member_steps_per_s"], 1e-9),
        "single_kernel_only_soa_over_scalar": single_soa["member_steps_per_s_kernel_only"] / max(
            single["member_steps_per_s_kernel_only"], 1e-9),
        "target_batch_ratio": 4.0,
        "member_steps_per_s_per_core": {"soa": batch["member_steps_per_cpu_s"],
                                        "scalar": batch_scalar["member_steps_per_cpu_s"],
                                        "basilisk": bsk["steps_per_s"] if bsk else None},
        "flops_per_member_step": flops,
        "transcendental_calls_per_member_step": soa.TRANSCENDENTALS_PER_MEMBER_STEP,
        "flop_count_method": "counted by hand from the source of sim/soa.py, soa_deriv.py and soa_sense.py after "
                             "common-subexpression elimination "
                             "(+ - * / sqrt one each; compares, selects, min/max, sign flips and libm calls not "
                             "counted); default configuration, dynamics_substeps 1 (docs/SIMULATOR.md)",
        "clock_ghz": ghz, "peak_flops_per_s": peak,
        "peak_method": "cpu_count x 4 doubles per AVX2 register x 2 FMA units x 2 flops per FMA x clock",
        "fraction_of_peak": {k: (None if peak is None else v * flops / peak) for k, v in (
            ("soa", batch["member_steps_per_s_kernel_only"]), ("scalar", batch_scalar["member_steps_per_s_kernel_only"]))},
        "vector": vec,
        "first_start": start,
        "first_start_colcon_install": start_installed,
    }
    lines.append(f"  batch, scalar kernel: {batch_scalar['member_steps_per_s']:>12,.0f} member-steps/s (kernel only "
                 f"{batch_scalar['member_steps_per_s_kernel_only']:,.0f}); soa / scalar: kernel only "
                 f"{ratio_kernel:.2f}x, per CPU-second {ratio_cpu:.2f}x (target 4.0x)")
    lines.append(f"  single, soa kernel  : {single_soa['member_steps_per_s']:>12,.0f} steps/s (kernel only "
                 f"{single_soa['member_steps_per_s_kernel_only']:,.0f}; scalar kernel only "
                 f"{single['member_steps_per_s_kernel_only']:,.0f})")
    if peak:
        lines.append(f"  {flops} flops per member-step (hand count, sim/soa.py): soa "
                     f"{100 * report['soa']['fraction_of_peak']['soa']:.2f} %, scalar "
                     f"{100 * report['soa']['fraction_of_peak']['scalar']:.2f} % of the peak {peak / 1e9:.0f} GFLOP/s "
                     f"({n_cpu} cores at {ghz:.2f} GHz)")
    lines.append(f"  vector width used: {vec['vector_width_doubles']} doubles (packed share of the stage functions' "
                 f"static double arithmetic {100 * vec['packed_share_of_static_double_arith']:.0f} %)")
    lines += _first_start_lines(start, start_installed)
    report["batch_member_steps_per_s_projected_idle_machine"] = batch["member_steps_per_cpu_s"] * min(
        n_cpu, report["threads"])
    lines.append(f"  per CPU-second (this process): single {single['member_steps_per_cpu_s']:,.0f}, batch "
                 f"{batch['member_steps_per_cpu_s']:,.0f} member-steps; on {cores} idle CPUs "
                 f"the batch would run ~{report['batch_member_steps_per_s_projected_idle_machine']:,.0f}/s")
    if bsk:
        lines.append(f"  Basilisk hub + gravity gradient, RK4 1 s: {bsk['steps_per_s']:,.0f} steps/s; "
                     f"ratio single / Basilisk = {report['ratio_single_vs_basilisk']:.2f}")
    else:
        lines.append("  Basilisk (bsk) not importable: no side-by-side figure")
    return report, "\n".join(lines)


def _load() -> float:
    try:
        return float(os.getloadavg()[0])
    except OSError:  # pragma: no cover
        return float("nan")


def _threads() -> int:
    try:
        import numba

        return int(numba.get_num_threads())
    except Exception:  # pragma: no cover
        return 1
