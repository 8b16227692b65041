"""Deterministic test publisher (run as a subprocess by the recorder/replay tests; not a test module).

``python rosgen.py STEPS [--late] [--period S] [--float-subscribers N]``: waits for a subscriber on every topic
(N on /gen/float, default 1: a second recorder of that topic alone), then for each step k
publishes /clock = k * 0.5 s and one message on each topic, the values a function of k only (so two runs
publish identical bytes). With --late, a topic /late/string appears only after half the steps. Prints the
number sent per topic as JSON on stdout at the end.
"""
from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, String

STEP_NS = 500_000_000


def make(k: int) -> dict[str, object]:
    t_sec, t_nsec = divmod(k * STEP_NS, 1_000_000_000)
    c = Clock()
    c.clock.sec, c.clock.nanosec = t_sec, t_nsec
    imu = Imu()
    imu.header.stamp.sec, imu.header.stamp.nanosec = t_sec, t_nsec
    imu.header.frame_id = "B"
    imu.angular_velocity.x = 0.001 * k
    imu.orientation_covariance = [float(k + i) for i in range(9)]
    v = Vector3Stamped()
    v.header.stamp.sec = t_sec
    v.vector.x, v.vector.y, v.vector.z = float(k), -float(k), 0.5 * k
    pose = PoseStamped()
    pose.pose.position.x = 2.0 * k
    pose.pose.orientation.w = 1.0
    odo = Odometry()
    odo.child_frame_id = "B"
    odo.twist.twist.angular.y = -0.001 * k
    d = DiagnosticArray()
    d.status = [DiagnosticStatus(level=DiagnosticStatus.OK, name="fsw", message=f"step {k}",
                                 values=[KeyValue(key="k", value=str(k))])]
    return {"/clock": c, "/gen/float": Float64(data=0.25 * k), "/gen/imu": imu, "/gen/vec": v, "/gen/pose": pose,
            "/gen/odom": odo, "/gen/diag": d}


def main() -> None:
    steps = int(sys.argv[1])
    late = "--late" in sys.argv
    period = float(sys.argv[sys.argv.index("--period") + 1]) if "--period" in sys.argv else 0.002
    rclpy.init()
    node = rclpy.create_node("rosgen")
    rel = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    proto = make(0)
    pubs = {name: node.create_publisher(type(msg), name, qos_profile_sensor_data if name == "/gen/imu" else rel)
            for name, msg in proto.items()}
    n_float = int(sys.argv[sys.argv.index("--float-subscribers") + 1]) if "--float-subscribers" in sys.argv else 1
    need = {name: (n_float if name == "/gen/float" else 1) for name in pubs}
    deadline = time.monotonic() + 60
    while any(p.get_subscription_count() < need[n] for n, p in pubs.items()) and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.3)
    sent = {n: 0 for n in pubs}
    late_pub = None
    for k in range(steps):
        if late and k == steps // 2:
            late_pub = node.create_publisher(String, "/late/string", rel)
            sent["/late/string"] = 0
            while late_pub.get_subscription_count() == 0 and time.monotonic() < deadline + 20:
                time.sleep(0.02)
            time.sleep(0.2)
        for name, msg in make(k).items():
            pubs[name].publish(msg)
            sent[name] += 1
        if late_pub is not None:
            late_pub.publish(String(data=f"late {k}"))
            sent["/late/string"] += 1
        time.sleep(period)
    time.sleep(0.3)
    print(json.dumps(sent), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
