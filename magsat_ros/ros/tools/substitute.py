"""Flight-software substitution: ``magsat-replay BAG --substitute fsw [--param KEY=VALUE ...] [--json]``.

The recorded sensor and ground-command streams drive a live fsw node; its actuator outputs are compared with
the ones in the bag. This regression-tests flight logic against recorded flight data.

1. A fresh fsw process (``magsat_ros.ros.nodes.fsw``) starts with the parameter file and the ``--param``
   overrides (``-p key:=value``), e.g. a changed control gain.
2. Its interface is read from the graph, not assumed: the topics it subscribes to that are in the bag are the
   *inputs* (replayed), the topics it publishes that are in the bag are the *outputs* (compared);
   ``/rosout`` and ``/parameter_events`` are ignored. Only the reliable outputs (the actuator commands) are
   compared; best-effort ones (the status stream, also sent on wall-clock ticks) are listed as not compared.
3. Causal replay: inputs and recorded outputs are walked step by step (``_causal_key``: header stamps, inputs
   before outputs, unstamped ground commands after the outputs of the step they were received in); at each
   recorded output the replay waits (``bag_replay_match_timeout_s``, else "fsw
   silent") until the live fsw has published its twin, so every input reaches the fsw in the same position
   relative to its outputs as in the recording, at the fsw's own pace (``--rate`` does not apply). Inputs not
   answered within ``lockstep_retry_s`` are re-sent, as the plant does (best-effort samples can drop). After a
   reliable non-clock input (a ground command) it lets ``bag_substitute_command_settle_s`` pass, since the fsw
   serves commands and sensor streams from different queues.
4. Comparison, message i live against message i recorded, per output topic, after collapsing repeats (a message
   equal byte for byte to the previous one on its topic: a re-sent step answered from the fsw's cache; their
   number depends on wall-clock timing): identical bytes count as equal;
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
from typing import Any

import numpy as np

from ...bag.load import flatten_message, typestore_for
from ...bag.reader import BagReader, TopicMeta
from ...core.errors import MagsatError
from ...core.params import Params, default_config_path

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
                    # NaN marks "no value" in some channels (JointState): NaN on both sides is equal, NaN on
                    # one side only is a divergence; the statistics use the finite differences
                    na, nb = np.isnan(va), np.isnan(vb)
                    d = np.where(na | nb, 0.0, np.abs(vb - va))
                    dmax = float(d.max()) if d.size else 0.0
                    ch.count += 1
                    ch.sum_sq += float((d ** 2).mean()) if d.size else 0.0
                    ch.max_abs_diff = max(ch.max_abs_diff, dmax)
                    bad = dmax > tolerance or bool((na ^ nb).any())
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
    cmd = [sys.executable, "-m", "magsat_ros.ros.nodes.fsw", "--ros-args", "--params-file", params_file]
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

    from ..runtime.interface import message_class
    from ..runtime.qos import qos_from_offered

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
        iface = _discover(node, node_name, reader, fsw, float(params["graph_wait_s"]))
        pubs = {t: node.create_publisher(message_class(reader.topics[t].type), t, qos_from_offered(reader.topics[t]))
                for t in iface.inputs}
        # compared: the fsw's reliable outputs (actuator commands). Best-effort outputs (status) are sent on wall-clock
        # ticks as well as on steps, so their count is not a function of the inputs: listed, not compared.
        not_compared = []
        for t in list(iface.outputs):
            offered = [i.qos_profile for i in node.get_publishers_info_by_topic(t) if i.node_name == node_name]
            if not offered or any(q.reliability != ReliabilityPolicy.RELIABLE for q in offered):
                iface.outputs.remove(t)
                not_compared.append(t)
        if not iface.outputs:
            raise SubstitutionError(f"the fsw node has no reliable output in the bag (best effort only: {not_compared})")
        live: dict[str, list[bytes]] = {t: [] for t in iface.outputs}
        subs = []
        for t in iface.outputs:
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000, reliability=ReliabilityPolicy.RELIABLE)
            subs.append(node.create_subscription(message_class(reader.topics[t].type), t,
                                                 lambda data, t=t: _append_new(live[t], data), qos, raw=True))
        command_inputs = {t for t in iface.inputs if t != "/clock" and
                          qos_from_offered(reader.topics[t]).reliability == ReliabilityPolicy.RELIABLE}
        _wait_matched(node, executor, pubs, subs, timeout_s, fsw)
        recorded: dict[str, list[tuple[int, bytes]]] = {t: [] for t in iface.outputs}
        settle_s = float(params["bag_substitute_command_settle_s"])
        retry_s = float(params["lockstep_retry_s"])
        steps = 0
        pending: list[tuple[Any, bytes]] = []   # inputs sent since the last awaited output (re-sent on a retry)
        key = _causal_key(reader, iface)
        for m in _sorted_window(reader.messages(iface.inputs + iface.outputs), key):
            if m.topic in recorded:
                # a recorded output: everything before it in the recording has been sent; wait for the live twin.
                # Repeats (the same bytes again: the fsw answering a re-sent step from its cache) count once, on
                # both sides, since how many re-sends a run makes depends on wall-clock timing.
                rec_t = recorded[m.topic]
                if rec_t and rec_t[-1][1] == m.data:
                    continue
                rec_t.append((m.log_time_ns, m.data))
                _wait_outputs(executor, live, recorded, {m.topic}, timeout_s, m.log_time_ns, fsw, pending, retry_s)
                pending = []
                steps += 1
                continue
            pubs[m.topic].publish(m.data)
            pending.append((pubs[m.topic], m.data))
            if m.topic in command_inputs:
                # a ground command: let the fsw take it before the next sensor samples (it serves commands and
                # sensor streams from different queues)
                t_settle = time.monotonic() + settle_s
                while time.monotonic() < t_settle:
                    executor.spin_once(timeout_sec=0.01)
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:   # late best-effort outputs
            executor.spin_once(timeout_sec=0.02)
        report = compare_outputs({t: reader.topics[t] for t in iface.outputs}, recorded, live,
                                 float(params["bag_substitute_tolerance"]))
        report.update({"bag": str(reader.path), "inputs": iface.inputs, "outputs": iface.outputs, "steps": steps,
                       "not_compared": not_compared, "overrides": overrides})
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


def _discover(node: Any, name: str, reader: BagReader, fsw: subprocess.Popen[str], wait_s: float) -> _Interface:
    """The fsw node's subscriptions and publications that are in the bag.

    The node appears on the graph before it has created its own endpoints (it builds its tables first), so
    the interface counts once it has at least one input and one output in the bag and has not changed for 0.5 s;
    ``wait_s`` (``graph_wait_s``) bounds the wait.
    """
    t_end = time.monotonic() + wait_s
    last: tuple[tuple[str, ...], tuple[str, ...]] | None = None
    stable_since = 0.0
    subs: tuple[str, ...] = ()
    pubs: tuple[str, ...] = ()
    while time.monotonic() < t_end:
        _check_alive(fsw)
        found = [ns for n, ns in node.get_node_names_and_namespaces() if n == name]
        if found:
            subs = tuple(sorted(t for t, _ in node.get_subscriber_names_and_types_by_node(name, found[0])))
            pubs = tuple(sorted(t for t, _ in node.get_publisher_names_and_types_by_node(name, found[0])))
            inputs = [t for t in subs if t in reader.topics and t not in IGNORED_TOPICS and t != "/clock"]
            outputs = [t for t in pubs if t in reader.topics and t not in IGNORED_TOPICS]
            if (subs, pubs) != last:
                last, stable_since = (subs, pubs), time.monotonic()
            elif inputs and outputs and time.monotonic() - stable_since > 0.5:
                return _Interface([t for t in subs if t in reader.topics and t not in IGNORED_TOPICS], outputs)
        time.sleep(0.1)
    raise SubstitutionError(f"the bag has no input and output of a node named {name!r} within {wait_s:.0f} s "
                            f"(it subscribes {list(subs)}, publishes {list(pubs)}; bag topics {sorted(reader.topics)})")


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


def _causal_key(reader: BagReader, iface: _Interface) -> Any:
    """Order of the substitution: by step, from the messages' own header stamps, not by reception.

    Receive stamps taken by different middleware readers are not causally consistent at the millisecond scale
    (a recorded actuator command can carry an earlier receive stamp than one of the samples it answers), but
    every lockstep message carries its step in ``header.stamp``. Key: ``(t_ns, rank, receive time)`` with
    t_ns = the stamp (``/clock``: its value) and rank 0 /clock, 1 input, 2 output; a message without a header
    (a ground command) gets its log time and rank 3: after the outputs of the step during which it was
    received, before the inputs of the next step.
    """
    store = typestore_for([reader.topics[t] for t in iface.inputs + iface.outputs])
    outputs = set(iface.outputs)
    stamped = {}
    for t in iface.inputs + iface.outputs:
        names = [f for f, _d in store.fielddefs[reader.topics[t].type][1]]
        stamped[t] = "clock" if t == "/clock" and "clock" in names else ("header" if "header" in names else "")

    def key(m: Any) -> tuple[int, int, int]:
        kind = stamped[m.topic]
        if kind:
            msg = store.deserialize_cdr(m.data, reader.topics[m.topic].type)
            st = msg.clock if kind == "clock" else msg.header.stamp
            rank = 0 if kind == "clock" else (2 if m.topic in outputs else 1)
            return (int(st.sec) * 1_000_000_000 + int(st.nanosec), rank, m.receive_time_ns)
        return (m.log_time_ns, 3, m.receive_time_ns)

    return key


def _sorted_window(messages: Any, key: Any, window: int = 20000) -> Any:
    """Messages sorted by ``key`` with a bounded reorder buffer (stamps stay within a few steps of file order)."""
    import heapq

    heap: list[Any] = []
    for i, m in enumerate(messages):
        heapq.heappush(heap, (key(m), i, m))
        if len(heap) > window:
            yield heapq.heappop(heap)[2]
    while heap:
        yield heapq.heappop(heap)[2]


def _append_new(out: list[bytes], data: bytes) -> None:
    """Append unless it repeats the previous message byte for byte."""
    if not out or out[-1] != data:
        out.append(data)


def _wait_outputs(executor: Any, live: dict[str, list[bytes]], recorded: dict[str, list[tuple[int, bytes]]],
                  topics: set[str], timeout_s: float, t_ns: int, fsw: subprocess.Popen[str],
                  pending: list[tuple[Any, bytes]], retry_s: float) -> None:
    """Spin until the live fsw has as many outputs on ``topics`` as the bag up to now.

    The fsw's sensor inputs are best effort, so a sample can drop: like the plant in lockstep, the inputs sent
    since the last output are re-sent every ``retry_s`` (the fsw answers a repeated step from its cache).
    """
    t0 = time.monotonic()
    t_end = t0 + timeout_s
    t_retry = t0 + retry_s
    while any(len(live[t]) < len(recorded[t]) for t in topics):
        now = time.monotonic()
        if now > t_end:
            short = {t: (len(live[t]), len(recorded[t])) for t in topics if len(live[t]) < len(recorded[t])}
            raise SubstitutionError(f"the fsw node fell silent at log time {t_ns / 1e9:.3f} s "
                                    f"(live/recorded outputs: {short})")
        if now > t_retry:
            t_retry = now + retry_s
            for pub, data in pending:
                pub.publish(data)
        _check_alive(fsw)
        executor.spin_once(timeout_sec=0.005)


def format_report(r: dict[str, Any]) -> str:
    lines = [f"substitution of fsw on {r['bag']}: {r['steps']} outputs awaited; inputs {', '.join(r['inputs'])}; "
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

    if not Path(args.bag).exists():
        BagReader(args.bag)   # raises the one-line NotABagError
    from ...core.params import parse_overrides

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
