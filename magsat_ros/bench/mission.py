"""``magsat bench mission``: a slice of the mission in the loop, and its projection to the whole mission.

One real ``magsat launch --composed --mission --record BAG`` of the mission's first ``days`` (config/mission.yaml
and its ground script, NRLMSIS, IGRF, drag decay, decimated recording), with checkpoints every
``checkpoint_period_s`` (24 x the mission's daily rate, so their cost weighs more in the slice than in the
mission). The figure is the plant's steps over the wall time from its first step to its last (start-up
excluded, reported apart); the slice crosses at least one environment chunk boundary (``CHUNK_STEPS``), so
the tables' build cost is in the rate. The projection: the mission's steps to the reentry
(``sim.plant.run_length``) / that rate + the start-up. Basis and limits are stated in the report.

In the same run: a two-process rclpy ping-pong (bench/rclpy_loops.py) before and after the slice, and the
slice's rate as a ratio to it; the composed process's resident memory sampled every wall second (peak and
the first/last samples after the first step); the load average at the start and the end.
"""
from __future__ import annotations

import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

__all__ = ["bench_mission"]


def _rss_kb(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def _slice(days: float, period_s: float, domain: int, tmp: Path) -> dict[str, Any]:
    import yaml

    from ..core.params import default_config_path
    from ..ros.supervisor.composed import ComposedSupervisor
    from ..ros.supervisor.supervisor import LaunchOptions

    cfg_dir = Path(default_config_path()).parent
    doc = yaml.safe_load((cfg_dir / "mission.yaml").read_text(encoding="utf-8"))
    doc.setdefault("/launch", {"ros__parameters": {}})["ros__parameters"]["mission_checkpoint_period_s"] = period_s
    cfg = tmp / "mission_bench.yaml"
    cfg.write_text(yaml.safe_dump(doc), encoding="utf-8")
    bag = tmp / "mission_bench_bag"
    with open(os.devnull, "w") as devnull:
        sup = ComposedSupervisor(LaunchOptions(days=days, lockstep=True, record=str(bag), config=str(cfg),
                                               domain=domain, progress=False, stream=devnull, composed=True,
                                               mission=True))
        samples: list[tuple[float, int]] = []
        stop = threading.Event()

        def sample() -> None:
            while not stop.wait(1.0):
                child = sup.children.get("plant")
                kb = _rss_kb(child.proc.pid) if child is not None else None
                if kb is not None and sup.run_start.get("t") is not None:
                    samples.append((time.monotonic(), kb))

        th = threading.Thread(target=sample, daemon=True)
        th.start()
        try:
            res = sup.run()
        finally:
            stop.set()
            th.join(2.0)
    size = sum(f.stat().st_size for f in bag.iterdir()) if bag.is_dir() else 0
    ps = res.stats.get("plant", {})
    run_wall = float(ps.get("run_wall_s", 0.0)) or res.run_wall_s
    rss = [kb for _t, kb in samples]
    return {"exit_code": res.code, "message": res.message, "steps": res.steps, "run_wall_s": run_wall,
            "cycles_per_s": res.steps / run_wall if run_wall > 0 else 0.0, "startup_s": res.wall_s - run_wall,
            "bag_bytes": size, "recorder_written": (res.recorder or {}).get("written"),
            "recorder_lost": (res.recorder or {}).get("lost"),
            "rss_kb_first": rss[0] if rss else None, "rss_kb_last": rss[-1] if rss else None,
            "rss_kb_peak": max(rss) if rss else None, "rss_samples": len(rss)}


def bench_mission(args: Any) -> tuple[dict[str, Any], str]:
    from ..core.params import default_config_path, load_params
    from ..ros.supervisor.supervisor import graph_env
    from ..sim.plant import CHUNK_STEPS, run_length
    from .rclpy_loops import pingpong_round_trips_per_s

    quick = getattr(args, "quick", False)
    params = load_params(str(Path(default_config_path()).parent / "mission.yaml"))
    dt = float(params["control_period_s"])
    days = (CHUNK_STEPS + 600) * dt / 86400.0 if quick else 2 * (CHUNK_STEPS + 600) * dt / 86400.0
    period_s = 3600.0
    total_steps, event = run_length(params, int(round(400 * 86400.0 / dt)))
    domain = 20 + os.getpid() % 10
    env = graph_env(domain)
    load0 = os.getloadavg()
    ping = [pingpong_round_trips_per_s(3.0 if quick else 5.0, env)]
    with tempfile.TemporaryDirectory(prefix="magsat_bench_mission_") as tmp:
        run = _slice(days, period_s, domain, Path(tmp))
    ping.append(pingpong_round_trips_per_s(3.0 if quick else 5.0, env))
    load1 = os.getloadavg()
    ping_rate = sum(ping) / len(ping)
    cps = run["cycles_per_s"]
    proj_s = total_steps / cps + run["startup_s"] if cps > 0 else float("inf")
    bag_per_day = run["bag_bytes"] / (run["steps"] * dt / 86400.0) if run["steps"] else 0.0
    mission_days = total_steps * dt / 86400.0
    report = {
        "metric": "the mission in the loop (composed, recorder on, decimated): a slice from the launch, projected "
                  "to the whole mission",
        "slice_days": days, "slice": run, "cycles_per_s": cps,
        "pingpong_round_trips_per_s": ping_rate, "pingpong_round_trips_per_s_runs": ping,
        "cycles_per_pingpong_round_trip": cps / ping_rate if ping_rate > 0 else 0.0,
        "mission_steps_to_reentry": total_steps, "mission_days": mission_days,
        "reentry": event.line() if event is not None else None,
        "projected_mission_wall_h": proj_s / 3600.0, "target_mission_wall_h": 1.5,
        "projected_bag_bytes": bag_per_day * mission_days,
        "projection_basis": (f"the slice's steady rate (first to last step, {run['steps']} steps crossing "
                             f"{run['steps'] // CHUNK_STEPS} environment chunk boundary(ies), with a checkpoint every "
                             f"{period_s:g} s, 24 x the mission's rate) times the mission's {total_steps} steps, plus "
                             "the slice's start-up; the ground script's commands (9, a few wall seconds each) and "
                             "the daily checkpoints are not scaled further; the rate is the host's at this load"),
        "cpu_count": os.cpu_count(), "load_avg_start": list(load0), "load_avg_end": list(load1)}
    rss = (f"RSS {run['rss_kb_first'] / 1024:.0f} -> {run['rss_kb_last'] / 1024:.0f} MB (peak "
           f"{run['rss_kb_peak'] / 1024:.0f})" if run["rss_kb_first"] else "RSS not sampled")
    text = (f"mission slice {days:.3f} d ({run['steps']} steps): {cps:,.0f} cycles/s = "
            f"{report['cycles_per_pingpong_round_trip']:.2f} x ping-pong ({ping_rate:,.0f} round trips/s: "
            + ", ".join(f"{p:,.0f}" for p in ping) + f"); projection: the whole mission ({total_steps:,} steps, "
            f"{mission_days:.1f} d) in {report['projected_mission_wall_h']:.2f} h wall (target 1.5 h); bag "
            f"{run['bag_bytes'] / 1e6:.1f} MB for the slice, projected {report['projected_bag_bytes'] / 1e9:.2f} GB; "
            f"{rss}; start-up {run['startup_s']:.1f} s; recorder lost {run['recorder_lost']}; exit "
            f"{run['exit_code']}; load average {load0[0]:.1f} -> {load1[0]:.1f} on {os.cpu_count()} cores")
    return report, text
