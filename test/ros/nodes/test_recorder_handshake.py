"""The start-up handshake of a recorded lockstep run, plant side: a recorder whose subscriptions never match.

A real plant process (``wait_for_recorder:=true``, as ``magsat launch --record`` starts it) joins a graph this
test builds in-process: ir_scanner and gyro stand-ins subscribe to the truth, an fsw stand-in offers the
actuator commands, and a node named ``recorder`` publishes its latched status with every matched-publisher
count at zero and subscribes to nothing (a recorder that cannot match). Truth: the plant must never publish
step 0 (a recorded run that started here would lose its first steps silently); it must stop within
``recorder_match_timeout_s`` plus its start-up, exit 3 (a node failure) and name the recorder and the topics.
"""
from __future__ import annotations

import subprocess
import sys
import time

from magsat_ros.core.params import default_config_path

PY = sys.executable
MATCH_TIMEOUT_S = 1.0


def test_a_plant_waiting_for_a_recorder_that_never_matches_stops_naming_it_and_publishes_nothing(
        ros_domains, procs, monkeypatch) -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Vector3Stamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from magsat_ros.ros.nodes.recorder import STATUS_QOS
    from magsat_ros.ros.runtime.interface import NOT_RECORDED, STATUS_TOPIC, TOPIC_TABLE
    from magsat_ros.ros.runtime.qos import COMMAND, TELEMETRY

    domain = ros_domains.new()
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        got: list[int] = []
        nodes = {n: rclpy.create_node(n, context=ctx) for n in ("ir_scanner", "gyro", "fsw", "recorder")}
        for n in ("ir_scanner", "gyro"):
            nodes[n].create_subscription(Odometry, "/magsat/truth/odom", lambda m: got.append(m.header.stamp.sec),
                                         TELEMETRY)
        keep = [nodes["fsw"].create_publisher(JointState, "/magsat/cmd/joints", COMMAND),
                nodes["fsw"].create_publisher(Vector3Stamped, "/magsat/cmd/coil_dipole", COMMAND)]
        status = nodes["recorder"].create_publisher(DiagnosticArray, STATUS_TOPIC, STATUS_QOS)
        msg = DiagnosticArray()
        msg.status = [DiagnosticStatus(name="recorder", values=[
            KeyValue(key=r["topic"], value="0") for r in TOPIC_TABLE
            if r["kind"] == "topic" and r["topic"] not in NOT_RECORDED])]
        status.publish(msg)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        for n in nodes.values():
            ex.add_node(n)
        plant = procs.popen([PY, "-m", "magsat_ros.ros.nodes.plant", "--ros-args", "--params-file",
                             str(default_config_path()), "-p", "use_sim_time:=true", "-p", "lockstep:=true",
                             "-p", "wait_for_recorder:=true", "-p", f"recorder_match_timeout_s:={MATCH_TIMEOUT_S}"],
                            env=ros_domains.env(domain), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
        t0 = time.monotonic()
        while plant.poll() is None and not got and time.monotonic() - t0 < 90.0:
            ex.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 0.5                  # anything still in flight
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        assert not got, f"the plant published step(s) {sorted(set(got))} without the recorder's matches"
        code = plant.wait(timeout=30)
        err = plant.stderr.read()
        assert code == 3, err[-2000:]
        line = [ln for ln in err.splitlines() if "recorder_match_timeout_s" in ln]
        assert line and "recorder: not matched within recorder_match_timeout_s = 1 s on" in line[-1], err[-2000:]
        assert "/magsat/truth/odom" in line[-1] and "/magsat/sensors/ir" in line[-1], line[-1]
        del keep
        ex.shutdown()
    finally:
        rclpy.shutdown(context=ctx)
