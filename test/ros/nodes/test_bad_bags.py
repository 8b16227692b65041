"""Replay (`magsat-replay`) and diagnosis (`magsat diagnose`) given a corrupt, truncated or foreign bag.

Independent truth: the kind of damage is known by construction (random bytes, a file cut in half, a bag whose
only topic is of an unrelated or unknown type, a directory without any .mcap file, a path that does not
exist). Each tool must say so in exactly one line on stderr, exit with status 2 (the CLI's error status) and
print no Python traceback. Replay starts rclpy only after the bag has been opened, so a refused bag never
reaches the middleware; the session's private ROS domain (test/conftest.py) keeps a stray one private anyway.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from magsat_ros.bag.writer import BagWriter

PY = sys.executable


def _env() -> dict[str, str]:
    """The session's environment: its private domain and localhost-only discovery (set by test/conftest.py)."""
    return dict(os.environ, PYTHONUNBUFFERED="1")


def _good_bag(path: Path, n: int = 200) -> Path:
    """A small complete bag of our own odometry topic (as the graph records it), written with BagWriter."""
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    with BagWriter(path, chunk_size_bytes=4096, custom_data={"epoch_utc": "1979-11-01T00:00:00Z"}) as w:
        t = w.add_topic("/magsat/truth/odom", "nav_msgs/msg/Odometry")
        for k in range(n):
            m = Odometry()
            m.header.stamp.sec = k
            m.pose.pose.orientation.w = 1.0
            w.write(t, k * 1_000_000_000, serialize_message(m))
    return path


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, str]]:
    """name -> (path, word that the one-line message must contain)."""
    d = tmp_path_factory.mktemp("badbags")
    rnd = d / "random.mcap"
    rnd.write_bytes(os.urandom(50_000))
    rnd_dir = d / "random_dir"
    rnd_dir.mkdir()
    (rnd_dir / "random_dir_0.mcap").write_bytes(os.urandom(50_000))
    half = _good_bag(d / "half")
    f = next(half.glob("*.mcap"))
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    nonbag = d / "notabag"
    nonbag.mkdir()
    (nonbag / "readme.txt").write_text("not a bag\n")
    empty = d / "empty.mcap"
    empty.write_bytes(b"")
    # a foreign bag: a valid MCAP/rosbag2 bag whose only topic is of a type this system does not know
    foreign = d / "foreign"
    with BagWriter(foreign, custom_data={"epoch_utc": "1979-11-01T00:00:00Z"}) as w:
        t = w.add_topic("/acme/widget", "acme_msgs/msg/Widget", definition=("ros2msg", "float64 spin\n"),
                        type_hash="RIHS01_" + "0" * 64)
        for k in range(10):
            w.write(t, k * 1_000_000_000, b"\x00\x01\x00\x00" + bytes(8))
    # a bag of unrelated topics of known types (chatter strings)
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    unrelated = d / "unrelated"
    with BagWriter(unrelated, custom_data={"epoch_utc": "1979-11-01T00:00:00Z"}) as w:
        t = w.add_topic("/chatter", "std_msgs/msg/String")
        for k in range(10):
            w.write(t, k * 1_000_000_000, serialize_message(String(data=f"hello {k}")))
    return {"random_file": (rnd, "MCAP"), "random_dir": (rnd_dir, "MCAP"), "half": (half, "truncated"),
            "not_a_bag": (nonbag, "not a bag"), "empty_file": (empty, ""), "missing": (d / "nothere", "no such"),
            "foreign_type": (foreign, "acme_msgs/msg/Widget"), "unrelated": (unrelated, "/chatter")}


def _run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=180)


def _check_one_line(p: subprocess.CompletedProcess[str], word: str) -> None:
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert "Traceback" not in p.stderr and "Traceback" not in p.stdout, p.stderr[-3000:]
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr[-2000:]
    assert word.lower() in lines[0].lower(), lines[0]


REPLAY_CASES = ["random_file", "random_dir", "half", "not_a_bag", "empty_file", "missing", "foreign_type"]


@pytest.mark.parametrize("case", REPLAY_CASES)
def test_replay_refuses_a_bad_bag_in_one_line(bags, case: str) -> None:
    path, word = bags[case]
    _check_one_line(_run([PY, "-m", "magsat_ros.ros.nodes.replay", str(path), "--rate", "1000"]), word)


DIAGNOSE_CASES = ["random_file", "random_dir", "half", "not_a_bag", "empty_file", "missing", "foreign_type",
                  "unrelated"]


@pytest.mark.parametrize("case", DIAGNOSE_CASES)
def test_diagnose_refuses_a_bad_bag_in_one_line(bags, case: str) -> None:
    path, word = bags[case]
    word = {"foreign_type": "/acme/widget"}.get(case, word)     # diagnose names the topics it found instead
    _check_one_line(_run([PY, "-m", "magsat_ros.cli.main", "diagnose", str(path)]), word)


def test_the_undamaged_bag_opens(bags, tmp_path: Path) -> None:
    """Control: the same construction without the damage is a complete bag (so the cases test the damage)."""
    from magsat_ros.bag.info import bag_info

    info = bag_info(_good_bag(tmp_path / "good"))
    assert not info["truncated"] and info["message_count"] == 200
