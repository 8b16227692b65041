"""Soak run: a lockstep graph with recording for D days, memory sampled from /proc, bag counts vs prediction.

``soak(SoakOptions) -> dict`` runs ``supervisor.launch`` (every node its own process, the recorder on a bag in a
temporary or given directory) and, meanwhile, samples ``VmRSS`` from ``/proc/PID/status`` of every child of
this process (the four graph nodes and the recorder) plus this process (the launcher) every
``sample_period_s`` of wall time. Each sample is tagged with the plant's simulated time, from the plant's
statistics records (about one a wall second) as the launcher receives them (``LaunchOptions.on_record``). The
run's progress is the launcher's (``core.progress.Progress``; off with ``progress=False``, ``--json``).

Reported:
- per process: peak RSS over the run (kB), and the peak in the first and in the last ``window_s`` of
  simulated time (one hour, or half the run if it is shorter than two hours); the difference is the growth
  figure (flat memory: growth ~ 0). Samples taken before the first step (imports, JIT, discovery) are not in
  either window but are in the overall peak.
- per topic: distinct messages in the bag vs the number the step count predicts (``predicted_counts``);
  a lockstep re-send (the plant re-publishing a step's truth after ``lockstep`` retry, the sensors and fsw
  answering it again) is a byte-identical repeat of the previous message on its topic and is counted apart
  (``resent``, found as in ``bag_digest(collapse_repeats=True)``); ``in_bag`` = distinct + resent. Also the
  recorder's own counters of what it did not get (missed before its subscription matched + lost), so a
  mismatch is either accounted for by the recorder or not (``accounted``);
- wall time of the whole run and of the stepping part.

The prediction (plant publish schedule, ros/nodes/plant.py and docs/ROS_INTERFACE.md): the state of step 0 and of
every step k = 1..n is published, so every-step topics (truth odometry and joints, /clock, sensors, commands)
carry n + 1 messages; the environment / Euler / torque telemetry is published with the truth of k = 0..n-1
where k % telemetry_every_n_steps == 0, i.e. floor((n - 1) / N) + 1 messages (n for N = 1); /magsat/events carries the one step-0 "loaded"
event when there is no fault scenario. Wall-clock-timed streams (plant and fsw status, /rosout,
/parameter_events) have no step prediction and are reported as counted only.
"""
from __future__ import annotations

import os
import re
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...core.errors import MagsatError

__all__ = ["SoakOptions", "soak", "predicted_counts", "rss_kb", "child_processes", "format_soak"]

EVERY_STEP_TOPICS = ("/clock", "/magsat/truth/odom", "/magsat/truth/joints", "/magsat/sensors/ir",
                     "/magsat/sensors/wheel_tach", "/magsat/sensors/gyro", "/magsat/cmd/joints",
                     "/magsat/cmd/coil_dipole")
TELEMETRY_TOPICS = ("/magsat/truth/euler_BO", "/magsat/truth/external_torque", "/magsat/environment/magnetic_field",
                    "/magsat/environment/density", "/magsat/environment/relative_wind")


def predicted_counts(n_steps: int, telemetry_every_n_steps: int) -> dict[str, int]:
    """Messages per topic the plant's publish schedule predicts for an n-step run without faults."""
    pred = {t: n_steps + 1 for t in EVERY_STEP_TOPICS}
    # telemetry goes with the truth of steps k = 0 .. n-1 with k % N == 0 (the final state k = n carries none)
    pred.update({t: (n_steps - 1) // int(telemetry_every_n_steps) + 1 if n_steps > 0 else 0 for t in TELEMETRY_TOPICS})
    pred["/magsat/events"] = 1
    return pred


def rss_kb(pid: int) -> int | None:
    """Resident set size of a process in kB (VmRSS of /proc/PID/status), None if it is gone."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError, PermissionError):
        return None
    return None


_NODE_RE = re.compile(r"magsat_ros\.ros\.nodes\.(\w+)")


def child_processes(ppid: int) -> dict[int, str]:
    """{pid: name} of the live children of ``ppid``; name = the magsat node module (or the executable)."""
    out: dict[int, str] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat", encoding="ascii", errors="replace") as fh:
                stat = fh.read()
            parent = int(stat.rsplit(")", 1)[1].split()[1])
            if parent != ppid:
                continue
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                cmd = fh.read().replace(b"\0", b" ").decode(errors="replace")
        except (FileNotFoundError, ProcessLookupError, PermissionError, IndexError, ValueError):
            continue
        m = _NODE_RE.search(cmd)
        if m:
            out[int(d)] = m.group(1)
        elif "recorder" in cmd:
            out[int(d)] = "recorder"
        else:
            out[int(d)] = os.path.basename(cmd.split(" ", 1)[0]) or d
    return out


class _SimClock:
    """The plant's latest simulated time and step, from its statistics records (``LaunchOptions.on_record``)."""

    def __init__(self) -> None:
        self.t_s = 0.0
        self.step = 0

    def on_record(self, rec: dict[str, Any]) -> None:
        if rec.get("node") == "plant" and "step" in rec and "failure" not in rec:
            self.t_s = float(rec.get("t_s", 0.0))
            self.step = int(rec["step"])


@dataclass
class SoakOptions:
    days: float = 5.0
    domain: int | None = None
    bag: str | None = None                   # keep the bag here (default: a temporary directory, removed)
    config: str | None = None
    sample_period_s: float = 1.0             # wall seconds between /proc samples
    window_s: float = 3600.0                 # simulated seconds of the first / last window
    progress: bool = True                    # the launcher's progress line (core.progress.Progress)


def soak(opt: SoakOptions) -> dict[str, Any]:
    """Run the soak (module docstring); returns the report dict (JSON-ready)."""
    from ...bag.digest import bag_digest
    from ...bag.info import bag_info
    from ...core.params import load_params
    from .supervisor import LaunchOptions, launch

    if not 0.0 < float(opt.days) <= 400.0:
        raise MagsatError(f"--days: {opt.days!r} is out of range (0, 400]")
    if not 0.05 <= float(opt.sample_period_s) <= 600.0:
        raise MagsatError(f"--sample-s: {opt.sample_period_s!r} is out of range [0.05, 600] s")
    params = load_params(opt.config)
    dt = float(params["control_period_s"])
    n_steps = int(round(float(opt.days) * 86400.0 / dt))
    tmp = None
    if opt.bag:
        bag = Path(opt.bag)
        if bag.exists():
            raise MagsatError(f"--bag: {bag} exists (give a new directory)")
    else:
        tmp = tempfile.mkdtemp(prefix="magsat_soak_")
        bag = Path(tmp) / "bag"
    prog = _SimClock()
    samples: list[tuple[float, float, dict[str, int]]] = []       # (wall s, sim s, {name: rss kB})
    done = threading.Event()
    me = os.getpid()

    def sampler() -> None:
        t0 = time.monotonic()
        while not done.is_set():
            row: dict[str, int] = {}
            for pid, name in child_processes(me).items():
                r = rss_kb(pid)
                if r is not None:
                    row[name] = max(row.get(name, 0), r)
            r = rss_kb(me)
            if r is not None:
                row["launcher"] = r
            samples.append((time.monotonic() - t0, prog.t_s if prog.step > 0 else -1.0, row))
            done.wait(opt.sample_period_s)

    th = threading.Thread(target=sampler, daemon=True)
    th.start()
    t_wall0 = time.monotonic()
    try:
        res = launch(LaunchOptions(days=opt.days, lockstep=True, record=str(bag), config=opt.config,
                                   domain=opt.domain, progress=opt.progress, on_record=prog.on_record))
    finally:
        done.set()
        th.join(5.0)
    wall_s = time.monotonic() - t_wall0
    try:
        info = bag_info(bag)
        dig = bag_digest(bag, exclude=())["topics"] if info["message_count"] else {}
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)

    t_end = float(res.sim_time_s)
    win = min(float(opt.window_s), t_end / 2.0)
    names = sorted({n for _w, _t, row in samples for n in row})
    mem: dict[str, dict[str, Any]] = {}
    for n in names:
        allv = [row[n] for _w, _t, row in samples if n in row]
        first = [row[n] for _w, t, row in samples if n in row and 0.0 <= t <= win]
        last = [row[n] for _w, t, row in samples if n in row and t >= t_end - win and t >= 0.0]
        mem[n] = {"peak_rss_kB": max(allv), "first_window_peak_kB": max(first) if first else None,
                  "last_window_peak_kB": max(last) if last else None,
                  "growth_kB": (max(last) - max(first)) if first and last else None,
                  "samples": len(allv)}
    counts = {t["name"]: t["count"] for t in info["topics"]}
    missed = {t["name"]: int(t.get("missed_before_subscribe") or 0) + int(t.get("lost") or 0) for t in info["topics"]}
    pred = predicted_counts(res.steps, int(params["telemetry_every_n_steps"]))
    topics = {}
    for name in sorted(set(counts) | set(pred)):
        rep = int(dig.get(name, {}).get("repeats", 0))
        row = {"recorded": int(counts.get(name, 0)) - rep, "predicted": pred.get(name), "resent": rep,
               "in_bag": int(counts.get(name, 0))}
        row["match"] = None if row["predicted"] is None else row["recorded"] == row["predicted"]
        row["missed_or_lost"] = missed.get(name, 0)        # the recorder's own count of what it did not get
        row["accounted"] = None if row["predicted"] is None else \
            row["recorded"] + row["missed_or_lost"] == row["predicted"]
        topics[name] = row
    rec = info.get("recorder") or {}
    return {
        "code": res.code, "message": res.message, "days": float(opt.days), "steps": res.steps,
        "steps_expected": n_steps, "sim_time_s": t_end, "wall_s": wall_s, "run_wall_s": res.run_wall_s,
        "window_s": win, "sample_period_s": float(opt.sample_period_s), "n_samples": len(samples),
        "memory": mem, "peak_rss_kB_total": max((sum(r.values()) for _w, _t, r in samples), default=0),
        "topics": topics, "all_predicted_match": all(r["match"] for r in topics.values() if r["match"] is not None),
        "all_accounted": all(r["accounted"] for r in topics.values() if r["accounted"] is not None),
        "bag_complete": all(f["complete"] for f in info["files"]) and not info["truncated"],
        "bag_message_count": info["message_count"], "recorder_lost": rec.get("lost"),
        "bag": None if tmp is not None else str(bag),
    }


def format_soak(r: dict[str, Any]) -> str:
    lines = [f"soak: {r['message']} ({r['steps']:,} of {r['steps_expected']:,} steps, {r['days']:g} d), wall "
             f"{r['wall_s']:.0f} s (stepping {r['run_wall_s']:.0f} s)",
             f"memory (VmRSS kB; window = first / last {r['window_s']:.0f} s of simulated time):",
             f"  {'process':12s} {'peak':>9s} {'first':>9s} {'last':>9s} {'growth':>8s}"]
    for n, m in r["memory"].items():
        f = lambda v: "-" if v is None else f"{v:,}"  # noqa: E731
        lines.append(f"  {n:12s} {m['peak_rss_kB']:>9,} {f(m['first_window_peak_kB']):>9s} "
                     f"{f(m['last_window_peak_kB']):>9s} {f(m['growth_kB']):>8s}")
    lines.append(f"  all processes together, peak: {r['peak_rss_kB_total']:,} kB")
    lines.append(f"messages: bag {r['bag_message_count']:,}, recorder lost {r['recorder_lost']}, bag complete "
                 f"{r['bag_complete']}; per topic distinct recorded / predicted:")
    for n, t in r["topics"].items():
        p = "(wall-timed, no prediction)" if t["predicted"] is None else \
            f"/ {t['predicted']:,} {'ok' if t['match'] else 'MISMATCH'}" + \
            (f" (+{t['resent']} lockstep re-sends)" if t["resent"] else "") + \
            (f" (recorder: {t['missed_or_lost']} missed/lost)" if t["missed_or_lost"] else "")
        lines.append(f"  {n:40s} {t['recorded']:>9,} {p}")
    return "\n".join(lines)
