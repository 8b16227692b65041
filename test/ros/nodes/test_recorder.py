"""Recorder node on a live graph (a deterministic publisher process with assorted standard types, /clock,
a best-effort topic and a late-joining topic). Truths: the publisher's own sent counts and values, the
/clock values it published, rosbags' strict reader, and a second run of the same sequence."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from magsat_ros.bag.digest import bag_digest
from magsat_ros.bag.load import load_bag
from magsat_ros.bag.reader import BagReader
from magsat_ros.bag.repair import repair_bag
from magsat_ros.ros.nodes.recorder import start_recorder, stop_recorder

GEN = Path(__file__).resolve().parents[2] / "bag" / "rosgen.py"
STEPS = 120
STEP_NS = 500_000_000


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return env


def _publish(env: dict[str, str], float_subscribers: int = 1) -> dict[str, int]:
    cmd = [sys.executable, str(GEN), str(STEPS), "--late", "--float-subscribers", str(float_subscribers)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-500:]
    return json.loads([ln for ln in out.stdout.splitlines() if ln.startswith("{")][-1])


@pytest.fixture(scope="module")
def runs(tmp_path_factory, module_ros_domains):
    """Run 1: recorder stopped by SIGTERM. Run 2: the same sequence, recorder SIGKILLed after a flush."""
    tmp = tmp_path_factory.mktemp("rec")
    env = _env(module_ros_domains.new())
    p1 = start_recorder(tmp / "run1", env=env, expect=(), extra_args=["--expect", "/gen/imu:sensor_msgs/msg/Imu:best_effort"])
    pw = start_recorder(tmp / "wall", env=env, expect=(), extra_args=["--clock", "wall", "--topics", "^/gen/float$"])
    try:
        sent1 = _publish(env, float_subscribers=2)    # both recorders matched before the first message
    finally:
        p1.send_signal(signal.SIGTERM)
        stats1 = stop_recorder(p1)
        stop_recorder(pw)
    p2 = start_recorder(tmp / "run2", env=env, expect=(), extra_args=["--param", "bag_flush_period_s=0.2"])
    try:
        sent2 = _publish(env)
        time.sleep(1.0)   # > flush period: everything received is in closed chunks
    finally:
        p2.kill()
        p2.communicate()
    return tmp, sent1, stats1, sent2


def test_every_published_message_is_in_the_bag(runs) -> None:
    tmp, sent, stats, _ = runs
    r = BagReader(tmp / "run1")
    assert not r.truncated
    for topic, n in sent.items():
        assert r.topics[topic].count == n, topic
        assert stats["topics"][topic]["received"] == n and stats["topics"][topic]["lost"] == 0
    assert r.topics["/late/string"].count == STEPS - STEPS // 2   # the late joiner, discovered mid-run


def test_schema_names_and_qos_follow_the_publishers(runs) -> None:
    """/gen/imu was pre-subscribed (--expect) before its publisher existed; its offered QoS still comes from
    the publisher's discovery data (best effort; DDS discovery does not carry history/depth: 'unknown')."""
    tmp = runs[0]
    r = BagReader(tmp / "run1")
    offered = r.topics["/gen/imu"].offered_qos_profiles
    assert "history: unknown" in offered and "reliability: best_effort" in offered
    assert r.topics["/gen/imu"].type == "sensor_msgs/msg/Imu"
    assert r.topics["/gen/diag"].type == "diagnostic_msgs/msg/DiagnosticArray"
    assert r.topics["/clock"].type == "rosgraph_msgs/msg/Clock"
    assert "best_effort" in r.topics["/gen/imu"].offered_qos_profiles
    assert "reliable" in r.topics["/gen/float"].offered_qos_profiles


def test_bag_from_a_live_run_fully_deserializes_with_rosbags_and_mcap(runs) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    tmp, sent, _, _ = runs
    with AnyReader([tmp / "run1"]) as ar:
        n = 0
        for conn, _t, raw in ar.messages():
            ar.deserialize(raw, conn.msgtype)
            n += 1
        assert n == sum(c.msgcount for c in ar.connections) and n >= sum(sent.values())
    with open(next((tmp / "run1").glob("*.mcap")), "rb") as f:
        vals = [d.vector.x for _s, c, _m, d in make_reader(f, decoder_factories=[DecoderFactory()])
                .iter_decoded_messages(topics=["/gen/vec"], log_time_order=False)]
    assert vals == [float(k) for k in range(STEPS)]


def test_log_time_is_simulation_time_from_clock(runs) -> None:
    tmp = runs[0]
    d = load_bag(tmp / "run1", ["/clock", "/gen/float"])
    clock_ns = d["/clock"]["clock.sec"] * 1_000_000_000 + d["/clock"]["clock.nanosec"]
    np.testing.assert_array_equal(clock_ns, np.arange(STEPS) * STEP_NS)
    np.testing.assert_array_equal(d["/clock"]["log_time_ns"], clock_ns)
    # other topics carry the latest /clock received before them (middleware receive stamps): the publisher sends
    # /clock k just before the step-k messages and the steps are 2 ms apart, so the step is exact but for rare
    # receive jitter (allowed: 1 % of messages, by one step)
    k = (d["/gen/float"]["data"] / 0.25).round().astype(int)
    lt = d["/gen/float"]["log_time_ns"]
    lag = k - lt // STEP_NS
    assert np.all(lt % STEP_NS == 0) and np.all(np.abs(lag) <= 1), np.unique(lag, return_counts=True)
    assert np.mean(lag == 0) >= 0.99, np.unique(lag, return_counts=True)
    # receive (wall) time is kept too: increasing, in the Unix epoch
    rt = d["/gen/float"]["receive_time_ns"]
    assert np.all(np.diff(rt) > 0) and abs(rt[0] / 1e9 - time.time()) < 3600


def test_clock_wall_logs_the_receive_time(runs) -> None:
    d = load_bag(runs[0] / "wall")["/gen/float"]
    assert len(d["data"]) == STEPS
    np.testing.assert_array_equal(d["log_time_ns"], d["receive_time_ns"])
    assert abs(d["t_s"][0] - time.time()) < 3600


def test_same_sequence_gives_the_same_digest_and_sigkill_loses_nothing_flushed(runs) -> None:
    tmp, sent1, _, sent2 = runs
    assert sent1 == sent2
    r2 = BagReader(tmp / "run2")
    assert r2.truncated                       # killed: no summary, no footer
    assert all(r2.topics[t].count == n for t, n in sent2.items())
    d1 = bag_digest(tmp / "run1")
    assert bag_digest(r2)["sha256"] == d1["sha256"]
    repair_bag(tmp / "run2")
    r3 = BagReader(tmp / "run2")
    assert not r3.truncated and bag_digest(r3)["sha256"] == d1["sha256"]


def test_recorder_refuses_to_overwrite_an_existing_bag(runs, ros_domain) -> None:
    tmp = runs[0]
    out = subprocess.run([sys.executable, "-m", "magsat_ros.ros.nodes.recorder", str(tmp / "run1")],
                         capture_output=True, text=True, env=_env(ros_domain), timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().endswith("exists already, not overwriting") and out.stderr.count("\n") == 1


@pytest.mark.parametrize("address, needle", [("abc", "expected HOST:PORT with PORT in [1, 65535], got 'abc'"),
                                             ("127.0.0.1:0", "got '127.0.0.1:0'"), ("busy", "cannot serve on")])
def test_a_bad_or_busy_foxglove_address_is_one_line_and_no_bag(tmp_path: Path, address: str, needle: str) -> None:
    """`recorder BAG --foxglove HOST:PORT`: a malformed address, a port out of range or a port in use gets one
    line naming it, exit 2, and the bag is not created."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        if address == "busy":
            address = f"127.0.0.1:{s.getsockname()[1]}"
        r = subprocess.run([sys.executable, "-m", "magsat_ros.ros.nodes.recorder", str(tmp_path / "bag"),
                            "--foxglove", address], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and needle in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "bag").exists()
