"""Machinery shared by every magsat node: parameters from the config file, the fast loop, process entry.

Parameters: each node is started with ``--ros-args --params-file config/magsat.yaml`` (or a scenario file). It
declares only its own keys (those whose ``users`` in config/schema.yaml name it), each with its unit, range and
source in the descriptor, and refuses a set-parameters call with a value outside the key's range (one line
naming key, unit and range; nothing changes). The rest of the model comes from the same parameter files
(every section, as ``core.params.load_params`` reads them), so every process flies one model;
``params_from_node`` returns it validated. ``use_sim_time`` is forced on in every node.

Fast loop (why not ``rclpy.spin``): one lockstep control cycle is three sequential hops
(plant -> sensors -> fsw -> plant); with rclpy's executors each hop costs ~0.5 ms of Python task machinery,
which caps the graph near 600 cycles/s on this machine, and rclpy's experimental EventsExecutor moved no
messages between processes here and ignored SIGTERM. ``FastLoop`` therefore waits on the lockstep
subscriptions with a persistent rcl wait set and takes messages straight from their handles; those
subscriptions sit in ``HotPathGroup``, a callback group the executor may never run, so nothing is taken twice.
Everything else (services, parameter services, the ``/clock`` time source, slow subscriptions) stays with a
``SingleThreadedExecutor``: every ``service_period_s`` the loop hands the newest ``/clock`` to the time source
and checks the rest without waiting (``FastLoop.poll``), and gives the executor ``spin_once(0)`` turns only
when something is ready, and once every ``full_service_period_s``.
Hot messages travel as raw CDR through the fixed layouts of ``wire.py`` (no rosidl message objects on the
lockstep path). SIGINT/SIGTERM set ``MagsatNode.stop_requested`` (rclpy's own handlers are off, so that the
context is still up for the last statistics record); the loop sees it within one wait (``wait_s``) and
returns.

Statistics: every node publishes its counters (sim time, messages published and received, CPU time, and its
own fields) as a ``diagnostic_msgs/DiagnosticArray`` on /magsat/stats at most once a wall second, once more at
its end, and a failure record (the one-line reason, the node it names) when it fails; ``magsat launch``
subscribes (the interface table's row tells the keys). Its stdout carries ROS logging only.
"""
from __future__ import annotations

import argparse
import gc
import json
import signal
import sys
import time
from typing import Any, Callable, Sequence

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.callback_groups import CallbackGroup
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from ...core import schema
from ...core.errors import MagsatError, ParameterError
from ...core.params import load_params
from .parameters import (descriptor, model_from_files, param_args, params_files, params_from_node,
                         refuse_out_of_range, ros_value)
from .interface import NOT_RECORDED, STATS_TOPIC
from .qos import STATS
from .wire import step_of_parts

__all__ = ["HotPathGroup", "MagsatNode", "FastLoop", "params_from_node", "run_node",
           "step_from_stamp", "NodeFailure", "SensorNode"]



class NodeFailure(MagsatError):
    """A node cannot go on (e.g. a lockstep partner fell silent); the message names who and why, and
    ``failed_node`` the node to blame (the failure record on /magsat/stats carries it)."""

    def __init__(self, message: str, failed_node: str | None = None) -> None:
        super().__init__(message)
        self.failed_node = failed_node


class HotPathGroup(CallbackGroup):
    """Callback group for subscriptions served by ``FastLoop`` only (the executor never runs them)."""

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        return None


_NODE_ARGV: list[str] | None = None


def step_from_stamp(sec: int, nanosec: int, dt_s: float) -> int:
    """Control step index k of a header stamp t = k * dt (the stamp carries the step's sim time)."""
    return int(round((sec + nanosec * 1e-9) / dt_s))


class MagsatNode(Node):
    """A Node with the config declared, sim time on, message counters and a FastLoop."""

    stop_requested = False          # set by SIGINT/SIGTERM (run_node): the fast loop returns

    def __init__(self, name: str, extra: dict[str, Any] | None = None) -> None:
        super().__init__(name, parameter_overrides=[Parameter("use_sim_time", value=True)])
        for key, default in (extra or {}).items():
            if not self.has_parameter(key):
                self.declare_parameter(key, default)
        argv = _NODE_ARGV if _NODE_ARGV is not None else sys.argv
        files = model_from_files(params_files(argv))
        model = load_params(overrides=files)
        specs = schema.load_schema()
        typed = param_args(argv, name)
        for key in schema.node_keys(name):
            self.declare_parameter(key, ros_value(model[key]), descriptor(specs[key]))
            if key in typed:
                self.set_parameters([Parameter(key, value=typed[key])])
        self.params = params_from_node(self, files)
        self.add_on_set_parameters_callback(refuse_out_of_range)
        self._period_s = float(self.params["control_period_s"])
        self._readers_checked = False
        self.hot = HotPathGroup()
        self.hot_subs: list[Any] = []
        self.hot_followers: list[Any] = []   # hot subscriptions that do not wake the loop (hot_subscription)
        self.n_pub = 0
        self.n_sub = 0
        self.n_bad = 0              # hot-path messages that did not parse (ignored)
        self.n_wake = 0             # FastLoop wake-ups with a hot message ready
        self.sim_time_s = 0.0
        self.cpu_at_first: float | None = None        # process CPU time when the lockstep work began
        self._stat_next = time.monotonic() + 1.0
        self._stats_pub = self.create_publisher(DiagnosticArray, STATS_TOPIC, STATS)

    def param(self, key: str) -> Any:
        return self.get_parameter(key).value

    def read_step(self, layout: Any, data: bytes) -> tuple[int, tuple[Any, ...]] | None:
        """(control step of its stamp, field values) of a hot message through its fixed layout (wire.py), or
        None (counted in ``n_bad``) for a message that does not parse; layouts start with the header stamp."""
        vals = layout.read(data)
        if vals is None:
            self.n_bad += 1
            return None
        return step_of_parts(vals[0], vals[1], self._period_s), vals

    def readers_to_match(self, pub: Any) -> int:
        """Subscriptions in the graph on ``pub``'s topic whose QoS can match ``pub`` (an incompatible one, e.g. a
        reliable reader of a best-effort topic, never matches and is not waited for)."""
        from rclpy.qos import QoSCompatibility, qos_check_compatible

        n = 0
        for info in self.get_subscriptions_info_by_topic(pub.topic_name):
            try:
                ok = qos_check_compatible(pub.qos_profile, info.qos_profile)[0] != QoSCompatibility.ERROR
            except Exception:  # noqa: BLE001 - an endpoint QoS rclpy cannot compare: count it
                ok = True
            n += ok
        return n

    def await_readers_once(self) -> None:
        """``await_readers`` before this node's first lockstep message, a no-op afterwards."""
        if not self._readers_checked:
            self._readers_checked = True
            self.await_readers()

    def await_readers(self) -> list[str]:
        """Before a node's first lockstep message: wait until each of its /magsat publishers has matched every
        subscription the graph shows on that topic (the writer's side of the match: a reader the writer has not
        matched yet gets nothing, e.g. a recorder's first samples). With a recorder in the graph the wait is
        bounded by ``recorder_match_timeout_s`` and its end raises ``NodeFailure`` naming the topics (a recorded
        run never goes on without them); without one, by ``start_match_timeout_s``, and the topics still
        unmatched then are logged and returned."""
        pubs = [pb for pb in self.publishers if pb.topic_name.startswith("/magsat/")]
        t0 = time.monotonic()

        def unmatched(pb: Any, recorder_up: bool) -> bool:
            # a recorder in the graph records every topic of the run: until this node has discovered the
            # recorder's subscription on a topic, the count of readers to match is short by one
            if recorder_up and pb.topic_name not in NOT_RECORDED and not any(
                    i.node_name == "recorder" for i in self.get_subscriptions_info_by_topic(pb.topic_name)):
                return True
            return bool(pb.get_subscription_count() < self.readers_to_match(pb))

        while True:
            recorder_up = any(n == "recorder" for n, _ in self.get_node_names_and_namespaces())
            key = "recorder_match_timeout_s" if recorder_up else "start_match_timeout_s"
            missing = [pb.topic_name for pb in pubs if unmatched(pb, recorder_up)]
            if not missing or time.monotonic() - t0 > float(self.params[key]):
                break
            time.sleep(0.01)
        if missing and recorder_up:
            raise NodeFailure(f"readers not matched within {key} = {float(self.params[key]):g} s on "
                              f"{', '.join(missing)}; a recorded run does not go on without them (its bag would "
                              f"lack the first steps)", failed_node="recorder")
        if missing:
            self.get_logger().warning(f"readers not matched within {key} on {', '.join(missing)}")
        return missing

    def hot_subscription(self, msg_type: Any, topic: str, callback: Callable[[Any], None], qos: Any,
                         raw: bool = False, wakes: bool = True) -> Any:
        """A subscription taken by the FastLoop (lockstep path); ``raw``: the callback gets the CDR bytes.

        ``wakes=False`` for a topic whose partner node publishes it just before another hot topic of this
        node (the ir_scanner's odom, published before joints; the fsw's ir, before tach; the plant's coil
        command, before the joints command): the loop then sleeps on the later one only and takes this one on
        every turn, which saves a wake-up per step; it waits on it too while ``partial()`` says a step is
        half-received (a reordered or lost message)."""
        sub = self.create_subscription(msg_type, topic, callback, qos, callback_group=self.hot, raw=raw)
        self.hot_subs.append(sub)
        if not wakes:
            self.hot_followers.append(sub)
        return sub

    def partial(self) -> bool:
        """True while this node holds some but not all hot messages of a step it has yet to answer."""
        return False

    def report_stats(self, now: float, force: bool = False, wait_s: float = 0.0, **extra: Any) -> None:
        """This node's statistics record on /magsat/stats, at most once a wall second unless ``force``; ``wait_s``
        as in ``publish_record``."""
        if force or now >= self._stat_next:
            self._stat_next = now + 1.0
            rec = {"t_s": self.sim_time_s, "pub": self.n_pub, "sub": self.n_sub, "bad": self.n_bad,
                   "wake": self.n_wake, "cpu_s": time.process_time(), "cpu_s_at_first_step": self.cpu_at_first}
            rec.update(self.stat_fields())
            rec.update(extra)
            self.publish_record(rec, wait_s=wait_s)

    def publish_record(self, fields: dict[str, Any], error: bool = False, wait_s: float = 0.0) -> None:
        """One record on /magsat/stats: a status named after this node, each field a key with its JSON value;
        ``wait_s`` > 0: wait (bounded) until every reader has acknowledged it (before a process ends)."""
        msg = DiagnosticArray()
        sec, nsec = divmod(int(round(self.sim_time_s * 1e9)), 1_000_000_000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        st = DiagnosticStatus(name=self.get_name(), hardware_id="magsat",
                              level=DiagnosticStatus.ERROR if error else DiagnosticStatus.OK,
                              message="failure" if error else "statistics")
        st.values = [KeyValue(key=k, value=json.dumps(v)) for k, v in fields.items()]
        msg.status = [st]
        if wait_s > 0.0:       # a record sent just before the process ends: its reader must have matched first
            wait_for_reader(self._stats_pub, wait_s)
        self._stats_pub.publish(msg)
        if wait_s > 0.0:
            self._stats_pub.wait_for_all_acked(Duration(nanoseconds=int(wait_s * 1e9)))

    def stat_fields(self) -> dict[str, Any]:
        """Node-specific fields of the statistics record."""
        return {}

    def tick(self, now: float) -> float:
        """Called every loop turn; returns the longest the loop may wait for hot messages (s)."""
        self.report_stats(now)
        return 0.02

    def finished(self) -> bool:
        return False


def wait_for_reader(pub: Any, timeout_s: float) -> bool:
    """Wait (bounded) until ``pub`` has matched at least one reader: a volatile sample published before its
    reader matched is not delivered to it. True if a reader is there."""
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() == 0:
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.005)
    return True


def take_all(node: Any, s: Any) -> None:
    """Hand every waiting message of the hot subscription ``s`` of ``node`` to its callback, counting them (the
    fast loop's and the composed loop's drain)."""
    while True:
        got = s.handle.take_message(s.msg_type, s.raw)
        if got is None:
            return
        node.n_sub += 1
        if node.cpu_at_first is None:
            node.cpu_at_first = time.process_time()
        s.callback(got[0])


def take_clock_and_others(node: Any) -> list[Any]:
    """Hand the newest waiting /clock sample of ``node`` to its callback (the time source) and return the node's
    other non-hot subscriptions, the ones a service turn must check."""
    hot = {id(x) for x in node.hot_subs}
    others = []
    for sub in node.subscriptions:
        if id(sub) in hot:
            continue
        if sub.topic_name == "/clock":
            last = None
            while True:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
                if got is None:
                    break
                last = got[0]
            if last is not None:
                sub.callback(last)
        else:
            others.append(sub)
    return others

class FastLoop:
    """Serve a node's hot subscriptions from a persistent wait set; the rest through an executor."""

    def __init__(self, node: MagsatNode, service_period_s: float = 0.05, full_service_period_s: float = 1.0,
                 executor: SingleThreadedExecutor | None = None) -> None:
        """``executor``: one shared by the nodes of a process (the caller adds them; ros/supervisor/composed.py),
        else the node's own."""
        self.node = node
        self.service_period_s = service_period_s
        self.full_service_period_s = full_service_period_s
        if executor is None:
            executor = SingleThreadedExecutor(context=node.context)
            executor.add_node(node)
        self.executor = executor

    def service(self, turns: int = 3) -> None:
        for _ in range(turns):
            self.executor.spin_once(timeout_sec=0.0)

    def poll(self) -> bool:
        """The cheap part of a service turn: hand the newest /clock sample to the node's time source (what the
        executor would do with it) and check, without waiting, whether any other non-hot subscription, service,
        client or timer has work. An executor turn costs ~0.5 ms of Python (it rebuilds its wait set from every
        entity of the node), and /clock is ready at every step, so without this the executor would run at every
        service turn; with it, it runs when there is work and every ``full_service_period_s`` (QoS events)."""
        node = self.node
        others = take_clock_and_others(node)
        srv, cli, tmr = list(node.services), list(node.clients), list(node.timers)
        if not (others or srv or cli or tmr):
            return False
        ws = _rclpy.WaitSet(len(others), 0, len(tmr), len(cli), len(srv), 0, node.context.handle)
        for sub in others:
            ws.add_subscription(sub.handle)
        for t in tmr:
            ws.add_timer(t.handle)
        for c in cli:
            ws.add_client(c.handle)
        for v in srv:
            ws.add_service(v.handle)
        ws.wait(0)
        return any(ws.get_ready_entities(kind) for kind in ("subscription", "timer", "client", "service"))

    def run(self) -> None:
        node = self.node
        ctx = node.context
        follow = list(node.hot_followers)
        leads = [s for s in node.hot_subs if s not in follow]
        ws = _rclpy.WaitSet(len(node.hot_subs), 0, 0, 0, 0, 0, ctx.handle) if leads else None
        next_service = 0.0
        next_full = 0.0
        wait_s = 0.0

        try:
            while ctx.ok() and not node.finished() and not MagsatNode.stop_requested:
                ready: Any = ()
                if ws is not None:
                    ws.clear_entities()
                    for s in leads:
                        ws.add_subscription(s.handle)
                    if follow and node.partial():
                        for s in follow:
                            ws.add_subscription(s.handle)
                    ws.wait(int(max(0.0, wait_s) * 1e9))
                    ready = ws.get_ready_entities("subscription")
                    if ready:
                        node.n_wake += 1
                    for s in follow:             # published before a lead topic: usually here already
                        take_all(node, s)
                    for s in leads:
                        if s.handle.pointer in ready:
                            take_all(node, s)
                elif wait_s > 0.0:
                    self.executor.spin_once(timeout_sec=min(wait_s, 0.02))
                now = time.monotonic()
                if now >= next_service:
                    # services, parameters and /clock: every service_period_s (not on each idle wake-up: an
                    # idle node then costs ~1% of a core instead of ~5%); the executor only when poll() finds work
                    next_service = now + self.service_period_s
                    if now >= next_full:
                        next_full = now + self.full_service_period_s
                        self.service(2)
                    elif self.poll():
                        self.service(4)
                wait_s = node.tick(time.monotonic())
        except ExternalShutdownException:
            pass
        except _rclpy.RCLError:
            if ctx.ok():
                raise


def run_node(factory: Callable[[], MagsatNode], description: str, args: Sequence[str] | None = None) -> int:
    """Process entry for a node: ``--help`` without ROS; otherwise init, FastLoop, clean shutdown.

    Exit status: 0 on a normal end or SIGINT/SIGTERM, 2 on a configuration error, 3 on a NodeFailure
    (its message, naming the silent partner, goes to stderr as one line).
    """
    argv = list(sys.argv if args is None else args)
    ap = argparse.ArgumentParser(prog=argv[0].rsplit("/", 1)[-1], description=description,
                                 epilog="ROS arguments follow --ros-args, e.g. --ros-args --params-file "
                                        "config/magsat.yaml -p lockstep:=true")
    ap.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)

    def on_signal(_signum: int, _frame: Any) -> None:
        MagsatNode.stop_requested = True

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, on_signal)
    prog = argv[0].rsplit("/", 1)[-1]
    global _NODE_ARGV
    _NODE_ARGV = argv
    node = None
    code = 0
    try:
        node = factory()
        # everything built so far (modules, tables, the node) lives for the whole run: move it out of the
        # cyclic collector's generations, so that the collections the hot path's small allocations trigger
        # scan only what the run creates
        gc.freeze()
        FastLoop(node).run()
        code = int(getattr(node, "exit_code", 0))
    except NodeFailure as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        code = 3
        if node is not None:
            _report(node.publish_record, {"failure": f"{prog}: {exc}", "failed_node": exc.failed_node},
                    error=True)
    except (ParameterError, MagsatError) as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        if node is not None:
            try:
                # the final record: after its reader (the launcher) has matched, which a short run under load can
                # end before; then acknowledged (bounded, so a node run alone does not wait longer)
                node.report_stats(time.monotonic(), force=True, wait_s=float(node.params["final_record_wait_s"]),
                                  final=True)
                node.destroy_node()
            except Exception:  # noqa: BLE001 - shutting down; the context may already be gone
                pass
        rclpy.try_shutdown()
    return code


def _report(publish: Callable[..., None], fields: dict[str, Any], error: bool) -> None:
    try:
        publish(fields, error=error, wait_s=1.0)
    except Exception:  # noqa: BLE001 - a failing node's last word; the exit status still tells
        pass


class SensorNode(MagsatNode):
    """Base of the sensor nodes: rebuild the true state of step k from the truth topics, run the core's
    ``sensors.measure`` with this node's own noise stream (``NoiseStream(seed)``, the same stream the
    headless simulator draws), publish this sensor's part. A repeated step is answered from the cache, so a
    re-sent truth never advances the sample-and-hold or the noise stream twice.
    """

    needs_joints = True

    def __init__(self, name: str) -> None:
        super().__init__(name, {"faults_file": ""})
        from ...core.sensors import NoiseStream, sensor_vector
        from ...sim.plant import CHUNK_STEPS

        self.dt = float(self.params["control_period_s"])
        self.jw = float(self.params["wheel_inertia_kg_m2"])
        self.sp = sensor_vector(self.params)
        # sensor faults of the scenario file (docs/FAULTS.md), applied to this node's sensor vector exactly as
        # the headless simulator does (the plant's vectors are the plant's)
        self._faults = None
        ff = str(self.param("faults_file"))
        if ff:
            from ...core.faults import VectorFaults, load_faults

            self._faults = VectorFaults(load_faults(ff), None, self.sp.reshape(1, -1), None, self.dt)
        from .restart import NodeRestart

        self.restart = NodeRestart(self, ff, self.dt)     # node_restart fault; resume after launch --restart
        self.noise = NoiseStream(int(self.params["seed"]))
        self.chunk_steps = CHUNK_STEPS
        from ...core.dynamics import NE

        self.hold = np.zeros(4)
        self._env_row = np.zeros(NE)
        self.last_k = -1
        self._warm_up()
        from .wire import hot_layouts

        from ...core.sensors import S_GSIG

        self.wire = hot_layouts(float(self.sp[S_GSIG]))
        self._odom: dict[int, tuple[Any, ...]] = {}
        self._joints: dict[int, tuple[Any, ...]] = {}

    def _warm_up(self) -> None:
        """Compile/load the sensor kernel before joining the lockstep (a first call can take seconds); keeps the
        step's core functions on the node (imported once here, not at every step)."""
        from ...core.dynamics import E_R, E_V, NX
        from ...core.sensors import measure_row
        from .conversions import state_from_truth_values

        self._measure_row, self._state_from_truth = measure_row, state_from_truth_values
        self._e_r, self._e_v = E_R, E_V

        x = np.zeros(NX)
        x[3] = 1.0
        row = self._env_row.copy()
        row[E_R], row[E_V + 1] = 7.0e6, 7.5e3
        measure_row(x, row, np.zeros(3), self.sp, 0, np.zeros(4))

    def subscribe_truth(self) -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        from .qos import TELEMETRY

        # with joints, odom (published just before them) does not wake the loop (hot_subscription)
        self.hot_subscription(Odometry, "/magsat/truth/odom", self._on_odom, TELEMETRY, raw=True,
                              wakes=not self.needs_joints)
        if self.needs_joints:
            self.hot_subscription(JointState, "/magsat/truth/joints", self._on_joints, TELEMETRY, raw=True)
        self.restart.wait_for_readers()              # a restarted node: its readers match before it answers

    def _on_odom(self, data: bytes) -> None:
        got = self.read_step(self.wire["truth"], data)
        if got is not None:
            self._odom = {got[0]: got[1]}
            self._try(got[0])

    def _on_joints(self, data: bytes) -> None:
        got = self.read_step(self.wire["joints"], data)
        if got is not None:
            self._joints = {got[0]: got[1]}
            self._try(got[0])

    def partial(self) -> bool:
        if not self.needs_joints:
            return False
        ko, kj = next(iter(self._odom), -1), next(iter(self._joints), -1)
        return ko != kj and max(ko, kj) > self.last_k

    def _try(self, k: int) -> None:
        if k not in self._odom or (self.needs_joints and k not in self._joints):
            return
        if k == self.last_k:
            self.republish()
            return
        if k < self.last_k:
            return
        if self.restart.active:                  # node_restart fault / first step after a restart
            self.restart.before_step(k)
        x, r, v = self._state_from_truth(self._odom[k], self._joints.get(k), self.jw)
        er, ev = self._e_r, self._e_v
        self._env_row[er:er + 3] = r            # the simulator's path: orbit frame from a packed env row
        self._env_row[ev:ev + 3] = v
        c, j = divmod(k, self.chunk_steps)
        row = self.noise.chunk(c)[j]
        if c > 0:
            self.noise.drop_before(c)
        if self._faults is not None and self._faults.next_step <= k:
            self._faults.apply(k, None, None, self.sp.reshape(1, -1), None)
        self._measure_row(x, self._env_row, row, self.sp, k, self.hold)
        self.last_k = k
        self.sim_time_s = k * self.dt
        self.await_readers_once()
        self.publish_measurement(k)

    def publish_measurement(self, k: int) -> None:
        raise NotImplementedError

    def republish(self) -> None:
        raise NotImplementedError
