"""Reference rates of rclpy on this host, measured beside the graph's (``magsat bench ros``).

- ``pingpong_round_trips_per_s``: two processes, std_msgs/Float64 on ``/bench/ping`` and ``/bench/pong``
  (reliable, keep last 10), each side a ``SingleThreadedExecutor`` (rclpy's default) spinning a callback
  that answers; one round trip = two DDS hops between processes. The figure the graph is compared with.
- ``three_hop_cycles_per_s(kind)``: three nodes in ONE process passing a Float64 around a ring
  (a -> b -> c -> a, the lockstep cycle's shape), served by ``kind``:
  ``single_threaded`` (rclpy's default executor), ``events`` (rclpy's experimental EventsExecutor) or
  ``shared_wait_set`` (one persistent rcl wait set over every node's subscriptions with raw takes, what the
  composed graph's loop does, ros/supervisor/composed.py). This is what chose the composed graph's loop.

``python -m magsat_ros.bench.rclpy_loops pong`` is the ping-pong's answering process.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from typing import Any

__all__ = ["pingpong_round_trips_per_s", "three_hop_cycles_per_s", "THREE_HOP_KINDS"]

THREE_HOP_KINDS = ("single_threaded", "events", "shared_wait_set")


def _qos() -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _pong() -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from std_msgs.msg import Float64

    rclpy.init()
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(Float64, "/bench/pong", _qos())
    node.create_subscription(Float64, "/bench/ping", lambda m: pub.publish(m), _qos())
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    print("pong ready", flush=True)
    try:
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()
    return 0


def pingpong_round_trips_per_s(duration_s: float, env: dict[str, str]) -> float:
    """Round trips per wall second between this process (rclpy initialized here, in ``env``'s domain) and a
    pong process; the first 0.5 s after the first answer are not counted (discovery, warm-up)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64

    old = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ.update({k: env[k] for k in old if k in env})
    child = subprocess.Popen([sys.executable, "-m", "magsat_ros.bench.rclpy_loops", "pong"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    ctx = None
    try:
        assert child.stdout is not None
        child.stdout.readline()                        # "pong ready"
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node("bench_ping", context=ctx)
        pub = node.create_publisher(Float64, "/bench/ping", _qos())
        state = {"n": 0}
        msg = Float64()

        def on_pong(_m: Any) -> None:
            state["n"] += 1
            pub.publish(msg)

        node.create_subscription(Float64, "/bench/pong", on_pong, _qos())
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 or node.count_publishers("/bench/pong") < 1:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                return 0.0
        time.sleep(0.3)
        pub.publish(msg)
        t_warm = time.monotonic() + 0.5
        while time.monotonic() < t_warm:
            ex.spin_once(timeout_sec=0.1)
            if state["n"] == 0 and time.monotonic() > t_warm - 0.1:
                pub.publish(msg)                       # a first ping sent before the match completed
        n0, t0 = state["n"], time.monotonic()
        t_end = t0 + duration_s
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.1)
        rate = (state["n"] - n0) / (time.monotonic() - t0)
        ex.shutdown()
        node.destroy_node()
        return rate
    finally:
        if ctx is not None:
            rclpy.try_shutdown(context=ctx)
        child.terminate()
        try:
            child.wait(10)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def three_hop_cycles_per_s(kind: str, duration_s: float) -> float:
    """Ring cycles per wall second of three nodes in this process (see module docstring)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from std_msgs.msg import Float64

    if kind not in THREE_HOP_KINDS:
        raise ValueError(kind)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        names = ("hop_a", "hop_b", "hop_c")
        nodes = [rclpy.create_node(n, context=ctx) for n in names]
        topics = ["/bench/hop_ab", "/bench/hop_bc", "/bench/hop_ca"]
        pubs = [nd.create_publisher(Float64, topics[i], _qos()) for i, nd in enumerate(nodes)]
        state = {"n": 0}
        raw = kind == "shared_wait_set"

        def relay(i: int) -> Any:
            pub = pubs[i]
            if i == 0:
                def cb(m: Any) -> None:           # node a receives c's message: one cycle done
                    state["n"] += 1
                    pub.publish(m)
            else:
                def cb(m: Any) -> None:
                    pub.publish(m)
            return cb

        # node i subscribes to the topic of node i-1
        subs = [nd.create_subscription(Float64, topics[(i - 1) % 3], relay(i), _qos(), raw=raw)
                for i, nd in enumerate(nodes)]
        if kind == "events":
            from rclpy.experimental.events_executor import EventsExecutor

            ex: Any = EventsExecutor(context=ctx)
        else:
            ex = SingleThreadedExecutor(context=ctx)
        for nd in nodes:                                # entities created before add_node
            ex.add_node(nd)
        deadline = time.monotonic() + 10.0
        while any(p.get_subscription_count() < 1 for p in pubs) and time.monotonic() < deadline:
            time.sleep(0.01)
        pubs[0].publish(Float64())
        if kind == "shared_wait_set":
            ws = _rclpy.WaitSet(3, 0, 0, 0, 0, 0, ctx.handle)

            def turn() -> None:
                ws.clear_entities()
                for s in subs:
                    ws.add_subscription(s.handle)
                ws.wait(100_000_000)
                ready = ws.get_ready_entities("subscription")
                for s in subs:
                    if s.handle.pointer in ready:
                        while True:
                            got = s.handle.take_message(s.msg_type, True)
                            if got is None:
                                break
                            s.callback(got[0])
        else:
            def turn() -> None:
                ex.spin_once(timeout_sec=0.1)
        t_warm = time.monotonic() + 0.3
        while time.monotonic() < t_warm:
            turn()
        n0, t0 = state["n"], time.monotonic()
        t_end = t0 + duration_s
        while time.monotonic() < t_end:
            turn()
        rate = (state["n"] - n0) / (time.monotonic() - t0)
        ex.shutdown()
        for nd in nodes:
            nd.destroy_node()
        return rate
    finally:
        rclpy.try_shutdown(context=ctx)


if __name__ == "__main__":
    if sys.argv[1:] == ["pong"]:
        raise SystemExit(_pong())
    raise SystemExit("usage: python -m magsat_ros.bench.rclpy_loops pong")
