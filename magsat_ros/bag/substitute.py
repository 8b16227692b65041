"""Flight-software substitution: ``magsat-replay BAG --substitute fsw [--param KEY=VALUE ...] [--json]``.

The recorded sensor and ground-command streams drive a live fsw node; its actuator outputs are compared with
the ones in the bag. This regression-tests flight logic against recorded flight data.

1. A fresh fsw process (``magsat_ros.nodes.fsw``) starts with the parameter file and the ``--param``
   overrides (``-p key:=value``), e.g. a changed control gain.
2. Its interface is read from the graph, not assumed: the topics it subscribes to that are in the bag are the
   *inputs* (replayed), the topics it publishes that are in the bag are the *outputs* (compared);
   ``/rosout`` and ``/parameter_events`` are ignored.
3. Lockstep replay: inputs go out in log-time order (see replay.ordered); before the inputs of a new log time,
   the replay waits until the live fsw has published as many messages on every reliable output as the bag
   holds up to the previous log time (``bag_replay_match_timeout_s``, else "fsw silent"), so the fsw sees the
   recorded sequence at its own pace (``--rate`` does not apply).
4. Comparison, message i live against message i recorded, per output topic: identical bytes count as equal;
   otherwise both are decoded with the bag's stored definitions and every field is compared. A numeric field
   differing by more than ``bag_substitute_tolerance`` (or any other field that differs) is a divergence.
   Reported: the first divergence (log time, topic, field, index, recorded and live values) and per channel
   (``topic/field``) the count, max |difference| and RMS difference, plus message counts per topic.

``compare_outputs`` is ROS-free; ``substitute_fsw`` imports rclpy when called (the ``magsat_ros.bag`` package
itself never imports ROS). Exit status: 0 no divergence, 1 divergence, 2 bad input, 3 the fsw node did not come up or fell silent.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .load import flatten_message, typestore_for
from .reader import BagReader, TopicMeta
from ..core.errors import MagsatError
from ..core.params import Params, default_config_path

__all__ = ["compare_outputs", "substitute_fsw", "run_substitution", "SubstitutionError", "IGNORED_TOPICS"]

IGNORED_TOPICS = frozenset({"/rosout", "/parameter_events"})


class SubstitutionError(MagsatError):
    """The substituted node did not start, did not expose its interface, or fell silent."""


@dataclass
class ChannelStats:
    count: int = 0
    max_abs_diff: float = 0.0
    sum_sq: float = 0.0
    mismatches: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {"count": self.count, "max_abs_diff": self.max_abs_diff,
                "rms_diff": math.sqrt(self.sum_sq / self.count) if self.count else 0.0, "mismatches": self.mismatches}


def _numeric(v: Any) -> np.ndarray | None:
    if isinstance(v, bool):
        return np.array([float(v)])
    if isinstance(v, (int, float, np.integer, np.floating)):
        return np.array([float(v)])
    if isinstance(v, np.ndarray) and v.dtype.kind in "biuf":
        return v.astype(float).ravel()
    return None


def compare_outputs(metas: dict[str, TopicMeta], recorded: dict[str, list[tuple[int, bytes]]],
                    live: dict[str, list[bytes]], tolerance: float) -> dict[str, Any]:
    """Compare live against recorded messages per topic (see the module docstring). Pure; no ROS."""
    store = typestore_for(metas.values())
    channels: dict[str, ChannelStats] = {}
    first: dict[str, Any] | None = None
    counts: dict[str, dict[str, int]] = {}
    identical = 0
    for topic in sorted(recorded):
        rec, got = recorded[topic], live.get(topic, [])
        counts[topic] = {"recorded": len(rec), "live": len(got)}
        typ = metas[topic].type
        for i, ((t_ns, a), b) in enumerate(zip(rec, got)):
            if a == b:
                identical += 1
                continue
            fa = flatten_message(store.deserialize_cdr(a, typ), store)
            fb = flatten_message(store.deserialize_cdr(b, typ), store)
            for key in fa:
                ch = channels.setdefault(f"{topic}/{key}", ChannelStats())
                va, vb = _numeric(fa[key]), _numeric(fb[key])
                if va is not None and vb is not None and va.shape == vb.shape:
                    d = np.abs(vb - va)
                    dmax = float(d.max()) if d.size else 0.0
                    ch.count += 1
                    ch.sum_sq += float((d ** 2).mean()) if d.size else 0.0
                    ch.max_abs_diff = max(ch.max_abs_diff, dmax)
                    bad = dmax > tolerance
                else:
                    bad = _plain(fa[key]) != _plain(fb[key])
                    ch.count += 1
                if bad:
                    ch.mismatches += 1
                    if first is None or t_ns < first["log_time_ns"]:
                        first = {"log_time_ns": t_ns, "t_s": t_ns / 1e9, "topic": topic, "field": key, "index": i,
                                 "recorded": _plain(fa[key]), "live": _plain(fb[key])}
    count_mismatch = {t: c for t, c in counts.items() if c["recorded"] != c["live"]}
    return {"diverged": first is not None or bool(count_mismatch), "first_divergence": first,
            "identical_messages": identical, "counts": counts, "count_mismatch": count_mismatch,
            "channels": {k: v.as_dict() for k, v in sorted(channels.items())}, "tolerance": tolerance}


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.integer, np.floating)):
        return v.item()
    if hasattr(v, "__msgtype__"):
        return repr(v)
    if isinstance(v, list):
        return [_plain(x) for x in v]
    return v


# ---------------------------------------------------------------------- live part (ROS)
@dataclass
class _Interface:
    inputs: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)


def _fsw_command(params_file: str, overrides: dict[str, Any]) -> list[str]:
    cmd = [sys.executable, "-m", "magsat_ros.nodes.fsw", "--ros-args", "--params-file", params_file]
    for k, v in overrides.items():
        cmd += ["-p", f"{k}:={json.dumps(v) if not isinstance(v, str) else v}"]
    return cmd


def substitute_fsw(bag: str, params: Params, overrides: dict[str, Any], params_file: str | None = None,
                   node_name: str = "fsw", env: dict[str, str] | None = None) -> dict[str, Any]:
    """Run the substitution (see the module docstring); returns the comparison report plus the interface."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from ..nodes.recorder import message_class
    from ..nodes.replay import ordered, qos_from_offered

    reader = BagReader(bag)
    timeout_s = float(params["bag_replay_match_timeout_s"])
    fsw = subprocess.Popen(_fsw_command(params_file or str(default_config_path()), overrides),
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                           env=env if env is not None else dict(os.environ))
    own_context = not rclpy.ok()
    if own_context:
        rclpy.init()
    node = Node("substitute_replay")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        iface = _discover(node, node_name, reader, fsw, timeout_s)
        pubs = {t: node.create_publisher(message_class(reader.topics[t].type), t, qos_from_offered(reader.topics[t]))
                for t in iface.inputs}
        live: dict[str, list[bytes]] = {t: [] for t in iface.outputs}
        reliable_out = set()
        subs = []
        for t in iface.outputs:
            offered = [i.qos_profile for i in node.get_publishers_info_by_topic(t) if i.node_name == node_name]
            rel = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
            if rel:
                reliable_out.add(t)
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                             reliability=ReliabilityPolicy.RELIABLE if rel else ReliabilityPolicy.BEST_EFFORT)
            subs.append(node.create_subscription(message_class(reader.topics[t].type), t,
                                                 lambda data, t=t: live[t].append(data), qos, raw=True))
        _wait_matched(node, executor, pubs, subs, timeout_s, fsw)
        recorded: dict[str, list[tuple[int, bytes]]] = {t: [] for t in iface.outputs}
        group_t: int | None = None
        steps = 0
        for m in ordered(reader.messages(iface.inputs + iface.outputs)):
            if m.topic in recorded:
                recorded[m.topic].append((m.log_time_ns, m.data))
                continue
            if group_t is not None and m.log_time_ns != group_t:
                _wait_outputs(executor, live, recorded, reliable_out, timeout_s, group_t, fsw)
                steps += 1
            group_t = m.log_time_ns
            pubs[m.topic].publish(m.data)
        if group_t is not None:
            _wait_outputs(executor, live, recorded, reliable_out, timeout_s, group_t, fsw)
            steps += 1
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:   # late best-effort outputs
            executor.spin_once(timeout_sec=0.02)
        report = compare_outputs({t: reader.topics[t] for t in iface.outputs}, recorded, live,
                                 float(params["bag_substitute_tolerance"]))
        report.update({"bag": str(reader.path), "inputs": iface.inputs, "outputs": iface.outputs, "steps": steps,
                       "overrides": overrides})
        return report
    finally:
        executor.remove_node(node)
        node.destroy_node()
        if own_context and rclpy.ok():
            rclpy.shutdown()
        if fsw.poll() is None:
            fsw.terminate()
            try:
                fsw.wait(10)
            except subprocess.TimeoutExpired:
                fsw.kill()
                fsw.wait()


def _check_alive(fsw: subprocess.Popen[str]) -> None:
    if fsw.poll() is not None:
        err = (fsw.stderr.read() if fsw.stderr else "").strip().splitlines()
        raise SubstitutionError(f"the fsw node exited with status {fsw.returncode}: {err[-1] if err else 'no output'}")


def _discover(node: Any, name: str, reader: BagReader, fsw: subprocess.Popen[str], timeout_s: float) -> _Interface:
    """The fsw node's subscriptions and publications that are in the bag (stable for 0.5 s)."""
    t_end = time.monotonic() + max(timeout_s, 20.0)
    last: tuple[tuple[str, ...], tuple[str, ...]] | None = None
    stable_since = 0.0
    while time.monotonic() < t_end:
        _check_alive(fsw)
        found = [ns for n, ns in node.get_node_names_and_namespaces() if n == name]
        if found:
            subs = tuple(sorted(t for t, _ in node.get_subscriber_names_and_types_by_node(name, found[0])))
            pubs = tuple(sorted(t for t, _ in node.get_publisher_names_and_types_by_node(name, found[0])))
            if (subs, pubs) != last:
                last, stable_since = (subs, pubs), time.monotonic()
            elif time.monotonic() - stable_since > 0.5 and subs:
                inputs = [t for t in subs if t in reader.topics and t not in IGNORED_TOPICS]
                outputs = [t for t in pubs if t in reader.topics and t not in IGNORED_TOPICS]
                if not inputs or not outputs:
                    raise SubstitutionError(
                        f"the bag has none of the fsw node's {'inputs' if not inputs else 'outputs'} "
                        f"(fsw subscribes {list(subs)}, publishes {list(pubs)}; bag topics {sorted(reader.topics)})")
                return _Interface(inputs, outputs)
        time.sleep(0.1)
    raise SubstitutionError(f"no node named {name!r} appeared on the graph within {max(timeout_s, 20.0):.0f} s")


def _wait_matched(node: Any, executor: Any, pubs: dict[str, Any], subs: list[Any], timeout_s: float,
                  fsw: subprocess.Popen[str]) -> None:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        _check_alive(fsw)
        if all(p.get_subscription_count() > 0 for p in pubs.values()) and all(s.get_publisher_count() > 0 for s in subs):
            time.sleep(0.2)
            return
        executor.spin_once(timeout_sec=0.05)
    missing = [t for t, p in pubs.items() if p.get_subscription_count() == 0]
    raise SubstitutionError(f"the fsw node did not subscribe to {missing} within {timeout_s} s")


def _wait_outputs(executor: Any, live: dict[str, list[bytes]], recorded: dict[str, list[tuple[int, bytes]]],
                  reliable: set[str], timeout_s: float, t_ns: int, fsw: subprocess.Popen[str]) -> None:
    """Spin until the live fsw has as many reliable outputs as the bag up to now."""
    t_end = time.monotonic() + timeout_s
    while any(len(live[t]) < len(recorded[t]) for t in reliable):
        if time.monotonic() > t_end:
            short = {t: (len(live[t]), len(recorded[t])) for t in reliable if len(live[t]) < len(recorded[t])}
            raise SubstitutionError(f"the fsw node fell silent at log time {t_ns / 1e9:.3f} s "
                                    f"(live/recorded outputs: {short})")
        _check_alive(fsw)
        executor.spin_once(timeout_sec=0.01)
    executor.spin_once(timeout_sec=0.0)


def format_report(r: dict[str, Any]) -> str:
    lines = [f"substitution of fsw on {r['bag']}: {r['steps']} input steps replayed; inputs {', '.join(r['inputs'])}; "
             f"outputs {', '.join(r['outputs'])}"]
    if r["overrides"]:
        lines.append("overrides: " + ", ".join(f"{k}={v}" for k, v in r["overrides"].items()))
    for t, c in r["counts"].items():
        lines.append(f"  {t}: recorded {c['recorded']}, live {c['live']}")
    if not r["diverged"]:
        lines.append(f"NO DIVERGENCE: {r['identical_messages']} output messages identical (tolerance {r['tolerance']})")
    else:
        f = r["first_divergence"]
        if f:
            lines.append(f"FIRST DIVERGENCE at t = {f['t_s']:.3f} s: {f['topic']} {f['field']} (message {f['index']}): "
                         f"recorded {f['recorded']}, live {f['live']}")
        if r["count_mismatch"]:
            lines.append(f"message counts differ: {r['count_mismatch']}")
        lines.append("per channel (max |diff|, rms diff, mismatching messages):")
        for k, c in r["channels"].items():
            if c["mismatches"] or c["max_abs_diff"] > 0:
                lines.append(f"  {k}: {c['max_abs_diff']:.6g}, {c['rms_diff']:.6g}, {c['mismatches']}/{c['count']}")
    return "\n".join(lines)


def run_substitution(args: Any, params: Params) -> int:
    """CLI entry used by replay.py for ``--substitute fsw``."""
    from ..nodes.recorder import parse_overrides

    if not Path(args.bag).exists():
        BagReader(args.bag)   # raises the one-line NotABagError
    overrides = parse_overrides(args.param)
    try:
        report = substitute_fsw(args.bag, params, overrides, params_file=args.params)
    except SubstitutionError as exc:
        sys.stderr.write(f"replay: {exc}\n")
        return 3
    if args.json:
        print(json.dumps(report, indent=2, default=str), flush=True)
    else:
        print(format_report(report), flush=True)
    return 1 if report["diverged"] else 0
