"""Replay into a live graph: a recorder listening to the replay gets the recorded topics back, byte for byte,
at the recorded simulation times; topic filter, remap, start offset and duration select what they say.
Truths: the original bag (recorded from a deterministic publisher process) and its payload digest."""
from __future__ import annotations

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
from magsat_ros.ros.nodes.recorder import start_recorder, stop_recorder

GEN = Path(__file__).resolve().parents[2] / "bag" / "rosgen.py"
STEPS = 80
STEP_S = 0.5
RATE = 50.0          # 40 s of simulation time in 0.8 s


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return env


def _replay(env, *args: str) -> None:
    out = subprocess.run([sys.executable, "-m", "magsat_ros.ros.nodes.replay", *args, "--wait-subscribers"],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-800:]


def _count_in_metadata(bag: Path, topic: str) -> int:
    import yaml

    try:
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return 0
    return sum(t["message_count"] for t in meta["topics_with_message_count"] if t["topic_metadata"]["name"] == topic)


@pytest.fixture(scope="module")
def bags(tmp_path_factory, module_ros_domains):
    tmp = tmp_path_factory.mktemp("replay")
    env = _env(module_ros_domains.new())
    rec = start_recorder(tmp / "orig", env=env, expect=(), extra_args=["--exclude", "^/(rosout|parameter_events)$"])
    try:
        out = subprocess.run([sys.executable, str(GEN), str(STEPS), "--period", "0.005"], env=env,
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr[-500:]
    finally:
        stop_recorder(rec)
    env2 = _env(module_ros_domains.new())
    rec = start_recorder(tmp / "replayed", env=env2, expect=(), extra_args=["--exclude", "^/(rosout|parameter_events)$"])
    try:
        _replay(env2, str(tmp / "orig"), "--rate", str(RATE))
    finally:
        stop_recorder(rec)
    rec = start_recorder(tmp / "window", env=env2, expect=(), extra_args=["--topics", "^/(clock|other)$"])
    try:
        _replay(env2, str(tmp / "orig"), "--rate", str(RATE), "--topics", "/clock", "/gen/float",
                "--remap", "/gen/float:=/other", "--start-offset", "10", "--duration", "20")
    finally:
        stop_recorder(rec)
    rec = start_recorder(tmp / "loop", env=env2, expect=(), extra_args=["--topics", "^/other$"])
    try:
        loop = subprocess.Popen([sys.executable, "-m", "magsat_ros.ros.nodes.replay", str(tmp / "orig"), "--rate", str(RATE),
                                 "--topics", "/gen/float", "--remap", "/gen/float:=/other", "--duration", "5", "--loop",
                                 "--wait-subscribers"], env=env2, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        # ~0.1 s of wall time per pass once started; the recorder's metadata.yaml (rewritten every flush) shows
        # when at least three passes are in
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and _count_in_metadata(tmp / "loop", "/other") < 33:
            time.sleep(0.2)
        loop.send_signal(signal.SIGINT)
        _out, err = loop.communicate(timeout=30)
        assert loop.returncode == 0, err[-500:]
    finally:
        stop_recorder(rec)
    return tmp


def test_loop_repeats_the_window_until_interrupted(bags) -> None:
    vals = load_bag(bags / "loop")["/other"]["data"]
    window = 0.25 * np.arange(0, 11)          # 5 s of log time from the start: steps 0..10
    passes = len(vals) // len(window)
    assert passes >= 3
    np.testing.assert_array_equal(vals[: passes * len(window)], np.tile(window, passes))


def test_replay_reproduces_every_recorded_topic_byte_for_byte(bags) -> None:
    orig, rep = BagReader(bags / "orig"), BagReader(bags / "replayed")
    assert set(rep.topics) == set(orig.topics)
    assert {n: t.count for n, t in rep.topics.items()} == {n: t.count for n, t in orig.topics.items()}
    assert all(t.type == orig.topics[n].type for n, t in rep.topics.items())
    assert bag_digest(rep)["sha256"] == bag_digest(orig)["sha256"]


def test_replay_keeps_the_recorded_simulation_times(bags) -> None:
    a = load_bag(bags / "orig", ["/gen/vec", "/clock"])
    b = load_bag(bags / "replayed", ["/gen/vec", "/clock"])
    np.testing.assert_array_equal(b["/clock"]["log_time_ns"], a["/clock"]["log_time_ns"])
    # the recorder stamps each message with the latest /clock received before it; the replay sends them in the
    # original order, 10 ms of wall time apart per step at this rate, so the stamps agree (1 % slack for jitter)
    assert np.mean(b["/gen/vec"]["log_time_ns"] == a["/gen/vec"]["log_time_ns"]) >= 0.99
    # and the wall-clock pacing follows the rate: recorded span / RATE (generous bound for a loaded machine)
    span_wall = (b["/clock"]["receive_time_ns"][-1] - b["/clock"]["receive_time_ns"][0]) / 1e9
    span_sim = (STEPS - 1) * STEP_S
    assert span_sim / RATE * 0.9 < span_wall < span_sim / RATE * 3.0


def test_topic_filter_remap_offset_and_duration_select_the_window(bags) -> None:
    w = load_bag(bags / "window")
    assert set(w) == {"/clock", "/other"}
    # /gen/float at step k carries 0.25 k; start offset 10 s -> step 20, duration 20 s -> through step 60
    np.testing.assert_array_equal(w["/other"]["data"], 0.25 * np.arange(20, 61))
    clock_s = w["/clock"]["clock.sec"] + w["/clock"]["clock.nanosec"] / 1e9
    np.testing.assert_allclose(clock_s, STEP_S * np.arange(20, 61))


@pytest.mark.parametrize("args, needle", [(["NOPE"], "no such bag"), (["BAG", "--rate", "0"], "must be > 0"),
                                           (["BAG", "--topics", "/nope"], "'/nope' is not in"),
                                           (["BAG", "--remap", "gen:=x"], "expected /from:=/to")])
def test_replay_refuses_bad_input_with_one_line(bags, tmp_path: Path, args, needle, ros_domain) -> None:
    args = [{"NOPE": str(tmp_path / "nope"), "BAG": str(bags / "orig")}.get(a, a) for a in args]
    out = subprocess.run([sys.executable, "-m", "magsat_ros.ros.nodes.replay", *args], capture_output=True, text=True,
                         env=_env(ros_domain), timeout=60)
    assert out.returncode == 2 and needle in out.stderr and out.stderr.count("\n") == 1, out.stderr


def _clockless_bag(path: Path, n: int) -> Path:
    """A bag of /gen/float only (no /clock), message k at log time 0.5 k s carrying 0.25 k."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    from magsat_ros.bag.writer import BagWriter

    with BagWriter(path) as w:
        t = w.add_topic("/gen/float", "std_msgs/msg/Float64")
        for k in range(n):
            w.write(t, k * STEP_NS, serialize_message(Float64(data=0.25 * k)))
    return path


STEP_NS = int(STEP_S * 1e9)


def test_replay_of_a_bag_without_clock_synthesizes_it_at_every_log_time(tmp_path: Path, ros_domain: int) -> None:
    """Truth: the log times written into the bag. The replayed run, recorded, holds /clock = each log time once,
    and /gen/float unchanged, each stamped (by the recorder, from /clock) with its original log time."""
    n = 40
    src = _clockless_bag(tmp_path / "noclock", n)
    env = _env(ros_domain)
    rec = start_recorder(tmp_path / "out", env=env, expect=(), extra_args=["--topics", "^/(clock|gen/float)$"])
    try:
        _replay(env, str(src), "--rate", str(RATE))
    finally:
        stop_recorder(rec)
    out = load_bag(tmp_path / "out")
    clock_ns = out["/clock"]["clock.sec"].astype(np.int64) * 1_000_000_000 + out["/clock"]["clock.nanosec"]
    np.testing.assert_array_equal(clock_ns, STEP_NS * np.arange(n))
    np.testing.assert_array_equal(out["/gen/float"]["data"], 0.25 * np.arange(n))
    assert np.mean(out["/gen/float"]["log_time_ns"] == STEP_NS * np.arange(n)) >= 0.95


def test_replay_exclude_leaves_out_the_matching_topics_only(bags, tmp_path: Path, ros_domain: int) -> None:
    """Truth: the original bag. ``--exclude`` drops exactly the matching topic; every other topic is replayed
    with its original count and bytes."""
    env = _env(ros_domain)
    rec = start_recorder(tmp_path / "out", env=env, expect=(), extra_args=["--exclude", "^/(rosout|parameter_events)$"])
    try:
        _replay(env, str(bags / "orig"), "--rate", str(RATE), "--exclude", "^/gen/float$")
    finally:
        stop_recorder(rec)
    orig, got = BagReader(bags / "orig"), BagReader(tmp_path / "out")
    assert "/gen/float" in orig.topics and "/gen/float" not in got.topics
    assert {n: t.count for n, t in got.topics.items()} == {n: t.count for n, t in orig.topics.items()
                                                           if n != "/gen/float"}
    d_orig, d_got = bag_digest(orig)["topics"], bag_digest(got)["topics"]
    assert all(d_got[n]["sha256"] == d_orig[n]["sha256"] for n in d_got)
