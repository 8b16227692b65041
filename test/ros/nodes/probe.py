"""Test helper process: listens to every documented topic of a running graph and writes what it saw (JSON).

``python probe.py OUT.json --until-step N [--inject NAME=VALUE@STEP] [--timeout S]``; run with the graph's
ROS_DOMAIN_ID. Truth, torque, environment samples are kept per control step; statuses as their last value and
the first one that acknowledges an injected command. The injection publishes straight onto the ground-command
topic (bypassing the console's checks), as a misbehaving node could.
"""
from __future__ import annotations

import argparse
import json
import re
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from magsat_ros.ros.runtime import conversions as cv
from magsat_ros.ros.runtime.interface import TOPIC_TABLE, message_type
from magsat_ros.ros.runtime.qos import COMMAND


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--until-step", type=int, required=True)
    ap.add_argument("--inject", default=None)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--only", default=None, help="listen only to topics matching this regular expression")
    ns = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("probe")
    dt = 1.0
    counts: dict[str, int] = {}
    data: dict[str, dict[int, list[float]]] = {"odom": {}, "joints": {}, "torque": {}, "wind": {}, "euler": {}}
    dens: list[float] = []
    status: dict[str, dict[str, str]] = {}
    acks: list[dict[str, str]] = []
    history: list[list] = []
    state = {"max_k": -1}

    def cb(topic: str):
        def f(m):
            counts[topic] = counts.get(topic, 0) + 1
            if topic == "/magsat/truth/odom":
                k = cv.step_of(m.header.stamp, dt)
                p, t = m.pose.pose, m.twist.twist
                data["odom"][k] = [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w,
                                   t.angular.x, t.angular.y, t.angular.z]
                state["max_k"] = max(state["max_k"], k)
                state["last"] = time.monotonic()
            elif topic == "/magsat/truth/joints":
                data["joints"][cv.step_of(m.header.stamp, dt)] = [m.position[1], m.velocity[0]]
            elif topic == "/magsat/truth/external_torque":
                w = m.wrench.torque
                data["torque"][cv.step_of(m.header.stamp, dt)] = [w.x, w.y, w.z]
            elif topic == "/magsat/environment/relative_wind":
                data["wind"][cv.step_of(m.header.stamp, dt)] = [m.vector.x, m.vector.y, m.vector.z]
            elif topic == "/magsat/truth/euler_BO":
                data["euler"][cv.step_of(m.header.stamp, dt)] = [m.vector.x, m.vector.y, m.vector.z]
            elif topic == "/magsat/environment/density":
                dens.append(m.data)
            elif topic.endswith("/status"):
                d = cv.diagnostics_to_dict(m)
                status[topic] = d
                if topic == "/magsat/fsw/status":
                    if ns.only:                    # listening to the status alone: its step is the clock
                        state["max_k"] = max(state["max_k"], int(d.get("step", "-1")))
                        state["last"] = time.monotonic()
                    history.append([int(d.get("step", "-1")), d.get("dump_active") == "true",
                                    d.get("coil_x_firing") == "true" or d.get("coil_z_firing") == "true"])
                if topic == "/magsat/fsw/status" and d.get("command_count", "0") != "0":
                    if not acks or acks[-1].get("command_count") != d.get("command_count"):
                        acks.append(d)
        return f

    qos_be = QoSProfile(depth=2000, reliability=ReliabilityPolicy.BEST_EFFORT)
    for row in TOPIC_TABLE:
        if row["kind"] != "topic" or row["topic"].startswith("/magsat/ground/"):
            continue
        if ns.only and not re.search(ns.only, row["topic"]):
            continue
        q = qos_be                                   # best effort matches reliable writers too, never throttles them
        node.create_subscription(message_type(row["type"]), row["topic"], cb(row["topic"]), q)
    inject = None
    if ns.inject:
        spec, at = ns.inject.split("@")
        name, value = spec.split("=")
        inject = (name, float(value), int(at))
        topic, mtype, *_ = cv.GROUND_COMMANDS[name]
        pub = node.create_publisher(mtype, topic, COMMAND)
    deadline = time.monotonic() + ns.timeout
    injected = False
    while time.monotonic() < deadline and state["max_k"] < ns.until_step:
        if "last" in state and time.monotonic() - state["last"] > 20.0:
            break                                  # the graph has ended (its last sample may be lost)
        rclpy.spin_once(node, timeout_sec=0.05)
        if inject and not injected and state["max_k"] >= inject[2]:
            from std_msgs.msg import Float64

            pub.publish(Float64(data=inject[1]))
            injected = True
    t_end = time.monotonic() + 1.0
    while time.monotonic() < t_end:
        rclpy.spin_once(node, timeout_sec=0.05)
    out = {"counts": counts, "data": {k: {str(s): v for s, v in d.items()} for k, d in data.items()},
           "density": dens, "status": status, "acks": acks, "fsw_history": history, "max_k": state["max_k"]}
    with open(ns.out, "w", encoding="utf-8") as f:
        json.dump(out, f)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
