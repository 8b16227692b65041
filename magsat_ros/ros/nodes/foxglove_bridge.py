"""``foxglove_bridge`` node: the live graph on the Foxglove WebSocket protocol (foxglove-sdk's server).

``magsat launch ... --foxglove [PORT]`` starts it (or ``python -m magsat_ros.ros.nodes.foxglove_bridge --port P
[--host H] [--commands] [--config FILE]``); open ``ws://127.0.0.1:PORT`` in Foxglove (docs/FOXGLOVE.md).

* Channels: every topic of the graph (hidden ones excepted), found every ``foxglove_discovery_period_s``, is
  advertised with its ROS 2 schema (``ros2msg``, the full definition with its dependencies, as in a bag) and
  forwarded as the CDR bytes received, never re-encoded; the derived channels of ``bag/foxglove_views.py``
  (frame transforms N -> B and N -> O, plot-ready attitude, wheel, environment and coil fields, events and
  command verdicts as foxglove.Log) are JSON.
* Cost: a graph topic is subscribed only while a client subscribes to its channel or to a derived channel made
  from it; with no client the bridge takes nothing from the graph. Subscriptions are best effort (a viewer
  never holds a publisher back). The loop drains every queue and then sleeps ``foxglove_batch_period_s``, so it
  wakes once per batch, not once per message. A per-step stream (``/clock`` and the interface table's "every
  step" and telemetry topics) is subscribed with depth 1: the middleware keeps only its newest sample, the
  bridge takes that one per batch, and a channel gets at most ``foxglove_max_rate_hz`` messages a wall second
  (a lockstep graph steps far faster than a screen shows). The rare streams (events, statuses, ground
  commands) keep depth ``foxglove_subscription_depth`` and every message is forwarded.
* Times: the log time of a message is the sim time of the latest ``/clock`` taken before it (derived channels:
  the source message's header stamp); the server's time (Foxglove's playback clock) follows ``/clock``.
* Commands (``--commands`` only; otherwise the server does not offer clientPublish and a client's publish is
  refused by the server): a client publishes JSON ``{"command": "boom 5.1"}`` on ``/magsat/ground/command``, or
  ``{"data": VALUE}`` (SI, as the graph's message) on a ground command topic (``/magsat/ground/boom_length``
  ...). Both go through the console's parser and range checks (core/ground_commands.py); a refusal is a
  foxglove.Log error with its reason; a command that passes is published on its ground topic as the console
  does, and the fsw's verdict (accepted or rejected, with its reason, from /magsat/fsw/status) is logged when
  its ``command_count`` moves on. Run-control words (pause, fault, ...) stay the console's.
* Hosted (``hosted``; ``magsat launch --record BAG --foxglove``, separate-process graph): the bridge runs in the
  recorder's process and the recorder hands it every message it takes (``Bridge.offer``: the CDR bytes and the
  sim time of the latest ``/clock``), so the graph's per-step samples reach no reader of the bridge's own; the
  channels, derived channels, rate cap and commands are the same (``/magsat/stats``, which the recorder does not
  take, is not offered). Without ``--record``, and in the composed graph, the bridge is a process of its own.
* A port already in use: one line on stderr, exit 2.
"""
from __future__ import annotations

import argparse
import json
import queue
import signal
import sys
import time
from typing import Any, Sequence

from ...bag import foxglove_views as fv
from ...core.errors import CommandError, MagsatError
from ...core.params import load_params
from ..runtime.interface import NOT_RECORDED, PER_STEP_TOPICS

__all__ = ["main", "COMMAND_TOPIC", "start_server", "hosted", "hosted_server"]

COMMAND_TOPIC = "/magsat/ground/command"
CLOCK = "/clock"


def start_server(host: str, port: int, commands: bool, listener: Any, backlog: int) -> Any:
    """The SDK's WebSocket server (raises MagsatError naming the address when it cannot bind)."""
    import foxglove
    from foxglove.websocket import Capability

    caps = [Capability.Time] + ([Capability.ClientPublish] if commands else [])
    try:
        return foxglove.start_server(name="magsat_ros", host=host, port=port, capabilities=caps,
                                     server_listener=listener, supported_encodings=["json"],
                                     message_backlog_size=backlog)
    except Exception as exc:  # noqa: BLE001 - the SDK raises RuntimeError with the OS reason
        raise MagsatError(f"--foxglove: cannot serve on {host}:{port} ({exc})") from None


class _Listener:
    """The server's callbacks (its own thread): client-published data queued for the node's loop."""

    def __init__(self) -> None:
        self.inbox: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self.client_topics: dict[tuple[int, int], tuple[str, str]] = {}

    def on_subscribe(self, client: Any, channel: Any) -> None:
        return None

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        return None

    def on_client_advertise(self, client: Any, channel: Any) -> None:
        self.client_topics[(client.id, channel.id)] = (channel.topic, channel.encoding)

    def on_client_unadvertise(self, client: Any, client_channel_id: int) -> None:
        self.client_topics.pop((client.id, client_channel_id), None)

    def on_message_data(self, client: Any, client_channel_id: int, data: bytes) -> None:
        topic, enc = self.client_topics.get((client.id, client_channel_id), ("", ""))
        self.inbox.put((topic if enc == "json" else f"{topic} (encoding {enc!r})", bytes(data)))


class Bridge:
    """The ROS side: discovery, on-demand raw subscriptions, derived channels, client commands."""

    def __init__(self, node: Any, server: Any, listener: _Listener, params: Any, commands: bool,
                 tap: bool = False) -> None:
        """``tap``: hosted by the recorder (``offer`` hands it every message the recorder takes); discovery only
        advertises, it subscribes to nothing."""
        from foxglove import Channel, Schema

        self.node, self.server, self.listener, self.params = node, server, listener, params
        self._Channel, self._Schema = Channel, Schema
        self.depth = int(params["foxglove_subscription_depth"])
        self.batch_period_s = float(params["foxglove_batch_period_s"])
        self.earth_radius_km = float(params["earth_radius_km"])
        self.nominal_rpm = float(params["wheel_speed_nominal_rpm"])
        self.channels: dict[str, Any] = {}          # graph topic -> its cdr channel
        self.types: dict[str, str] = {}
        self.subs: dict[str, Any] = {}               # graph topic -> raw subscription
        self.drains: dict[str, Any] = {}
        self.derived = {name: Channel(name, schema=Schema(name=sname, encoding="jsonschema",
                                                          data=fv.schema_json(name)), message_encoding="json")
                        for name, (sname, _s) in fv.CHANNELS.items()}
        self.t_ns = 0
        self._time_next = 0.0
        rate = float(params["foxglove_max_rate_hz"])
        self.min_interval_s = 1.0 / rate if rate > 0 else 0.0
        self.next_due: dict[str, float] = {}
        self.now = time.monotonic()
        self.dump_band_rpm: float | None = None
        self._fsw_next = 0.0
        self.commands = commands
        self.fsw_count: int | None = None
        self.pending: list[str] = []
        self.pubs: dict[str, Any] = {}
        if commands:
            from ..runtime import conversions as cv
            from ..runtime.qos import COMMAND

            self.cv = cv
            self.pubs = {name: node.create_publisher(mtype, topic, COMMAND)
                         for name, (topic, mtype, *_r) in cv.GROUND_COMMANDS.items()}
        self.tap = tap
        self.offered: dict[str, Any] = {}            # tap mode: graph topic -> its handler (None: not forwarded)
        node.create_timer(float(params["foxglove_discovery_period_s"]), self.discover)

    # ---------------------------------------------------------------- discovery and subscriptions
    def discover(self) -> None:
        for name, types in self.node.get_topic_names_and_types():
            if name in self.channels or any(p.startswith("_") for p in name.split("/")) or len(types) != 1:
                continue
            if self.tap and name in NOT_RECORDED:      # hosted: what the recorder does not take never comes
                continue
            if self.node.count_publishers(name) == 0:
                continue
            h = self._advertise(name, types[0])
            if self.tap and h is not None:
                self.offered[name] = h
        if not self.tap:       # hosted: the recorder's subscriptions feed it (offer)
            self.update_subscriptions()

    def wanted(self) -> set[str]:
        want = {t for t, ch in self.channels.items() if ch.has_sinks()}
        for name, ch in self.derived.items():
            if ch.has_sinks():
                want |= set(fv.SOURCES[name])
        if self.commands:
            want.add("/magsat/fsw/status")
        if want:
            want.add(CLOCK)
        return {t for t in want if t in self.types}

    def update_subscriptions(self) -> None:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        from ..runtime.interface import message_class

        want = self.wanted()
        for t in [t for t in self.subs if t not in want]:
            self.node.destroy_subscription(self.subs.pop(t))
            self.drains.pop(t, None)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.depth,
                         reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
        # a per-step stream is shown at most foxglove_max_rate_hz: depth 1, the middleware keeps only the newest
        # sample and the bridge takes it once per batch, instead of taking every step and dropping most of them
        stream_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
        for t in sorted(want - set(self.subs)):
            cls = message_class(self.types[t])
            q = qos if self._every(t) else stream_qos
            self.subs[t] = self.node.create_subscription(cls, t, lambda _d: self.drain_all(), q, raw=True)
            self.drains[t] = (self.subs[t], cls, self._handler(t, cls))

    # ---------------------------------------------------------------- hosted by the recorder
    def offer(self, topic: str, type_name: str, data: bytes, t_ns: int) -> None:
        """Tap mode: one message the recorder took (its CDR bytes, the sim time of the latest /clock)."""
        h = self.offered.get(topic, False)
        if h is False:       # a topic whose first message came before discovery saw its publisher
            hidden = topic in self.channels or any(p.startswith("_") for p in topic.split("/"))
            h = self.offered[topic] = None if hidden else self._advertise(topic, type_name)
        self.t_ns = t_ns
        if h is not None:
            h(data)

    def _advertise(self, topic: str, type_name: str) -> Any:
        """The topic's cdr channel with its ROS 2 schema; returns its message handler (None: no definition)."""
        from ...bag.errors import BagError
        from ...bag.msgdef import message_definition
        from ..runtime.interface import message_class

        try:
            enc, text = message_definition(type_name)
        except BagError:
            return None
        self.types[topic] = type_name
        self.channels[topic] = self._Channel(topic, schema=self._Schema(name=type_name, encoding=enc,
                                                                        data=text.encode()), message_encoding="cdr")
        return self._handler(topic, message_class(type_name))

    def tick(self) -> None:
        """Tap mode, once per batch of the recorder: the wall time of the rate cap, the server's time."""
        self.now = time.monotonic()
        self._broadcast_time(self.now)

    def _broadcast_time(self, now: float) -> None:
        """The server's time (Foxglove's playback clock) at most every 50 ms."""
        if now >= self._time_next:
            self.server.broadcast_time(self.t_ns)
            self._time_next = now + 0.05

    def _every(self, topic: str) -> bool:
        """Every message forwarded: the rare streams (events, statuses, ground commands), or with no rate cap."""
        return self.min_interval_s <= 0.0 or (topic != CLOCK and topic not in PER_STEP_TOPICS)

    def _due(self, channel: str) -> bool:
        """At most ``foxglove_max_rate_hz`` messages a wall second on a channel (0: every message)."""
        if self.min_interval_s <= 0.0:
            return True
        if self.now < self.next_due.get(channel, 0.0):
            return False
        self.next_due[channel] = self.now + self.min_interval_s
        return True

    def _handler(self, topic: str, cls: Any) -> Any:
        from rclpy.serialization import deserialize_message

        ch = self.channels[topic]
        derive = {"/magsat/truth/odom": self._odom, "/magsat/truth/joints": self._joints,
                  "/magsat/environment/density": self._density, "/magsat/cmd/coil_dipole": self._coils,
                  "/magsat/events": self._events, "/magsat/fsw/status": self._fsw}.get(topic)
        every = self._every(topic)      # rare (the verdicts need each fsw status), else the newest, rate-capped

        def one(data: bytes) -> None:
            if topic == CLOCK and not self.tap:     # hosted: the recorder has decoded it (offer's t_ns)
                c = deserialize_message(data, cls).clock
                self.t_ns = c.sec * 1_000_000_000 + c.nanosec
            if (every or self._due(topic)) and ch.has_sinks():     # the cheap test first: a step at ~1 kHz
                ch.log(bytes(data), log_time=self.t_ns)
            if derive is not None:
                derive(data, cls)

        return one

    def drain_all(self) -> int:
        """Take every queued message of every subscribed topic (/clock first); returns how many."""
        n = 0
        self.now = time.monotonic()
        for t in sorted(self.drains, key=lambda x: x != CLOCK):
            sub, cls, one = self.drains[t]
            with sub.handle:
                take = sub.handle.take_message
                for _ in range(10_000):
                    r = take(cls, True)
                    if r is None:
                        break
                    one(r[0])
                    n += 1
        if n:
            self._broadcast_time(time.monotonic())
        return n

    # ---------------------------------------------------------------- derived channels
    @staticmethod
    def _stamp_ns(h: Any) -> int:
        return h.stamp.sec * 1_000_000_000 + h.stamp.nanosec

    def _log_json(self, name: str, msg: dict[str, Any], t_ns: int) -> None:
        ch = self.derived[name]
        if ch.has_sinks():
            ch.log(json.dumps(msg).encode(), log_time=t_ns)

    def _wants(self, *channels: str) -> list[str]:
        return [c for c in channels if self._due(c) and self.derived[c].has_sinks()]

    def _odom(self, data: bytes, cls: Any) -> None:
        want = self._wants("/foxglove/tf", "/foxglove/attitude")
        if not want:
            return
        m = self._decode(data, cls)
        p, o, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear
        q, r, vv, t = (o.x, o.y, o.z, o.w), (p.x, p.y, p.z), (v.x, v.y, v.z), self._stamp_ns(m.header)
        if "/foxglove/tf" in want:
            self._log_json("/foxglove/tf", fv.transforms(t, q, r, vv), t)
        if "/foxglove/attitude" in want:
            self._log_json("/foxglove/attitude", fv.attitude(t, q, r, vv, self.earth_radius_km), t)

    def _joints(self, data: bytes, cls: Any) -> None:
        if not self._wants("/foxglove/wheel"):
            return
        m = self._decode(data, cls)
        if len(m.velocity) and len(m.position) > 1:
            t = self._stamp_ns(m.header)
            self._log_json("/foxglove/wheel", fv.wheel(t, m.velocity[0], m.position[1], self.dump_band_rpm,
                                                        self.nominal_rpm), t)

    def _density(self, data: bytes, cls: Any) -> None:
        if self._wants("/foxglove/environment"):
            d = self._decode(data, cls).data
            self._log_json("/foxglove/environment", fv.environment(self.t_ns, d), self.t_ns)

    def _coils(self, data: bytes, cls: Any) -> None:
        if self._wants("/foxglove/coils"):
            m = self._decode(data, cls)
            t = self._stamp_ns(m.header)
            self._log_json("/foxglove/coils", fv.coils(t, (m.vector.x, m.vector.y, m.vector.z)), t)

    def _events(self, data: bytes, cls: Any) -> None:
        if not self.derived["/foxglove/log"].has_sinks():
            return
        m = self._decode(data, cls)
        t = self._stamp_ns(m.header)
        sts = [(s.name, s.message, {kv.key: kv.value for kv in s.values}) for s in m.status]
        for rec in fv.event_logs(t, sts):
            self._log_json("/foxglove/log", rec, t)

    @staticmethod
    def _decode(data: bytes, cls: Any) -> Any:
        from rclpy.serialization import deserialize_message

        return deserialize_message(data, cls)

    def _fsw(self, data: bytes, cls: Any) -> None:
        if not self.commands:       # only the dump band is needed: decoded at most once a wall second
            if self.now < self._fsw_next:
                return
            self._fsw_next = self.now + 1.0
        m = self._decode(data, cls)
        kv = {x.key: x.value for x in m.status[0].values} if m.status else {}
        try:
            self.dump_band_rpm = float(kv["dump_band_rpm"])
        except (KeyError, ValueError):
            pass
        if "command_count" not in kv:
            return
        count = int(kv["command_count"])
        if self.fsw_count is not None and count > self.fsw_count and self.pending:
            what = self.pending.pop(0)
            ok = kv.get("last_verdict.accepted") == "true"
            reason = kv.get("last_verdict.reason", "")
            self._verdict("info" if ok else "error",
                          f"{what}: {'accepted' if ok else 'rejected'} by the fsw: {reason} "
                          f"(t = {kv.get('last_command_t_s', '?')} s)")
        self.fsw_count = count

    # ---------------------------------------------------------------- client commands
    def _verdict(self, level: str, text: str) -> None:
        self._log_json("/foxglove/log", fv.log(self.t_ns, level, text, "commands"), self.t_ns)
        self.node.get_logger().info(f"foxglove command {text}")

    def command_line(self, topic: str, data: bytes) -> str:
        """The console line a client message stands for (raises CommandError naming what is wrong)."""
        from ...core.ground_commands import WORDS

        try:
            msg = json.loads(data)
        except ValueError:
            raise CommandError(f"{topic}: not a JSON message") from None
        if topic == COMMAND_TOPIC:
            if not isinstance(msg, dict) or not isinstance(msg.get("command"), str):
                raise CommandError(f'{topic}: expected {{"command": "<console command>"}}, got {data[:80]!r}')
            return msg["command"]
        by_topic = {t: n for n, (t, *_r) in self.cv.GROUND_COMMANDS.items()}
        if topic not in by_topic:
            raise CommandError(f"{topic or 'an unadvertised channel'}: not a command topic (publish on "
                               f"{COMMAND_TOPIC} or one of {', '.join(sorted(by_topic))})")
        name = by_topic[topic]
        if not isinstance(msg, dict) or "data" not in msg:
            raise CommandError(f'{topic}: expected {{"data": <value>}}')
        word = next(w for w, (n, *_r) in WORDS.items() if n == name)
        value = self.cv.GROUND_COMMANDS[name][5](msg["data"]) if not isinstance(msg["data"], str) else msg["data"]
        if isinstance(value, bool):
            value = "on" if value else "off"
        return f"{word} {value}"

    def handle_commands(self) -> None:
        from ...core.ground_commands import parse_command

        while True:
            try:
                topic, data = self.listener.inbox.get_nowait()
            except queue.Empty:
                return
            line = data.decode(errors="replace")[:80]
            try:
                line = self.command_line(topic, data)
                cmd = parse_command(line, self.params)
                if cmd is None:
                    raise CommandError("empty command")
                if cmd.is_control:
                    raise CommandError(f"{cmd.word}: run control is the ground console's (magsat-ground)")
            except (CommandError, ValueError, TypeError) as exc:
                self._verdict("error", f"{line}: refused: {exc}")
                continue
            pub = self.pubs[cmd.name]
            if pub.get_subscription_count() == 0:
                self._verdict("error", f"{line}: refused: the fsw does not subscribe to {pub.topic_name}")
                continue
            self.pending.append(line)
            pub.publish(self.cv.ground_to_msg(cmd.name, cmd.value))
            self._verdict("info", f"{line}: sent on {pub.topic_name}")


def hosted_server(address: str, params: Any, commands: bool) -> tuple[Any, "_Listener"]:
    """The server of a bridge hosted in another node's process, on ``address`` = HOST:PORT ([HOST]:PORT for IPv6),
    started before that process creates anything (a bad address or a busy port: MagsatError, one line)."""
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise MagsatError(f"--foxglove: expected HOST:PORT with PORT in [1, 65535], got {address!r}")
    listener = _Listener()
    return start_server(host.strip("[]"), int(port), commands, listener,
                        int(params["foxglove_backlog_messages"])), listener


def hosted(node: Any, params: Any, server: Any, listener: "_Listener", commands: bool) -> Bridge:
    """The bridge in another node's process (the recorder's, ``magsat launch --record ... --foxglove``) on the
    server of ``hosted_server``: a Bridge in tap mode on ``node`` (the host hands it every message it takes,
    ``Bridge.offer``, and calls ``tick`` once per batch and ``handle_commands``); stop it with ``.server.stop()``."""
    return Bridge(node, server, listener, params, commands, tap=True)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="foxglove_bridge", description="the graph on the Foxglove WebSocket protocol")
    ap.add_argument("--port", type=int, default=None, help="TCP port (default foxglove_port)")
    ap.add_argument("--host", default=None, help="address to bind (default foxglove_host)")
    ap.add_argument("--commands", action="store_true", help="accept ground commands published by a client")
    ap.add_argument("--config", default=None, help="parameter file (default config/magsat.yaml)")
    return ap


def run(argv: Sequence[str]) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    args, _ros = build_parser().parse_known_args(argv)
    params = load_params(args.config)
    host = args.host or str(params["foxglove_host"])
    port = int(args.port if args.port is not None else params["foxglove_port"])
    listener = _Listener()
    server = start_server(host, port, bool(args.commands), listener, int(params["foxglove_backlog_messages"]))
    stop = {"flag": False}

    def on_signal(_s: int, _f: Any) -> None:
        stop["flag"] = True

    rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = rclpy.create_node("foxglove_bridge")
    bridge = Bridge(node, server, listener, params, bool(args.commands))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print(f"foxglove bridge ready on ws://{host}:{server.port}", flush=True)
    try:
        bridge.discover()
        while not stop["flag"]:
            if bridge.drain_all():
                time.sleep(bridge.batch_period_s)
            else:
                executor.spin_once(timeout_sec=0.02)
            if bridge.commands:
                bridge.handle_commands()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        server.stop()
        executor.remove_node(node)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return run(argv if argv is not None else sys.argv[1:])
    except MagsatError as exc:
        sys.stderr.write(f"foxglove_bridge: {exc}\n")
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
