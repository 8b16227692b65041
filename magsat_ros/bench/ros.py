"""``magsat bench ros``: lockstep control cycles per wall second for the full graph, recorder on and off.

Each run is a real ``launcher.launch`` of every node as its own process (plant, ir_scanner, gyro, fsw, and the
recorder into a temporary bag) on a private ROS domain; the figure is the plant's steps divided by the wall
time from its first step to its last (start-up, numba loading and the environment tables excluded; they
are reported apart as ``startup_s``). The headline figure is the median of ``repeats`` runs with the recorder
(run-to-run spread on a shared 2-core machine is ~10 %); one run each without the recorder, with the plant's
environment telemetry every step, and under the default scheduling policy (``lockstep_sched_batch`` off) put it
in context.

In the same run (ratios, not only absolute figures, since the host's speed and load move both):
``pingpong_round_trips_per_s``, a two-process rclpy ping-pong (std_msgs/Float64, the default executor,
bench/rclpy_loops.py); ``composed_cycles_per_s``, the median of the composed graph's runs (``launch
--composed``, recorder on); both graphs' ratios to the ping-pong (targets: separate >= 0.67, the three-hop
ceiling; composed >= 2.0); and the three-node ring in one process under the default executor, the
EventsExecutor and one shared wait set (what chose the composed graph's loop).
``--profile [FILE]``: one more composed run with its loop under cProfile (pstats FILE), summarized by where
the time goes.
``--foxglove [--repeats N]``: instead, the cost of the Foxglove bridge: N (3) interleaved runs with the recorder,
without and with ``--foxglove`` and one WebSocket client (the ``websockets`` package, in a thread of this process) subscribed to
every channel the bridge advertises; the figure is the ratio of the medians (target: >= 0.90, at most 10 %
slower), with the messages the client received.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["bench_ros", "measure_lockstep"]


class _FoxgloveClient:
    """A Foxglove WebSocket client in a thread: connects (retrying), subscribes to every advertised channel."""

    def __init__(self, port: int) -> None:
        import threading

        self.port = port
        self.messages = 0
        self.bytes = 0
        self.channels: set[str] = set()
        self.subscribed_channels = 0
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        import asyncio

        asyncio.run(self._main())

    async def _main(self) -> None:
        import asyncio
        import json

        import websockets

        ws = None
        while ws is None and not self._stop.is_set():
            try:
                ws = await websockets.connect(f"ws://127.0.0.1:{self.port}", subprotocols=["foxglove.sdk.v1"],
                                              max_size=None)
            except OSError:
                await asyncio.sleep(0.1)
        if ws is None:
            return
        async with ws:
            while not self._stop.is_set():
                try:
                    m = await asyncio.wait_for(ws.recv(), 0.2)
                except asyncio.TimeoutError:
                    continue
                except websockets.ConnectionClosed:
                    return
                if isinstance(m, str):
                    d = json.loads(m)
                    if d.get("op") == "advertise":
                        subs = [{"id": c["id"], "channelId": c["id"]} for c in d["channels"]]
                        self.channels |= {c["topic"] for c in d["channels"]}
                        self.subscribed_channels += len(subs)
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                elif m[:1] == b"\x01":
                    self.messages += 1
                    self.bytes += len(m)

    def stop(self) -> dict[str, Any]:
        self._stop.set()
        self.thread.join(5.0)
        return {"client_messages": self.messages, "client_bytes": self.bytes,
                "client_channels": len(self.channels)}


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def measure_lockstep(days: float, record: bool, domain: int, ros_params: dict[str, Any] | None = None,
                     sched_batch: bool | None = None, composed: bool = False,
                     profile: str | None = None, foxglove: bool = False) -> dict[str, Any]:
    from ..ros.supervisor.composed import launch
    from ..ros.supervisor.supervisor import LaunchOptions

    port = _free_port() if foxglove else None
    client = _FoxgloveClient(port) if port is not None else None
    with tempfile.TemporaryDirectory(prefix="magsat_bench_ros_") as tmp:
        bag = str(Path(tmp) / "bench_bag") if record else None
        try:
            with open(os.devnull, "w") as devnull:
                res = launch(LaunchOptions(days=days, lockstep=True, record=bag, domain=domain, progress=False,
                                           stream=devnull, ros_params=dict(ros_params or {}),
                                           sched_batch=sched_batch, composed=composed, profile=profile,
                                           foxglove=port))
        finally:
            seen = client.stop() if client is not None else {}
    ps = res.stats.get("plant", {})
    rec = res.recorder or {}
    run_wall = float(ps.get("run_wall_s", 0.0)) or res.run_wall_s
    steps = res.steps
    # CPU per cycle of each node process after its start-up (load-independent view of the cost)
    cpu_ms = {}
    for name, st in res.stats.items():
        if composed and name != "plant":
            continue             # one process: its CPU is reported once, as "composed"
        if st.get("cpu_s_at_first_step") is not None and steps > 0:
            cpu_ms[name] = 1e3 * (float(st["cpu_s"]) - float(st["cpu_s_at_first_step"])) / steps
    # wake-ups of each node's fast loop with a hot message ready, per cycle (1 = it slept once per step)
    wakes = {name: float(st["wake"]) / steps for name, st in res.stats.items() if st.get("wake") and steps > 0}
    if composed and "plant" in cpu_ms:
        cpu_ms = {"composed": cpu_ms["plant"]}
    elif rec.get("cpu_s_at_first_message") is not None and steps > 0:
        cpu_ms["recorder"] = 1e3 * (float(rec["cpu_s"]) - float(rec["cpu_s_at_first_message"])) / steps

    return {"record": record, "composed": composed, "foxglove": foxglove, **seen,
            "ros_params": dict(ros_params or {}), "sched_batch": sched_batch,
            "exit_code": res.code, "message": res.message, "steps": steps,
            "run_wall_s": run_wall, "cycles_per_s": steps / run_wall if run_wall > 0 else 0.0,
            "startup_s": res.wall_s - run_wall, "messages_published": res.messages,
            "recorder_written": rec.get("written"), "recorder_lost": rec.get("lost"),
            "lockstep_retries": ps.get("lockstep_retries"), "cpu_ms_per_cycle": cpu_ms,
            "cpu_ms_per_cycle_total": sum(cpu_ms.values()), "wakeups_per_cycle": wakes}



def _profile_summary(path: str, top: int = 15) -> dict[str, Any]:
    """Where the composed loop's time goes: own time by category and the top functions (from pstats)."""
    import pstats

    st = pstats.Stats(path)
    total = sum(v[2] for v in st.stats.values())        # own (internal) time of every function
    cats = {"rcl wait (idle or waiting for a partner)": ("_rclpy_pybind11.wait",),
            "publish (rmw, DDS write)": ("publish_raw", "_rclpy_pybind11.publish", "publisher.py"),
            "take (rmw, DDS read)": ("take_message",),
            "wire encode/decode": ("wire.py", "conversions.py", "struct"),
            "plant dynamics and environment": ("sim/plant.py", "core/dynamics.py", "core/orbit.py",
                                               "core/environment.py", "nodes/plant.py"),
            "sensors": ("core/sensors.py", "runtime/node.py:4", "ir_scanner.py", "gyro.py"),
            "flight software": ("nodes/fsw.py", "core/flight"),
            "recorder and bag writer": ("recorder.py", "bag/writer.py", "mcap"),
            "executor and services": ("executors.py", "rclpy/node.py", "callback_groups", "task.py")}
    by_cat = {k: 0.0 for k in cats}
    by_cat["other"] = 0.0
    rows = []
    for (fname, line, func), v in st.stats.items():
        where = f"{fname}:{line}({func})"
        rows.append((v[2], v[3], v[1], where))
        for k, keys in cats.items():
            if any(key in where for key in keys):
                by_cat[k] += v[2]
                break
        else:
            by_cat["other"] += v[2]
    rows.sort(reverse=True)
    short = [{"function": w.replace(str(Path(__file__).resolve().parents[1]), "magsat_ros"),
              "own_s": round(t, 3), "cumulative_s": round(c, 3), "calls": n} for t, c, n, w in rows[:top]]
    return {"pstats": path, "total_own_s": round(total, 3),
            "share_by_category": {k: round(v / total, 3) for k, v in sorted(by_cat.items(), key=lambda x: -x[1])},
            "top_functions_by_own_time": short}


def bench_foxglove(args: Any) -> tuple[dict[str, Any], str]:
    """Lockstep cycles/s with the recorder, without and with the Foxglove bridge and one client (interleaved)."""
    from ..core.errors import MagsatError

    quick = getattr(args, "quick", False)
    days = 0.05 if quick else 0.1
    repeats = getattr(args, "repeats", None)
    repeats = (1 if quick else 3) if repeats is None else int(repeats)
    if not 1 <= repeats <= 50:
        raise MagsatError(f"--repeats: {repeats} is out of range [1, 50]")
    domain = 30 + os.getpid() % 10
    load0 = os.getloadavg()[0]
    base, fox = [], []
    for _ in range(repeats):
        base.append(measure_lockstep(days, record=True, domain=domain))
        fox.append(measure_lockstep(days, record=True, domain=domain, foxglove=True))

    def median(runs: list[dict[str, Any]]) -> dict[str, Any]:
        return sorted(runs, key=lambda r: r["cycles_per_s"])[len(runs) // 2]

    b, f = median(base), median(fox)
    ratio = f["cycles_per_s"] / b["cycles_per_s"] if b["cycles_per_s"] > 0 else 0.0
    report = {"metric": "lockstep cycles per wall second with the recorder, without and with the Foxglove bridge "
                        f"and one client subscribed to every channel, median of {repeats} interleaved run(s) each",
              "cycles_per_s_without_foxglove": b["cycles_per_s"], "cycles_per_s_with_foxglove": f["cycles_per_s"],
              "ratio_with_to_without": ratio, "target_ratio": 0.90,
              "runs_without": [r["cycles_per_s"] for r in base], "runs_with": [r["cycles_per_s"] for r in fox],
              "client_messages": [r.get("client_messages") for r in fox],
              "client_channels": [r.get("client_channels") for r in fox],
              "exit_codes": [r["exit_code"] for r in base + fox], "days": days, "steps": f["steps"],
              "cpu_count": os.cpu_count(), "load_avg_1min_start": load0, "load_avg_1min": os.getloadavg()[0],
              "runs": base + fox}
    text = (f"lockstep with the recorder: {b['cycles_per_s']:,.0f} cycles/s without the Foxglove bridge (runs "
            + ", ".join(f"{r['cycles_per_s']:,.0f}" for r in base) + f"), {f['cycles_per_s']:,.0f} with it and one "
            "client on every channel (runs " + ", ".join(f"{r['cycles_per_s']:,.0f}" for r in fox)
            + f"): ratio {ratio:.2f} (target >= 0.90); the client received "
            + ", ".join(f"{r.get('client_messages', 0):,}" for r in fox) + " messages on "
            + ", ".join(str(r.get("client_channels", 0)) for r in fox) + f" channels; {f['steps']} steps of {days} d "
            f"per run; load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    return report, text


def bench_ros(args: Any) -> tuple[dict[str, Any], str]:
    if getattr(args, "foxglove", False):
        return bench_foxglove(args)
    from ..core.params import load_params
    from ..ros.supervisor.supervisor import graph_env
    from .rclpy_loops import THREE_HOP_KINDS, pingpong_round_trips_per_s, three_hop_cycles_per_s

    quick = getattr(args, "quick", False)
    days = 0.02 if quick else 0.05
    repeats = 1 if quick else 3
    domain = 30 + os.getpid() % 10
    params = load_params()
    n_tel = int(params["telemetry_every_n_steps"])
    batch = bool(params["lockstep_sched_batch"])
    load0 = os.getloadavg()[0]
    env = graph_env(domain)
    # the reference rates first and last, so a change of the host's load during the run shows
    ping = [pingpong_round_trips_per_s(3.0 if quick else 5.0, env)]
    rec_runs, comp_runs = [], []
    for _ in range(repeats):            # interleaved: both graphs see the same load
        rec_runs.append(measure_lockstep(days, record=True, domain=domain))
        comp_runs.append(measure_lockstep(days, record=True, domain=domain, composed=True))
    ping.append(pingpong_round_trips_per_s(3.0 if quick else 5.0, env))
    old = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    try:
        ring = {k: three_hop_cycles_per_s(k, 2.0 if quick else 4.0) for k in THREE_HOP_KINDS}
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    extra = []
    if not quick:
        no_rec = measure_lockstep(days, record=False, domain=domain)
        comp_no_rec = measure_lockstep(days, record=False, domain=domain, composed=True)
        tel = measure_lockstep(days, record=True, domain=domain, ros_params={"telemetry_every_n_steps": 1})
        other = measure_lockstep(days, record=True, domain=domain, sched_batch=not batch)
        extra = [no_rec, comp_no_rec, tel, other]
    prof = None
    if getattr(args, "profile", None):
        pr_run = measure_lockstep(days, record=True, domain=domain, composed=True, profile=args.profile)
        prof = _profile_summary(args.profile)
        prof["cycles_per_s_under_cprofile"] = pr_run["cycles_per_s"]
    ping_rate = sorted(ping)[len(ping) // 2] if len(ping) % 2 else sum(ping) / len(ping)
    cps = [r["cycles_per_s"] for r in rec_runs]
    ccps = [r["cycles_per_s"] for r in comp_runs]
    mid = sorted(rec_runs, key=lambda r: r["cycles_per_s"])[len(rec_runs) // 2]   # the median run
    cmid = sorted(comp_runs, key=lambda r: r["cycles_per_s"])[len(comp_runs) // 2]
    med, cmed = mid["cycles_per_s"], cmid["cycles_per_s"]
    ratio = med / ping_rate if ping_rate > 0 else 0.0
    cratio = cmed / ping_rate if ping_rate > 0 else 0.0
    report: dict[str, Any] = {
        "metric": "lockstep control cycles per wall second with the recorder, separate processes and composed, "
                  f"median of {repeats} run(s) each, and their ratios to a two-process rclpy ping-pong",
        "cycles_per_s": med, "cycles_per_s_runs": cps,
        "composed_cycles_per_s": cmed, "composed_cycles_per_s_runs": ccps,
        "pingpong_round_trips_per_s": ping_rate, "pingpong_round_trips_per_s_runs": ping,
        "cycles_per_pingpong_round_trip": ratio, "composed_cycles_per_pingpong_round_trip": cratio,
        "target_cycles_per_pingpong_round_trip": 0.67, "target_composed_cycles_per_pingpong_round_trip": 2.0,
        "three_hop_ring_one_process_cycles_per_s": ring,
        "telemetry_every_n_steps": n_tel, "lockstep_sched_batch": batch,
        "cpu_ms_per_cycle": mid["cpu_ms_per_cycle"], "cpu_ms_per_cycle_total": mid["cpu_ms_per_cycle_total"],
        "composed_cpu_ms_per_cycle": cmid["cpu_ms_per_cycle_total"],
        "wakeups_per_cycle": mid["wakeups_per_cycle"],
        "recorder_lost": [r["recorder_lost"] for r in rec_runs],
        "composed_recorder_lost": [r["recorder_lost"] for r in comp_runs],
        "days": days, "runs": rec_runs + comp_runs + extra,
        "cpu_count": os.cpu_count(), "load_avg_1min_start": load0, "load_avg_1min": os.getloadavg()[0]}
    if extra:
        report["cycles_per_s_without_recorder"] = extra[0]["cycles_per_s"]
        report["composed_cycles_per_s_without_recorder"] = extra[1]["cycles_per_s"]
        report["cycles_per_s_with_recorder_telemetry_every_step"] = extra[2]["cycles_per_s"]
        report[f"cycles_per_s_with_recorder_sched_batch_{str(not batch).lower()}"] = extra[3]["cycles_per_s"]
    if prof is not None:
        report["profile"] = prof
    text = (f"ping-pong {ping_rate:,.0f} round trips/s (" + ", ".join(f"{p:,.0f}" for p in ping) + "); "
            f"separate processes {med:,.0f} cycles/s with the recorder (median of "
            + ", ".join(f"{c:,.0f}" for c in cps) + f") = {ratio:.2f} x ping-pong (target 0.67); composed "
            f"{cmed:,.0f} cycles/s (median of " + ", ".join(f"{c:,.0f}" for c in ccps)
            + f") = {cratio:.2f} x ping-pong (target 2.0); three-node ring in one process: "
            + ", ".join(f"{k} {v:,.0f}" for k, v in ring.items()) + " cycles/s; "
            f"{mid['steps']} steps of {days} d per run; load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on "
            f"{os.cpu_count()} cores; CPU per cycle separate "
            + ", ".join(f"{k} {v:.3f} ms" for k, v in mid["cpu_ms_per_cycle"].items())
            + f" (sum {mid['cpu_ms_per_cycle_total']:.2f} ms), composed {cmid['cpu_ms_per_cycle_total']:.2f} ms; "
            "recorder lost " + ", ".join(str(r["recorder_lost"]) for r in rec_runs + comp_runs))
    if extra:
        text += (f"; without the recorder {extra[0]['cycles_per_s']:,.0f} separate, {extra[1]['cycles_per_s']:,.0f}"
                 f" composed")
    if prof is not None:
        text += "; profile (composed, own time): " + ", ".join(
            f"{k} {100 * v:.0f} %" for k, v in prof["share_by_category"].items() if v >= 0.01) + f" ({args.profile})"
    return report, text
