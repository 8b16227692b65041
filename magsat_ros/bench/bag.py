"""`magsat bench bag`: the recorder's sustained messages/s with zero loss, and bytes per message.

Method (each trial is three real processes on one ROS domain, localhost discovery):
1. start the recorder (``magsat-recorder``) on a fresh bag and wait for ``recorder ready``;
2. start a flood publisher process (this module, ``--flood``): ``topics`` topics of ``std_msgs/msg/Float64``,
   reliable, KEEP_LAST 1000, it waits until the recorder has matched every topic, then publishes round-robin at
   a paced target rate for ``seconds`` and prints how many it sent per topic and the rate it achieved;
3. stop the recorder with SIGINT and read the bag back with the project's reader: loss = sent - in the bag,
   per topic (an independent count, not the recorder's own counters, which are reported beside it).
The target rate rises (x1.12) from ``start_rate`` until a trial loses a message or the publisher cannot reach its
target; the figure is the highest *achieved* publish rate of a trial with zero loss. Bytes per message = size
of the .mcap file (zstd chunks, index and summary included) / messages in it. The recorder's CPU time per
message (user + system over all its threads, from /proc, during the trial) is reported beside it, with the
rate one fully available CPU would sustain: on a shared machine the zero-loss figure measures the share.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from ..bag.reader import BagReader

__all__ = ["bench_bag", "run_trial"]

BENCH_DOMAIN_ID = "68"   # a domain of its own, apart from the tests' allocator
TARGET_MSG_S = 20000.0
DEPTH = 1000   # recorder queue depth in the benchmark: 4 topics x 1000 = at most ~0.15 s of buffering at 25k msg/s,
               # so the figure is a sustained rate, not a burst absorbed by a deep queue


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system, all threads) a process has used so far (Linux /proc), -1 if unknown."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return -1.0


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = BENCH_DOMAIN_ID
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    return env


def _recorder_cmd() -> list[str]:
    return [sys.executable, "-m", "magsat_ros.ros.nodes.recorder"]


def run_trial(rate_msg_s: float, seconds: float, topics: int, workdir: Path, qos: str = "reliable") -> dict[str, Any]:
    """One recorder + flood publisher trial at ``rate_msg_s`` (total over ``topics``)."""
    bag = workdir / f"bench_{int(rate_msg_s)}"
    env = _env()
    rec = subprocess.Popen(_recorder_cmd() + [str(bag), "--stats-json", "--topics", r"^/bench/",
                                              "--param", f"bag_subscription_depth={DEPTH}"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True)
    try:
        lines = []
        for _ in range(200):   # the middleware may print warnings on stdout before the recorder is ready
            line = rec.stdout.readline() if rec.stdout else ""
            lines.append(line)
            if not line or "recorder ready" in line:
                break
        if "recorder ready" not in line:
            raise RuntimeError(f"recorder did not start: {''.join(lines)[-300:]!r}")
        cpu0 = _cpu_s(rec.pid)
        pub = subprocess.run([sys.executable, "-m", "magsat_ros.bench.bag", "--flood", str(rate_msg_s),
                              str(seconds), str(topics), qos], capture_output=True, text=True, env=env,
                             timeout=seconds + 60)
        if pub.returncode != 0:
            raise RuntimeError(f"flood publisher failed: {pub.stderr.strip()[-300:]}")
        sent = json.loads([ln for ln in pub.stdout.splitlines() if ln.startswith("{")][-1])
        time.sleep(0.5)  # let the recorder drain its queues
        cpu1 = _cpu_s(rec.pid)
    finally:
        if rec.poll() is None:
            rec.send_signal(signal.SIGINT)
        try:
            out, _ = rec.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            rec.kill()
            out, _ = rec.communicate()
    js = [ln for ln in out.splitlines() if ln.startswith("{")]
    stats = json.loads(js[-1]) if js else {}
    reader = BagReader(bag)
    in_bag = {n: t.count for n, t in reader.topics.items()}
    lost = {n: sent["sent"][n] - in_bag.get(n, 0) for n in sent["sent"]}
    total = sum(in_bag.values())
    size = sum(Path(s.path).stat().st_size for s in reader.status)
    shutil.rmtree(bag, ignore_errors=True)
    return {"target_msg_s": rate_msg_s, "achieved_msg_s": sent["rate_msg_s"], "sent": sum(sent["sent"].values()),
            "in_bag": total, "lost": sum(lost.values()), "lost_per_topic": lost,
            "recorder_lost_counter": stats.get("lost"), "bytes_per_message": size / total if total else 0.0,
            "recorder_cpu_us_per_message": (cpu1 - cpu0) / total * 1e6 if total and cpu0 >= 0 and cpu1 >= 0 else None,
            "payload_bytes_per_message": sent["payload_bytes"]}


def bench_bag(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    quick = bool(getattr(args, "quick", False))
    seconds = 1.5 if quick else 5.0
    topics = 4
    rate = 10000.0 if quick else 15000.0
    max_trials = 3 if quick else 9
    trials: list[dict[str, Any]] = []
    best: dict[str, Any] | None = None
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="magsat_bench_bag_") as tmp:
        for _ in range(max_trials):
            tr = run_trial(rate, seconds, topics, Path(tmp))
            trials.append(tr)
            reached = tr["achieved_msg_s"] >= 0.95 * rate
            if tr["lost"] == 0:
                if best is None or tr["achieved_msg_s"] > best["achieved_msg_s"]:
                    best = tr
            if tr["lost"] > 0 or not reached:
                break
            rate *= 1.12
    figure = best["achieved_msg_s"] if best else 0.0
    cpu = [t["recorder_cpu_us_per_message"] for t in trials if t["recorder_cpu_us_per_message"]]
    cpu_us = min(cpu) if cpu else None
    report = {"sustained_msg_s_zero_loss": figure, "target_msg_s": TARGET_MSG_S, "meets_target": figure >= TARGET_MSG_S,
              "bytes_per_message": best["bytes_per_message"] if best else None,
              "payload_bytes_per_message": best["payload_bytes_per_message"] if best else None,
              "topics": topics, "seconds_per_trial": seconds, "message_type": "std_msgs/msg/Float64",
              "qos": f"reliable, keep_last {DEPTH} (publisher and recorder)", "trials": trials,
              "limited_by": ("loss" if trials and trials[-1]["lost"] > 0 else "publisher rate"
                             if trials and trials[-1]["achieved_msg_s"] < 0.95 * trials[-1]["target_msg_s"]
                             else "trial count"),
              "recorder_cpu_us_per_message": cpu_us,
              "recorder_capacity_msg_s_per_cpu": 1e6 / cpu_us if cpu_us else None,
              "cpus": os.cpu_count(), "load_average_1min_before": load_before,
              "load_average_1min_after": os.getloadavg()[0]}
    lines = [f"recorder sustained {figure:,.0f} msg/s with zero loss (target {TARGET_MSG_S:,.0f}; "
             f"{'met' if report['meets_target'] else 'NOT met'}), "
             f"{report['bytes_per_message'] or 0:.1f} bytes/message on disk, limited by {report['limited_by']}; "
             f"machine load {load_before:.1f} on {os.cpu_count()} CPUs (the recorder shares them with the publisher)"]
    if cpu_us:
        lines.append(f"recorder CPU {cpu_us:.1f} us per message (all its threads, middleware included): "
                     f"{1e6 / cpu_us:,.0f} msg/s per fully available CPU")
    for t in trials:
        lines.append(f"  target {t['target_msg_s']:>8,.0f}  achieved {t['achieved_msg_s']:>8,.0f} msg/s  "
                     f"sent {t['sent']:>7}  in bag {t['in_bag']:>7}  lost {t['lost']}")
    return report, "\n".join(lines)


def _flood(rate_msg_s: float, seconds: float, ntopics: int, qos_mode: str = "reliable") -> None:
    """Publisher process: paced round-robin publishing; prints {"sent": {...}, "rate_msg_s": ...} as JSON."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    rclpy.init()
    node = rclpy.create_node("bag_bench_flood")
    qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE if qos_mode == "reliable"
                     else ReliabilityPolicy.BEST_EFFORT)
    names = [f"/bench/t{i}" for i in range(ntopics)]
    pubs = [node.create_publisher(Float64, n, qos) for n in names]
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in pubs):
        if time.monotonic() > deadline:
            raise SystemExit("recorder never subscribed to the bench topics")
        time.sleep(0.02)
    time.sleep(0.3)
    msg = Float64()
    n_total = int(rate_msg_s * seconds)
    sent = [0] * ntopics
    t0 = time.perf_counter()
    i = 0
    while i < n_total:
        due = min(n_total, int((time.perf_counter() - t0) * rate_msg_s) + 1)
        while i < due:
            k = i % ntopics
            msg.data = float(i)
            pubs[k].publish(msg)
            sent[k] += 1
            i += 1
    dt = time.perf_counter() - t0
    payload = len(serialize_message(msg))
    print(json.dumps({"sent": dict(zip(names, sent)), "rate_msg_s": n_total / dt, "payload_bytes": payload}))
    sys.stdout.flush()
    time.sleep(0.2)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    if len(sys.argv) in (5, 6) and sys.argv[1] == "--flood":
        _flood(float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5] if len(sys.argv) == 6 else "reliable")
    else:
        sys.stderr.write("usage: python -m magsat_ros.bench.bag --flood RATE SECONDS TOPICS\n")
        raise SystemExit(2)
