"""A foreign node that publishes bad messages straight onto the fsw's ground-command topics.

``python bad_publisher.py OUT.json``: waits until the fsw subscribes to every ground topic, waits for the
plant's first /clock (the graph is stepping), publishes each bad message of BAD (0.02 s apart, reliable, the
commands' QoS), writes the list it sent to OUT.json and exits.
"""
from __future__ import annotations

import json
import math
import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String

from magsat_ros.ros.runtime.qos import CLOCK, COMMAND

G = "/magsat/ground/"
BAD: list[tuple[str, str, object]] = []
for topic in ("boom_length", "pitch_bias", "rollyaw_error_bound", "dump_band"):
    for v in (math.nan, math.inf, -math.inf, 1.0e9, -1.0e9, 1.0e308):
        BAD.append((topic, "float", v))
for s in ("warp", "", "mission; standby", "x" * 1000, "\u00e9t\u00e9"):
    BAD.append(("fsw_mode", "string", s))


def main() -> int:
    out = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node("bad_publisher")
    pubs = {t: node.create_publisher(String if k == "string" else Float64, G + t, COMMAND) for t, k, _ in BAD}
    seen = {"clock": 0}
    node.create_subscription(Clock, "/clock", lambda m: seen.__setitem__("clock", seen["clock"] + 1), CLOCK)
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and (any(p.get_subscription_count() == 0 for p in pubs.values())
                                           or seen["clock"] < 1):
        rclpy.spin_once(node, timeout_sec=0.05)
    if seen["clock"] < 1:
        sys.stderr.write("bad_publisher: graph not found\n")
        return 1
    sent = []
    for topic, kind, v in BAD:
        msg = String(data=v) if kind == "string" else Float64(data=float(v))
        pubs[topic].publish(msg)
        sent.append([topic, v if kind == "string" else repr(v)])
        t_end = time.monotonic() + 0.02
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.01)
    time.sleep(0.5)
    with open(out, "w", encoding="utf-8") as fh:
        json.dump(sent, fh)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
