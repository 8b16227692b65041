"""`recorder` node: records every topic of the graph, any type, into a rosbag2 MCAP bag (see bag/writer.py).

``ros2 run magsat_ros recorder BAG`` / ``magsat-recorder BAG [--topics RE] [--exclude RE] [--clock sim|wall]``

* Discovery: every ``bag_discovery_period_s`` the node lists the graph's topics and subscribes to each new one
  that has a publisher (late joiners included; hidden topics, a path component starting with ``_``, are
  skipped as rosbag2 does). Subscriptions are raw (``raw=True``): the CDR bytes go to the bag untouched, never
  deserialized. Only ``/clock`` is decoded, to know the simulation time.
* QoS: the subscription adapts to the publishers' offered QoS (``get_publishers_info_by_topic``): reliable only
  if every publisher is reliable, transient-local only if every publisher is, KEEP_LAST depth
  ``bag_subscription_depth``. The offered profiles go to the bag (rosbag2's ``offered_qos_profiles``).
* Times: MCAP ``log_time`` = simulation time at reception (``--clock sim``, default): the value of the latest
  ``/clock`` message whose middleware receive timestamp precedes the message's own (0 before the first
  ``/clock``), so the order in which samples become takeable does not matter (a message is held until /clock
  has caught up with it, at most ``bag_clock_settle_s``); or the wall receive time
  (``--clock wall``). ``publish_time`` = the middleware's wall-clock receive time (ns since the Unix epoch);
  ``sequence`` = the publisher's sequence number (mod 2**32).
* Counters, per topic: ``received`` (taken from the middleware), ``written`` (appended to the bag),
  ``lost_seq_gaps`` (gaps in the publisher sequence numbers after the first message; measurable only on a
  topic with a single publisher, since the sequence is per publisher: once a second one shows up, in the graph
  or as a sequence that goes back, ``seq_checked`` turns false and the gap count is dropped), ``missed_before_subscribe`` (first
  sequence number - 1: published before the recorder matched), ``lost_rmw_events`` (the middleware's
  message-lost events). ``lost = max(lost_seq_gaps, lost_rmw_events)``. They are stored in the bag
  (metadata.yaml ``custom_data['magsat_recorder']`` as JSON and an MCAP metadata record of that name).
* Shutdown: SIGINT or SIGTERM finalizes the bag (last chunk, summary, metadata.yaml). After SIGKILL the bag
  loses at most the chunk being filled (chunks close at ``bag_chunk_size_bytes`` or every ``bag_flush_period_s``).
* Decimation (``bag_decimate_period_s`` > 0, the mission's long recordings): of each stream the interface table
  sends every step or every ``telemetry_every_n_steps`` (``DECIMATED_TOPICS``: /clock, truth, sensors, actuator
  commands, environment and torque telemetry), only the first message of each window of that many sim seconds
  is written, by the message's own stamp (the log time where it has none), so a re-sent step never counts twice
  and a resumed run writes the same messages; events, statuses and ground commands are written as they come.
  ``received`` counts every message taken, ``written`` those kept.
* Readiness: after the first discovery pass it prints ``recorder ready`` on stdout (the launcher waits for it).
* ``--foxglove HOST:PORT [--foxglove-commands]``: hosts the Foxglove bridge (``foxglove_bridge.hosted``) and hands
  it every message it takes, before the message's log time is settled (the bridge's time is the latest
  ``/clock`` taken); ``magsat launch --record BAG --foxglove`` does this.

Throughput: the loop drains every subscription's queue with ``take_message`` (``/clock`` first), then sleeps
``bag_batch_period_s`` so the next batch accumulates in the middleware queues; only when every queue is empty
does it block in the executor. The per-wake-up overhead is paid once per batch, not once per message
(``magsat bench bag``).
"""
from __future__ import annotations

import argparse
import bisect
import collections
import json
import re
import signal
import struct
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Sequence

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions

from ...bag.errors import BagError, BagExistsError
from ...bag.writer import BagWriter, TopicInfo
from ...core.errors import MagsatError
from ..runtime.interface import NOT_RECORDED, PER_STEP_TOPICS, STATUS_TOPIC, message_class
from ..runtime.qos import qos_to_dict
from .recorder_process import (expect_specs, expect_specs_from_bag, expect_specs_from_interface,  # noqa: F401
                               start_recorder, stop_recorder)
from ...core.params import Params, load_params, parse_overrides

__all__ = ["Recorder", "TopicCounters", "DECIMATED_TOPICS", "main", "build_parser", "parse_expect",
           "start_recorder", "stop_recorder", "expect_specs",
           "expect_specs_from_bag", "expect_specs_from_interface"]

STATS_KEY = "magsat_recorder"


DECIMATED_TOPICS = PER_STEP_TOPICS
# types whose CDR starts with a time (Header.stamp or Clock.clock): int32 sec, uint32 nanosec after the 4-byte
# encapsulation
_STAMPED_TYPES = frozenset({"rosgraph_msgs/msg/Clock", "nav_msgs/msg/Odometry", "sensor_msgs/msg/JointState",
                            "geometry_msgs/msg/Vector3Stamped", "geometry_msgs/msg/WrenchStamped",
                            "sensor_msgs/msg/MagneticField", "sensor_msgs/msg/Imu",
                            "diagnostic_msgs/msg/DiagnosticArray"})


_CLOCK_LE = struct.Struct("<iI")
# latched (reliable, transient local, last sample): a plant that subscribes later still gets the current counts
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass
class TopicCounters:
    """Per-topic counters (see the module docstring for what each one measures)."""

    type: str
    publishers: int = 0
    received: int = 0
    written: int = 0
    lost_seq_gaps: int = 0
    missed_before_subscribe: int = 0
    lost_rmw_events: int = 0
    seq_checked: bool = True     # False once the topic had more than one publisher
    first_seq: int = -1
    last_seq: int = -1

    @property
    def lost(self) -> int:
        return max(self.lost_seq_gaps, self.lost_rmw_events)


class Recorder(Node):
    """Records the graph's topics into ``bag_path`` (thin: discovery + raw takes; the bag is bag/writer.py)."""

    def __init__(self, bag_path: str, params: Params, *, include: str | None = None, exclude: str | None = None,
                 clock: str = "sim", node_name: str = "recorder") -> None:
        super().__init__(node_name)
        if clock not in ("sim", "wall"):
            raise MagsatError(f"--clock {clock!r}: choose sim or wall")
        self.params = params
        self.clock_mode = clock
        self.include = re.compile(include) if include else None
        self.exclude = re.compile(exclude) if exclude else None
        self.writer = BagWriter(bag_path, chunk_size_bytes=int(params["bag_chunk_size_bytes"]))
        self.depth = int(params["bag_subscription_depth"])
        self.counters: dict[str, TopicCounters] = {}
        self._topics: dict[str, TopicInfo] = {}
        self._subs: dict[str, Any] = {}
        self._skipped: dict[str, str] = {}
        self._clock_recv: list[int] = []      # middleware receive times (ns) of the /clock messages
        self._clock_sim: list[int] = []       # their simulation times (ns)
        self._clock_holder: dict[str, Any] | None = None
        self._drains: list[Any] = []           # one queue-draining function per subscription
        self.tap: Any = None                   # hosted Foxglove bridge: tap(topic, type, cdr, sim time ns)
        self._cpu_first: float | None = None   # process CPU time at the first message (benchmarks)
        # readiness for lockstep graphs: per recorded topic, how many publishers this recorder's subscription has
        # matched (reader side), on a latched topic the plant waits on before its first step
        self.pub_status = self.create_publisher(DiagnosticArray, STATUS_TOPIC, STATUS_QOS)
        self._matched_sent: dict[str, int] | None = None
        self._matched_next = 0.0
        self._pending: collections.deque[Any] = collections.deque()   # messages waiting for /clock to catch up
        self._clock_settle_s = float(params["bag_clock_settle_s"])
        self.batch_period_s = float(params["bag_batch_period_s"])
        self._last_flush = time.monotonic()
        self._last_discovery = 0.0
        # decimation: window length (ns; 0 = off) and, per decimated topic, the last window written
        self.decimate_ns = int(round(float(params["bag_decimate_period_s"]) * 1e9))
        self.decimate_window: dict[str, int] = {}

    # ------------------------------------------------------------------ discovery
    def _wanted(self, name: str) -> bool:
        if any(part.startswith("_") for part in name.split("/") if part):
            return False
        if name in NOT_RECORDED:        # its own readiness report, the nodes' statistics: not graph traffic
            return False
        if self.include is not None and not self.include.search(name):
            return False
        if self.exclude is not None and self.exclude.search(name):
            return False
        return True

    def discover(self) -> int:
        """Subscribe to every new wanted topic that has a publisher; refresh publisher counts. Returns #new."""
        new = 0
        for name, types in self.get_topic_names_and_types():
            if name in self._subs:
                c = self.counters[name]
                n = self.count_publishers(name)
                c.publishers = max(c.publishers, n)
                if n > 1 and c.seq_checked:
                    c.seq_checked = False
                    c.lost_seq_gaps = 0
                continue
            if name in self._skipped or not self._wanted(name):
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            type_name = types[0]
            try:
                self._subscribe(name, type_name, infos)
                new += 1
            except BagError as exc:
                self._skipped[name] = str(exc)
                self.get_logger().warning(f"not recording {name}: {exc}")
        return new

    def expect(self, spec: str) -> None:
        """Subscribe now to a topic expected later: ``NAME:TYPE[:reliable|best_effort][:transient_local]``.

        For graphs that publish from their first step (lockstep): the subscription exists before the publisher,
        so nothing is missed to discovery. Choose the QoS the publisher will offer (a reliable subscription does
        not match a best-effort publisher). The bag's offered QoS is taken from the publishers at the first message.
        """
        name, type_name, flags = parse_expect(spec)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.depth,
                         reliability=ReliabilityPolicy.BEST_EFFORT if "best_effort" in flags
                         else ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if "transient_local" in flags
                         else DurabilityPolicy.VOLATILE)
        if name not in self._subs and self._wanted(name):
            self._subscribe(name, type_name, [], qos)

    def _register(self, name: str, type_name: str) -> TopicInfo:
        """Add the topic to the bag with the QoS its publishers offer (at the first message at the latest)."""
        if name in self.writer.topics:     # already in the bag (a resumed recording's copied part)
            info = self._topics[name] = self.writer.topics[name]
            return info
        infos = [i for i in self.get_publishers_info_by_topic(name) if i.topic_type == type_name]
        offered = [i.qos_profile for i in infos]
        type_hash = ""
        for i in infos:
            th = getattr(i, "topic_type_hash", "")
            th = th if isinstance(th, str) else str(th)
            if th.startswith("RIHS01_"):
                type_hash = th
                break
        info = self.writer.add_topic(name, type_name, qos_profiles=[qos_to_dict(q) for q in offered],
                                     type_hash=type_hash)
        self._topics[name] = info
        return info

    def _subscribe(self, name: str, type_name: str, infos: Sequence[Any], qos: QoSProfile | None = None) -> None:
        cls = message_class(type_name)
        if qos is None:
            offered = [i.qos_profile for i in infos if i.topic_type == type_name] or [infos[0].qos_profile]
            reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
            transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.depth,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)
        cell: list[TopicInfo | None] = [self._register(name, type_name) if infos else None]
        counters = TopicCounters(type=type_name, publishers=len(infos), seq_checked=len(infos) <= 1)
        self.counters[name] = counters
        is_clock = name == "/clock" and type_name == "rosgraph_msgs/msg/Clock"
        from rclpy.event_handler import SubscriptionEventCallbacks

        def lost(ev: Any, c: TopicCounters = counters) -> None:
            c.lost_rmw_events += int(ev.total_count_change)

        holder: dict[str, Any] = {}
        cb = self._make_callback(name, type_name, cell, counters, cls, is_clock, holder)
        try:
            sub = self.create_subscription(cls, name, cb, qos, raw=True,
                                           event_callbacks=SubscriptionEventCallbacks(message_lost=lost))
        except Exception:  # noqa: BLE001 - an rmw without message-lost events
            sub = self.create_subscription(cls, name, cb, qos, raw=True)
        holder["sub"] = sub
        if is_clock:
            self._clock_holder = holder
        self._subs[name] = sub
        rel = "reliable" if qos.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
        tl = " transient_local" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else ""
        self.get_logger().info(f"recording {name} [{type_name}] {rel}{tl}{'' if infos else ' (expected)'}")

    def _make_callback(self, name: str, type_name: str, cell: list[TopicInfo | None], c: TopicCounters, cls: Any,
                       is_clock: bool, holder: dict[str, Any]) -> Any:
        write = self.writer.write
        sim = self.clock_mode == "sim"
        clock_recv, clock_sim = self._clock_recv, self._clock_sim
        decimate = self.decimate_ns > 0 and name in DECIMATED_TOPICS

        def one(data: bytes, mi: dict[str, Any]) -> None:
            if self._cpu_first is None:
                self._cpu_first = time.process_time()
            if len(data) & 3:
                # the payload as a network reader gets it: the middleware pads a sample to 4 bytes between
                # processes but hands a reader in the publisher's own process the unpadded bytes; padded, a
                # bag's bytes do not depend on where the recorder ran (composed or separate processes)
                data = data + b"\x00" * (4 - (len(data) & 3))
            tap = self.tap
            if tap is not None and not is_clock:     # the hosted Foxglove bridge: the sim time of the last /clock
                tap(name, type_name, data, clock_sim[-1] if clock_sim else 0)
            c.received += 1
            seq = mi.get("publication_sequence_number") or 0
            if seq:
                if c.first_seq < 0:
                    c.first_seq = seq
                    c.missed_before_subscribe = seq - 1
                elif c.seq_checked:
                    if seq > c.last_seq + 1:
                        c.lost_seq_gaps += seq - c.last_seq - 1
                    elif seq <= c.last_seq:
                        # a second publisher (its own sequence): gaps are not measurable on this topic
                        c.seq_checked = False
                        c.lost_seq_gaps = 0
                c.last_seq = seq
            recv = int(mi.get("received_timestamp") or time.time_ns())
            if is_clock:
                # rosgraph_msgs/Clock in little-endian CDR is the encapsulation + int32 sec + uint32 nanosec;
                # anything else goes through rclpy's deserializer
                if len(data) >= 12 and data[:2] == b"\x00\x01":
                    sec, nsec = _CLOCK_LE.unpack_from(data, 4)
                else:
                    m = deserialize_message(data, cls)
                    sec, nsec = m.clock.sec, m.clock.nanosec
                log_ns = int(sec) * 1_000_000_000 + int(nsec)
                clock_recv.append(recv)
                clock_sim.append(log_ns)
                if tap is not None:
                    tap(name, type_name, data, log_ns)
                if len(clock_recv) > 20000:
                    del clock_recv[:10000], clock_sim[:10000]
            elif sim and self._clock_holder is not None:
                # simulation time at reception, fixed once /clock has caught up (see _release)
                self._pending.append((recv, time.monotonic(), cell, name, type_name, data, seq, c))
                return
            elif sim:
                log_ns = 0    # no /clock on the graph (yet)
            else:
                log_ns = recv
            if decimate and not self._keep(name, type_name, data, log_ns):
                return
            info = cell[0]
            if info is None:   # an expected topic's first message: now the publishers' QoS is known
                info = cell[0] = self._register(name, type_name)
            write(info, log_ns, data, recv, seq)
            c.written += 1

        def drain() -> int:
            sub = holder.get("sub")
            if sub is None:
                return 0
            n = 0
            with sub.handle:
                take = sub.handle.take_message
                for n in range(100_000):      # bounded so discovery and flushes still run
                    r = take(cls, True)
                    if r is None:
                        return n
                    one(r[0], r[1])
            return n + 1

        holder["drain"] = drain
        if is_clock:
            self._drains.insert(0, drain)     # /clock first: the other topics look up its receive times
        else:
            self._drains.append(drain)

        def callback(data: bytes, mi: dict[str, Any]) -> None:
            if not is_clock and self._clock_holder is not None:
                self._clock_holder["drain"]()
            one(data, mi)
            self.drain_all()

        return callback

    def drain_all(self) -> int:
        """Take every queued message of every recorded topic (/clock first); returns how many."""
        n = sum(d() for d in self._drains)
        if self._pending:
            self._release(False)
        return n

    def _release(self, force: bool) -> None:
        """Write the held messages whose simulation time is known.

        Log time = the latest /clock whose middleware receive stamp precedes the message's. A /clock sample can
        become takeable later than samples of other topics received after it, so a message is held until a
        /clock stamped after it has been taken, or ``bag_clock_settle_s`` (wall) after it was taken, or at close.
        """
        pend = self._pending
        recv_c, sim_c = self._clock_recv, self._clock_sim
        newest = recv_c[-1] if recv_c else -1
        limit = time.monotonic() - self._clock_settle_s
        write = self.writer.write
        dec = self.decimate_ns > 0
        while pend:
            recv, taken, cell, name, type_name, data, seq, c = pend[0]
            if not (force or recv <= newest or taken < limit):
                break
            pend.popleft()
            i = bisect.bisect_right(recv_c, recv) - 1
            log_ns = sim_c[i] if i >= 0 else 0
            if dec and name in DECIMATED_TOPICS and not self._keep(name, type_name, data, log_ns):
                continue
            info = cell[0]
            if info is None:
                info = cell[0] = self._register(name, type_name)
            write(info, log_ns, data, recv, seq)
            c.written += 1

    def _keep(self, name: str, type_name: str, data: bytes, log_ns: int) -> bool:
        """Decimation: True for the first message of a new window (its stamp, else its log time)."""
        if type_name in _STAMPED_TYPES and len(data) >= 12:
            sec, nsec = _CLOCK_LE.unpack_from(data, 4)
            t_ns = int(sec) * 1_000_000_000 + int(nsec)
        else:
            t_ns = log_ns
        w = t_ns // self.decimate_ns
        if w <= self.decimate_window.get(name, -1):
            return False
        self.decimate_window[name] = w
        return True

    # ------------------------------------------------------------------ housekeeping
    def stats(self) -> dict[str, Any]:
        topics = {}
        for name, c in self.counters.items():
            d = asdict(c)
            d.pop("first_seq")
            d.pop("last_seq")
            d["lost"] = c.lost
            topics[name] = d
        return {"clock": self.clock_mode, "topics": topics, "skipped": dict(self._skipped),
                "received": sum(c.received for c in self.counters.values()),
                "written": sum(c.written for c in self.counters.values()),
                "lost": sum(c.lost for c in self.counters.values()),
                "missed_before_subscribe": sum(c.missed_before_subscribe for c in self.counters.values()),
                "cpu_s": time.process_time(), "cpu_s_at_first_message": self._cpu_first}

    def matched_publishers(self) -> dict[str, int]:
        """Per recorded topic: publishers matched by this recorder's subscription (the reader's own view)."""
        return {name: int(sub.get_publisher_count()) for name, sub in self._subs.items()}

    def publish_status(self, now: float) -> None:
        """/magsat/recorder/status: the matched-publisher counts, on change and once a wall second."""
        counts = self.matched_publishers()
        if counts == self._matched_sent and now < self._matched_next:
            return
        self._matched_sent = counts
        self._matched_next = now + 1.0
        st = DiagnosticStatus(name="recorder", hardware_id="magsat", message="matched publishers per topic")
        st.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(counts.items())]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [st]
        self.pub_status.publish(msg)

    def periodic(self) -> None:
        if self._pending:
            self._release(False)
        now = time.monotonic()
        if now - self._last_discovery >= float(self.params["bag_discovery_period_s"]):
            self._last_discovery = now
            self.discover()
            self.publish_status(now)
        if now - self._last_flush >= float(self.params["bag_flush_period_s"]):
            self._last_flush = now
            self.writer.flush(fsync=True)
            self.writer.custom_data[STATS_KEY] = json.dumps(self.stats(), sort_keys=True)
            self.writer.write_metadata_yaml()

    def finalize(self) -> dict[str, Any]:
        """Close the bag with the final counters; returns them."""
        self._release(True)
        st = self.stats()
        self.writer.custom_data[STATS_KEY] = json.dumps(st, sort_keys=True)
        self.writer.close()
        return st


def parse_expect(spec: str) -> tuple[str, str, set[str]]:
    """'/topic:pkg/msg/Type[:best_effort][:transient_local]' -> (topic, type, QoS words)."""
    parts = spec.split(":")
    if len(parts) < 2 or not parts[0].startswith("/") or parts[1].count("/") != 2:
        raise MagsatError(f"--expect {spec!r}: expected /topic:pkg/msg/Type[:reliable|best_effort][:transient_local]")
    flags = set(parts[2:])
    bad = flags - {"reliable", "best_effort", "transient_local", "volatile"}
    if bad:
        raise MagsatError(f"--expect {spec!r}: unknown QoS word(s) {sorted(bad)}; use reliable, best_effort, "
                          "transient_local")
    message_class(parts[1])
    return parts[0], parts[1], flags


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="recorder", description="record every topic into a rosbag2 MCAP bag")
    p.add_argument("bag", help="output bag directory (must not exist)")
    p.add_argument("--topics", default=None, help="record only topics matching this regular expression")
    p.add_argument("--exclude", default=None, help="do not record topics matching this regular expression")
    p.add_argument("--clock", choices=["sim", "wall"], default="sim",
                   help="log time: simulation time from /clock (default) or wall receive time")
    p.add_argument("--params", default=None, help="parameter file (default config/magsat.yaml)")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="override one parameter (YAML value), e.g. bag_flush_period_s=0.2")
    p.add_argument("--expect", action="append", default=[], metavar="/TOPIC:pkg/msg/Type[:best_effort]",
                   help="subscribe at start to a topic that will appear (nothing lost to discovery)")
    p.add_argument("--duration", type=float, default=0.0, help="stop after this many wall seconds (0 = until signal)")
    p.add_argument("--max-messages", type=int, default=0, help="stop after this many messages (0 = no limit)")
    p.add_argument("--stats-json", action="store_true", help="print the final counters as JSON on stdout")
    p.add_argument("--foxglove", default=None, metavar="HOST:PORT",
                   help="host the Foxglove bridge in this process, fed by the recorder's own subscriptions")
    p.add_argument("--foxglove-commands", action="store_true", help="the hosted bridge accepts client commands")
    return p


def run(argv: Sequence[str] | None = None) -> int:
    args, _ros_args = build_parser().parse_known_args(argv)
    params = load_params(args.params, overrides=parse_overrides(args.param))
    if Path(args.bag).exists():
        raise BagExistsError(f"{args.bag} exists already, not overwriting")
    for spec in args.expect:
        parse_expect(spec)   # bad specs fail before the bag is created
    fox = None
    if args.foxglove:        # a bad address or a busy port fails before the bag is created too
        from . import foxglove_bridge

        fox = foxglove_bridge.hosted_server(args.foxglove, params, bool(args.foxglove_commands))
    stop = {"flag": False}

    def on_signal(signum: int, _frame: Any) -> None:
        stop["flag"] = True

    rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = Recorder(args.bag, params, include=args.topics, exclude=args.exclude, clock=args.clock)
    bridge = None
    if fox is not None:
        bridge = foxglove_bridge.hosted(node, params, fox[0], fox[1], bool(args.foxglove_commands))
        node.tap = bridge.offer
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    for spec in args.expect:
        node.expect(spec)
    t_end = time.monotonic() + args.duration if args.duration > 0 else float("inf")
    try:
        node.discover()
        if bridge is not None:
            print(f"foxglove bridge ready on ws://{args.foxglove} (hosted by the recorder)", flush=True)
        print("recorder ready", flush=True)
        while not stop["flag"] and time.monotonic() < t_end:
            # busy: drain every queue, then let a batch accumulate (one wake-up per batch, not per message);
            # idle: block in the executor until something arrives (its callback drains everything too)
            if bridge is not None:
                bridge.tick()
            if node.drain_all():
                time.sleep(node.batch_period_s)
            else:
                executor.spin_once(timeout_sec=0.02)
            node.periodic()
            if bridge is not None and bridge.commands:
                bridge.handle_commands()
            if args.max_messages and node.writer.message_count >= args.max_messages:
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if bridge is not None:
            node.tap = None
            bridge.server.stop()
        st = node.finalize()
        executor.remove_node(node)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    if args.stats_json:
        print(json.dumps(st, sort_keys=True), flush=True)
    else:
        print(f"recorder: {st['written']} messages on {len(st['topics'])} topics written to {args.bag}, "
              f"lost {st['lost']}", file=sys.stderr, flush=True)
    return 0


# ---------------------------------------------------------------------- launcher integration hook
def main(argv: Sequence[str] | None = None) -> int:
    try:
        return run(argv if argv is not None else sys.argv[1:])
    except MagsatError as exc:
        sys.stderr.write(f"recorder: {exc}\n")
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
