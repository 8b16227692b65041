"""`replay` node: republishes a bag on its original topics with its original timing, scaled by ``--rate``.

``ros2 run magsat_ros replay BAG`` / ``magsat-replay BAG [--rate R] [--topics T ...] [--exclude RE]
[--remap FROM:=TO ...] [--start-offset S] [--duration S] [--loop] [--wait-subscribers]``

* Messages go out in log-time order (``ordered``: /clock first at equal times, then receive order) as the stored CDR bytes
  (``Publisher.publish(bytes)``: no deserialization), each on its topic (or its remapped name) with the QoS the
  original publishers offered (reliability and durability; depth 100 or the offered depth if larger).
* Timing: message times are the bag's log times (simulation time when recorded by the project's recorder).
  A message with log time t goes out at wall time ``w0 + (t - t0) / rate``, t0 = the first replayed log time.
* ``/clock``: the recorded ``/clock`` messages are republished as they were; a bag without ``/clock`` gets one
  synthesized (``rosgraph_msgs/msg/Clock``) at every new log time, unless ``--no-clock``.
* ``--start-offset S`` skips the first S seconds (log time), ``--duration S`` stops S seconds after the start,
  ``--loop`` repeats until SIGINT/SIGTERM.
* ``--substitute fsw`` replays the sensor and ground-command streams into a live fsw node and compares its
  actuator outputs with the recorded ones (see ros/tools/substitute.py).
"""
from __future__ import annotations

import argparse
import heapq
import re
import signal
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Sequence

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ...bag.errors import BagError
from ...bag.reader import BagMessage, BagReader
from ...core.errors import MagsatError
from ...core.params import Params, load_params, parse_overrides
from ..runtime.interface import message_class
from ..runtime.qos import qos_from_offered

__all__ = ["ReplayOptions", "Replayer", "main", "build_parser", "parse_remaps"]


def parse_remaps(items: Iterable[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        src, sep, dst = item.partition(":=")
        if not sep or not src.startswith("/") or not dst.startswith("/"):
            raise MagsatError(f"--remap {item!r}: expected /from:=/to (absolute topic names)")
        out[src] = dst
    return out


@dataclass
class ReplayOptions:
    rate: float = 1.0
    topics: list[str] | None = None
    exclude: str | None = None
    remap: dict[str, str] = field(default_factory=dict)
    start_offset_s: float = 0.0
    duration_s: float = 0.0
    loop: bool = False
    clock: bool = True
    wait_subscribers: bool = False

    def validate(self) -> None:
        if not self.rate > 0:
            raise MagsatError(f"--rate {self.rate}: must be > 0 (1 = recorded speed)")
        if self.start_offset_s < 0 or self.duration_s < 0:
            raise MagsatError("--start-offset and --duration must be >= 0 seconds")


REORDER_WINDOW = 20000


def ordered(messages: Iterable[BagMessage], window: int = REORDER_WINDOW) -> Iterator[BagMessage]:
    """Messages by (log time, /clock first, receive time, file order) with a bounded reorder buffer.

    The recorder writes in the order its executor served the topics, which can run a few steps ahead on one
    topic; the log times (simulation time at reception) and then the middleware receive times are the true
    order. At equal log time ``/clock`` goes first: the messages stamped with a clock value were received after
    that clock message.
    """
    heap: list[tuple[int, int, int, int, BagMessage]] = []
    for i, m in enumerate(messages):
        heapq.heappush(heap, (m.log_time_ns, 0 if m.topic == "/clock" else 1, m.receive_time_ns, i, m))
        if len(heap) > window:
            yield heapq.heappop(heap)[4]
    while heap:
        yield heapq.heappop(heap)[4]


class Replayer(Node):
    """Publishes a bag's messages on schedule (thin: the bag is read by bag/reader.py)."""

    def __init__(self, bag: str, options: ReplayOptions, params: Params, node_name: str = "replay") -> None:
        options.validate()
        self.reader = BagReader(bag)
        sel = self.reader.check_topics(options.topics)
        names = sel if sel is not None else sorted(self.reader.topics)
        if options.exclude:
            rx = re.compile(options.exclude)
            names = [n for n in names if not rx.search(n)]
        for src in options.remap:
            self.reader.check_topics([src])
        super().__init__(node_name)
        self.options = options
        self.params = params
        self.names = names
        self.publishers_: dict[str, Any] = {}
        for n in names:
            meta = self.reader.topics[n]
            self.publishers_[n] = self.create_publisher(message_class(meta.type), options.remap.get(n, n),
                                                        qos_from_offered(meta))
        self._clock_pub = None
        self._clock_cls: Any = None
        if options.clock and "/clock" not in self.reader.topics:
            self._clock_cls = message_class("rosgraph_msgs/msg/Clock")
            self._clock_pub = self.create_publisher(self._clock_cls, "/clock", 10)
        self.published: dict[str, int] = {n: 0 for n in names}
        self.stop = False

    def wait_for_subscribers(self, timeout_s: float) -> list[str]:
        """Wait until every replayed topic has a subscriber (or timeout); returns the topics still unmatched."""
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end and not self.stop:
            missing = [n for n, p in self.publishers_.items() if p.get_subscription_count() == 0]
            if not missing:
                return []
            time.sleep(0.02)
        return [n for n, p in self.publishers_.items() if p.get_subscription_count() == 0]

    def _window(self) -> Iterable[BagMessage]:
        t_first = self.reader.start_ns
        lo = t_first + int(self.options.start_offset_s * 1e9)
        hi = lo + int(self.options.duration_s * 1e9) if self.options.duration_s > 0 else None
        for m in ordered(self.reader.messages(self.names)):
            if m.log_time_ns < lo:
                continue
            if hi is not None and m.log_time_ns > hi:
                break
            yield m

    def play_once(self, progress: bool = False) -> int:
        """Publish the selected window once, on schedule. Returns the number of messages published."""
        rate = self.options.rate
        t0: int | None = None
        w0 = 0.0
        last_clock = None
        n = 0
        last_report = time.monotonic()
        for m in self._window():
            if self.stop:
                break
            if t0 is None:
                t0, w0 = m.log_time_ns, time.monotonic()
            due = w0 + (m.log_time_ns - t0) / 1e9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if self._clock_pub is not None and m.log_time_ns != last_clock:
                c = self._clock_cls()
                c.clock.sec, c.clock.nanosec = divmod(m.log_time_ns, 1_000_000_000)
                self._clock_pub.publish(c)
                last_clock = m.log_time_ns
            self.publishers_[m.topic].publish(m.data)
            self.published[m.topic] += 1
            n += 1
            if progress and time.monotonic() - last_report > 5.0:
                last_report = time.monotonic()
                sys.stderr.write(f"replay: {n} messages, log time {(m.log_time_ns - (t0 or 0)) / 1e9:.1f} s\n")
        return n


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="replay", description="republish a bag with its timing (or substitute fsw)")
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("--rate", type=float, default=1.0, help="speed factor (1 = recorded timing, 10 = ten times faster)")
    p.add_argument("--topics", nargs="+", default=None, help="replay only these topics")
    p.add_argument("--exclude", default=None, help="do not replay topics matching this regular expression")
    p.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO", help="publish topic FROM on TO")
    p.add_argument("--start-offset", type=float, default=0.0, help="skip this many seconds of log time")
    p.add_argument("--duration", type=float, default=0.0, help="replay this many seconds of log time (0 = all)")
    p.add_argument("--loop", action="store_true", help="repeat until interrupted")
    p.add_argument("--no-clock", action="store_true", help="do not synthesize /clock for a bag that has none")
    p.add_argument("--wait-subscribers", action="store_true",
                   help="wait (bag_replay_match_timeout_s) until every topic has a subscriber before starting")
    p.add_argument("--substitute", choices=["fsw"], default=None,
                   help="replay the inputs into a live fsw node and compare its outputs with the bag's")
    p.add_argument("--params", default=None, help="parameter file (default config/magsat.yaml)")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="override one parameter (also passed to the substituted fsw node)")
    p.add_argument("--json", action="store_true", help="print the final report as JSON")
    return p


def run(argv: Sequence[str]) -> int:
    args, _ros = build_parser().parse_known_args(argv)
    params = load_params(args.params, overrides=parse_overrides(args.param))
    if args.substitute:
        from ..tools.substitute import run_substitution

        return run_substitution(args, params)
    opts = ReplayOptions(rate=args.rate, topics=args.topics, exclude=args.exclude, remap=parse_remaps(args.remap),
                         start_offset_s=args.start_offset, duration_s=args.duration, loop=args.loop,
                         clock=not args.no_clock, wait_subscribers=args.wait_subscribers)
    opts.validate()
    reader = BagReader(args.bag)   # bad input fails here, before ROS starts
    if reader.truncated:           # a half-written bag is refused (docs/ROBUSTNESS.md), not replayed in part
        raise BagError(f"{args.bag}: truncated bag (no summary, unreadable tail); run `magsat bag repair` first")
    rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
    node = Replayer(args.bag, opts, params)

    def on_signal(_signum: int, _frame: Any) -> None:
        node.stop = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        if opts.wait_subscribers:
            missing = node.wait_for_subscribers(float(params["bag_replay_match_timeout_s"]))
            if missing:
                sys.stderr.write(f"replay: no subscriber on {', '.join(missing)}; replaying anyway\n")
        else:
            time.sleep(0.5)   # discovery
        total = 0
        while not node.stop:
            total += node.play_once(progress=True)
            if not opts.loop:
                break
        time.sleep(0.3)   # let reliable transports deliver the tail
        report = {"published": node.published, "total": total}
        if args.json:
            import json

            print(json.dumps(report), flush=True)
        else:
            sys.stderr.write(f"replay: published {total} messages on {len(node.published)} topics\n")
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return run(list(argv) if argv is not None else sys.argv[1:])
    except (MagsatError, BagError) as exc:
        sys.stderr.write(f"replay: {exc}\n")
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
