"""A real ir_scanner process fed by this test in every arrival order of its two truth topics (domain 170).

The ir_scanner sleeps on /magsat/truth/joints only and takes /magsat/truth/odom (published just before it by
the plant) on every loop turn; while it holds half a step (``SensorNode.partial``) it waits on both. Whatever
the order and spacing of the two messages, each step must be answered exactly once, with that step's stamp,
and the answer must be the sensor model's reading of the state sent (checked against ``core.sensors``).
"""
from __future__ import annotations

import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

from magsat_ros.core.params import default_config_path, load_params

PY = sys.executable


def test_partial_is_true_only_for_a_half_received_unanswered_step() -> None:
    """The predicate the loop uses to decide whether the follower topic must wake it."""
    from magsat_ros.ros.runtime.node import SensorNode

    def p(odom, joints, last_k, needs_joints=True):
        return SensorNode.partial(SimpleNamespace(_odom=odom, _joints=joints, last_k=last_k,
                                                  needs_joints=needs_joints))

    assert p({5: ()}, {}, 4) and p({}, {5: ()}, 4) and p({5: ()}, {4: ()}, 4)
    assert not p({5: ()}, {5: ()}, 4)          # complete: answered on the spot
    assert not p({4: ()}, {}, 4)               # a re-send of the answered step
    assert not p({}, {}, -1)                   # nothing yet
    assert not p({5: ()}, {}, 4, needs_joints=False)   # the gyro has one topic


@pytest.fixture()
def ir_process(ros_domains, procs):
    domain = ros_domains.new()
    proc = procs.popen([PY, "-m", "magsat_ros.ros.nodes.ir_scanner", "--ros-args", "--params-file",
                        str(default_config_path()), "-p", "use_sim_time:=true"], env=ros_domains.env(domain),
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    proc.domain = domain
    return proc


def test_every_arrival_order_of_odom_and_joints_is_answered_once_with_the_model_reading(ir_process, monkeypatch
                                                                                       ) -> None:
    import rclpy
    from geometry_msgs.msg import Vector3Stamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from magsat_ros.core.dynamics import E_R, E_V, IH, IQ, IW, NE, NX, RPM_PER_RAD_S
    from magsat_ros.core.sensors import NoiseStream, measure_row, sensor_vector
    from magsat_ros.ros.runtime import conversions as cv
    from magsat_ros.ros.runtime.qos import TELEMETRY
    from magsat_ros.ros.runtime.wire import hot_layouts
    from magsat_ros.sim.plant import CHUNK_STEPS

    p = load_params()
    dt = float(p["control_period_s"])
    jw = float(p["wheel_inertia_kg_m2"])
    sp = sensor_vector(p)
    noise = NoiseStream(int(p["seed"]))
    w = hot_layouts()
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ir_process.domain)
    try:
        node = rclpy.create_node("arrival_order_feeder", context=ctx)
        pub_odom = node.create_publisher(Odometry, "/magsat/truth/odom", TELEMETRY)
        pub_joints = node.create_publisher(JointState, "/magsat/truth/joints", TELEMETRY)
        got: dict[int, list[tuple[float, float]]] = {}

        def on_ir(m: Vector3Stamped) -> None:
            got.setdefault(cv.step_of(m.header.stamp, dt), []).append((m.vector.x, m.vector.y))

        sub = node.create_subscription(Vector3Stamped, "/magsat/sensors/ir", on_ir, TELEMETRY)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        t0 = time.monotonic()
        while not (pub_odom.get_subscription_count() and pub_joints.get_subscription_count()
                   and sub.get_publisher_count()):
            assert ir_process.poll() is None, ir_process.stderr.read()[-2000:]
            assert time.monotonic() - t0 < 60.0, "ir_scanner did not come up"
            ex.spin_once(timeout_sec=0.05)
        time.sleep(0.5)                        # its own writer-side match wait (start_match_timeout_s)

        rng = np.random.default_rng(7)
        hold = np.zeros(4)
        expected: dict[int, tuple[float, float]] = {}
        orders = ["odom_then_joints", "joints_then_odom", "joints_then_late_odom", "odom_then_late_joints"]
        n = 48
        for k in range(n):
            # a plausible state: attitude near the orbit frame, wheel at ~2,000 rpm, orbit radius ~6,800 km
            x = np.zeros(NX)
            q = np.array([*(rng.normal(0.0, 0.01, 3)), 1.0])
            x[IQ:IQ + 4] = q / np.linalg.norm(q)
            x[IW:IW + 3] = rng.normal(0.0, 1e-4, 3) + np.array([0.0, -1.1e-3, 0.0])
            x[IH] = jw * (2000.0 / RPM_PER_RAD_S)
            ang = 1.1e-3 * k
            r = 6.8e6 * np.array([np.cos(ang), 0.0, np.sin(ang)])
            v = 7.6e3 * np.array([-np.sin(ang), 0.0, np.cos(ang)])
            omega_rel = x[IH] / jw + x[IW + 1]
            odom, joints = cv.truth_values(x, r, v, omega_rel, 0.0, k, dt)
            # the model's reading of exactly the numbers sent (the node's own path: state from the messages)
            xs, rs, vs = cv.state_from_truth_values(odom, joints, jw)
            row = np.zeros(NE)
            row[E_R:E_R + 3], row[E_V:E_V + 3] = rs, vs
            c, j = divmod(k, CHUNK_STEPS)
            measure_row(xs, row, noise.chunk(c)[j], sp, k, hold)
            expected[k] = (float(hold[0]), float(hold[1]))

            b_odom, b_joints = w["truth"].encode(odom), w["joints"].encode(joints)
            order = orders[k % len(orders)]
            first, second = ((pub_odom, b_odom), (pub_joints, b_joints)) if order.startswith("odom") else \
                ((pub_joints, b_joints), (pub_odom, b_odom))
            first[0].publish(first[1])
            if "late" in order:
                t_late = time.monotonic() + 0.05
                while time.monotonic() < t_late:
                    ex.spin_once(timeout_sec=0.01)
            second[0].publish(second[1])
            t1 = time.monotonic()
            while k not in got:
                assert ir_process.poll() is None, ir_process.stderr.read()[-2000:]
                assert time.monotonic() - t1 < 10.0, f"step {k} ({order}) not answered"
                ex.spin_once(timeout_sec=0.01)
        t_end = time.monotonic() + 0.3         # any duplicate answer would arrive in this window
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.02)
        assert sorted(got) == list(range(n))
        assert all(len(v) == 1 for v in got.values()), {k: len(v) for k, v in got.items() if len(v) != 1}
        for k in range(n):
            assert got[k][0] == pytest.approx(expected[k], abs=1e-12), k
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
