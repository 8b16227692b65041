"""``magsat bench ros``: lockstep control cycles per wall second for the full graph, recorder on and off.

Each run is a real ``launcher.launch`` of every node as its own process (plant, ir_scanner, gyro, fsw, and the
recorder into a temporary bag) on a private ROS domain; the figure is the plant's steps divided by the wall
time from its first step to its last (start-up, numba loading and the environment tables excluded; they
are reported apart as ``startup_s``).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["bench_ros", "measure_lockstep"]


def measure_lockstep(days: float, record: bool, domain: int, ros_params: dict[str, Any] | None = None
                     ) -> dict[str, Any]:
    from ..launcher import LaunchOptions, launch

    with tempfile.TemporaryDirectory(prefix="magsat_bench_ros_") as tmp:
        bag = str(Path(tmp) / "bench_bag") if record else None
        with open(os.devnull, "w") as devnull:
            res = launch(LaunchOptions(days=days, lockstep=True, record=bag, domain=domain, progress=False,
                                       stream=devnull, ros_params=dict(ros_params or {})))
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

    return {"record": record, "ros_params": dict(ros_params or {}), "exit_code": res.code, "message": res.message, "steps": steps,
            "run_wall_s": run_wall, "cycles_per_s": steps / run_wall if run_wall > 0 else 0.0,
            "startup_s": res.wall_s - run_wall, "messages_published": res.messages,
            "recorder_written": rec.get("written"), "recorder_lost": rec.get("lost"),
            "lockstep_retries": ps.get("lockstep_retries"), "cpu_ms_per_cycle": cpu_ms,
            "cpu_ms_per_cycle_total": sum(cpu_ms.values()), "wakeups_per_cycle": wakes}


def bench_ros(args: Any) -> tuple[dict[str, Any], str]:
    from ..core.params import load_params

    days = 0.02 if getattr(args, "quick", False) else 0.05
    domain = 30 + os.getpid() % 10
    n_tel = int(load_params()["telemetry_every_n_steps"])
    runs = [measure_lockstep(days, record=True, domain=domain), measure_lockstep(days, record=False, domain=domain),
            measure_lockstep(days, record=True, domain=domain, ros_params={"telemetry_every_n_steps": 1})]
    best = runs[0]
    report = {"metric": "lockstep control cycles per wall second, full graph (4 node processes + recorder)",
              "cycles_per_s": best["cycles_per_s"], "target_cycles_per_s": 1000.0,
              "telemetry_every_n_steps": n_tel,
              "cycles_per_s_without_recorder": runs[1]["cycles_per_s"],
              "cycles_per_s_with_recorder_telemetry_every_step": runs[2]["cycles_per_s"],
              "days": days, "lockstep_sched_batch": bool(load_params()["lockstep_sched_batch"]), "runs": runs,
              "cpu_count": os.cpu_count(), "load_avg_1min": os.getloadavg()[0]}
    text = (f"lockstep graph: {best['cycles_per_s']:,.0f} cycles/s with the recorder "
            f"({runs[1]['cycles_per_s']:,.0f} without; {runs[2]['cycles_per_s']:,.0f} with the recorder and the "
            f"plant's environment telemetry every step instead of every {n_tel}th), {best['steps']} steps of "
            f"{days} d; target 1,000; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; CPU per "
            "cycle with the recorder "
            + ", ".join(f"{k} {v:.3f} ms" for k, v in best["cpu_ms_per_cycle"].items())
            + f" (sum {best['cpu_ms_per_cycle_total']:.2f} ms of {os.cpu_count()} cores); recorder lost "
            f"{best['recorder_lost']}; lockstep re-sends {best['lockstep_retries']} / {runs[1]['lockstep_retries']}")
    return report, text
