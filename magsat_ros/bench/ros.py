"""``magsat bench ros``: lockstep control cycles per wall second for the full graph, recorder on and off.

Each run is a real ``launcher.launch`` of every node as its own process (plant, ir_scanner, gyro, fsw, and the
recorder into a temporary bag) on a private ROS domain; the figure is the plant's steps divided by the wall
time from its first step to its last (start-up, numba loading and the environment tables excluded; they
are reported apart as ``startup_s``). The headline figure is the median of ``repeats`` runs with the recorder
(run-to-run spread on a shared 2-core machine is ~10 %); one run each without the recorder, with the plant's
environment telemetry every step, and under the default scheduling policy (``lockstep_sched_batch`` off) put it
in context.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["bench_ros", "measure_lockstep"]


def measure_lockstep(days: float, record: bool, domain: int, ros_params: dict[str, Any] | None = None,
                     sched_batch: bool | None = None) -> dict[str, Any]:
    from ..ros.supervisor.supervisor import LaunchOptions, launch

    with tempfile.TemporaryDirectory(prefix="magsat_bench_ros_") as tmp:
        bag = str(Path(tmp) / "bench_bag") if record else None
        with open(os.devnull, "w") as devnull:
            res = launch(LaunchOptions(days=days, lockstep=True, record=bag, domain=domain, progress=False,
                                       stream=devnull, ros_params=dict(ros_params or {}), sched_batch=sched_batch))
    ps = res.stats.get("plant", {})
    rec = res.recorder or {}
    run_wall = float(ps.get("run_wall_s", 0.0)) or res.run_wall_s
    steps = res.steps
    # CPU per cycle of each node process after its start-up (load-independent view of the cost)
    cpu_ms = {}
    for name, st in res.stats.items():
        if st.get("cpu_s_at_first_step") is not None and steps > 0:
            cpu_ms[name] = 1e3 * (float(st["cpu_s"]) - float(st["cpu_s_at_first_step"])) / steps
    # wake-ups of each node's fast loop with a hot message ready, per cycle (1 = it slept once per step)
    wakes = {name: float(st["wake"]) / steps for name, st in res.stats.items() if st.get("wake") and steps > 0}
    if rec.get("cpu_s_at_first_message") is not None and steps > 0:
        cpu_ms["recorder"] = 1e3 * (float(rec["cpu_s"]) - float(rec["cpu_s_at_first_message"])) / steps

    return {"record": record, "ros_params": dict(ros_params or {}), "sched_batch": sched_batch,
            "exit_code": res.code, "message": res.message, "steps": steps,
            "run_wall_s": run_wall, "cycles_per_s": steps / run_wall if run_wall > 0 else 0.0,
            "startup_s": res.wall_s - run_wall, "messages_published": res.messages,
            "recorder_written": rec.get("written"), "recorder_lost": rec.get("lost"),
            "lockstep_retries": ps.get("lockstep_retries"), "cpu_ms_per_cycle": cpu_ms,
            "cpu_ms_per_cycle_total": sum(cpu_ms.values()), "wakeups_per_cycle": wakes}


def bench_ros(args: Any) -> tuple[dict[str, Any], str]:
    from ..core.params import load_params

    quick = getattr(args, "quick", False)
    days = 0.02 if quick else 0.05
    repeats = 1 if quick else 3
    domain = 30 + os.getpid() % 10
    params = load_params()
    n_tel = int(params["telemetry_every_n_steps"])
    batch = bool(params["lockstep_sched_batch"])
    rec_runs = [measure_lockstep(days, record=True, domain=domain) for _ in range(repeats)]
    no_rec = measure_lockstep(days, record=False, domain=domain)
    tel = measure_lockstep(days, record=True, domain=domain, ros_params={"telemetry_every_n_steps": 1})
    other = measure_lockstep(days, record=True, domain=domain, sched_batch=not batch)
    cps = [r["cycles_per_s"] for r in rec_runs]
    mid = sorted(rec_runs, key=lambda r: r["cycles_per_s"])[len(rec_runs) // 2]   # the median run
    med = mid["cycles_per_s"]
    report = {"metric": "lockstep control cycles per wall second, full graph (4 node processes + recorder), "
                        f"median of {repeats} run(s)",
              "cycles_per_s": med, "cycles_per_s_runs": cps, "target_cycles_per_s": 1000.0,
              "telemetry_every_n_steps": n_tel, "lockstep_sched_batch": batch,
              "cycles_per_s_without_recorder": no_rec["cycles_per_s"],
              "cycles_per_s_with_recorder_telemetry_every_step": tel["cycles_per_s"],
              f"cycles_per_s_with_recorder_sched_batch_{str(not batch).lower()}": other["cycles_per_s"],
              "cpu_ms_per_cycle": mid["cpu_ms_per_cycle"], "cpu_ms_per_cycle_total": mid["cpu_ms_per_cycle_total"],
              "wakeups_per_cycle": mid["wakeups_per_cycle"], "recorder_lost": [r["recorder_lost"] for r in rec_runs],
              "days": days, "runs": rec_runs + [no_rec, tel, other],
              "cpu_count": os.cpu_count(), "load_avg_1min": os.getloadavg()[0]}
    text = (f"lockstep graph: {med:,.0f} cycles/s with the recorder (median of "
            + ", ".join(f"{c:,.0f}" for c in cps) + f"; {no_rec['cycles_per_s']:,.0f} without it; "
            f"{tel['cycles_per_s']:,.0f} with the plant's environment telemetry every step instead of every "
            f"{n_tel}th; {other['cycles_per_s']:,.0f} with lockstep_sched_batch {str(not batch).lower()}), "
            f"{mid['steps']} steps of {days} d; target 1,000; load average {os.getloadavg()[0]:.1f} on "
            f"{os.cpu_count()} cores; CPU per cycle with the recorder "
            + ", ".join(f"{k} {v:.3f} ms" for k, v in mid["cpu_ms_per_cycle"].items())
            + f" (sum {mid['cpu_ms_per_cycle_total']:.2f} ms of {os.cpu_count()} cores); recorder lost "
            + ", ".join(str(r["recorder_lost"]) for r in rec_runs)
            + f"; lockstep re-sends {mid['lockstep_retries']} / {no_rec['lockstep_retries']}")
    return report, text
