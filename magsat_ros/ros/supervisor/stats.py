"""The supervisor's side of /magsat/stats: a small rclpy node in the ``magsat launch`` process.

``StatsListener(domain)`` joins the graph's ROS domain (localhost discovery, as the children) in a context of
its own (no rclpy signal handlers: the supervisor keeps SIGINT/SIGTERM), subscribes to the nodes' statistics
and failure records and queues them; ``take(callback, settle_s)`` hands each queued record to ``callback`` as
``{"node": <the status name>, <key>: <JSON-decoded value>, ...}`` from the caller's thread. Nothing is parsed
from a child's stdout or stderr.
"""
from __future__ import annotations

import json
import os
import time
from typing import Any, Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from ..runtime.interface import STATS_READER, STATS_TOPIC
from ..runtime.qos import STATS

__all__ = ["StatsListener", "decode_record"]

NODE_NAME = STATS_READER


def decode_record(status: Any) -> dict[str, Any]:
    """One DiagnosticStatus of /magsat/stats -> {"node": name, key: value, ...} (values JSON-decoded)."""
    rec: dict[str, Any] = {"node": status.name}
    for kv in status.values:
        try:
            rec[kv.key] = json.loads(kv.value)
        except json.JSONDecodeError:
            rec[kv.key] = kv.value
    return rec


class StatsListener:
    def __init__(self, domain: int) -> None:
        self.context = Context()
        saved = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"     # read when the context starts
        try:
            rclpy.init(context=self.context, domain_id=int(domain), signal_handler_options=SignalHandlerOptions.NO)
        finally:
            if saved is None:
                os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
            else:
                os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = saved
        self.node = rclpy.create_node(NODE_NAME, context=self.context, start_parameter_services=False)
        self.queue: list[dict[str, Any]] = []
        self.node.create_subscription(DiagnosticArray, STATS_TOPIC, self._on_msg, STATS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_msg(self, msg: Any) -> None:
        self.queue.extend(decode_record(st) for st in msg.status)

    def take(self, callback: Callable[[dict[str, Any]], None], settle_s: float = 0.0) -> None:
        """Spin without waiting (or, with ``settle_s``, until no record came for that long), then hand over."""
        quiet_since = time.monotonic()
        while True:
            n = len(self.queue)
            self.executor.spin_once(timeout_sec=0.0 if settle_s <= 0.0 else 0.02)
            if len(self.queue) > n:
                quiet_since = time.monotonic()
                continue
            if settle_s <= 0.0 or time.monotonic() - quiet_since >= settle_s:
                break
        records, self.queue = self.queue, []
        for rec in records:
            callback(rec)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
