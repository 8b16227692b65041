"""--digest identity and sensitivity; load_bag values against what was published; bad input named."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64

from magsat_ros.bag.digest import bag_digest
from magsat_ros.bag.errors import BagTypeError, NotABagError, UnknownTopicError
from magsat_ros.bag.load import load_bag
from magsat_ros.bag.reader import BagReader
from magsat_ros.bag.writer import BagWriter

N = 200


def _payloads(k: int, tweak: bool = False) -> dict[str, bytes]:
    v = Vector3Stamped()
    v.header.stamp.sec = k
    v.vector.x, v.vector.y, v.vector.z = float(k), 2.0 * k, -3.0 * k
    imu = Imu()
    imu.angular_velocity_covariance = [k + 0.5 * i for i in range(9)]
    f = 0.1 * k + (1e-12 if tweak and k == N // 2 else 0.0)
    return {"/a": serialize_message(Float64(data=f)), "/v": serialize_message(v), "/imu": serialize_message(imu)}


TYPES = {"/a": "std_msgs/msg/Float64", "/v": "geometry_msgs/msg/Vector3Stamped", "/imu": "sensor_msgs/msg/Imu"}


def _write(path: Path, order: list[str], tweak: bool = False, times_offset: int = 0) -> Path:
    with BagWriter(path) as w:
        infos = {t: w.add_topic(t, TYPES[t]) for t in order}
        for k in range(N):
            p = _payloads(k, tweak)
            for t in order:   # the interleaving across topics differs between bags
                w.write(infos[t], k * 10 + times_offset, p[t], k, k)
    return path


def test_same_payload_sequences_give_the_same_digest_whatever_the_interleaving(tmp_path: Path) -> None:
    a = bag_digest(_write(tmp_path / "a", ["/a", "/v", "/imu"]))
    b = bag_digest(_write(tmp_path / "b", ["/imu", "/a", "/v"], times_offset=7))
    assert a["sha256"] == b["sha256"]
    assert a["topics"]["/a"]["count"] == N


def test_one_changed_payload_changes_the_digest_of_that_topic_only(tmp_path: Path) -> None:
    a = bag_digest(_write(tmp_path / "a", ["/a", "/v", "/imu"]))
    c = bag_digest(_write(tmp_path / "c", ["/a", "/v", "/imu"], tweak=True))
    assert a["sha256"] != c["sha256"]
    assert a["topics"]["/a"]["sha256"] != c["topics"]["/a"]["sha256"]
    assert a["topics"]["/v"] == c["topics"]["/v"] and a["topics"]["/imu"] == c["topics"]["/imu"]


def test_load_bag_returns_the_published_values_as_arrays(tmp_path: Path) -> None:
    d = load_bag(_write(tmp_path / "l", ["/a", "/v", "/imu"]))
    k = np.arange(N)
    np.testing.assert_array_equal(d["/a"]["data"], 0.1 * k)
    np.testing.assert_array_equal(d["/v"]["vector.y"], 2.0 * k)
    np.testing.assert_array_equal(d["/v"]["header.stamp.sec"], k)
    assert d["/imu"]["angular_velocity_covariance"].shape == (N, 9)
    np.testing.assert_array_equal(d["/imu"]["angular_velocity_covariance"][:, 4], k + 2.0)
    np.testing.assert_array_equal(d["/a"]["log_time_ns"], k * 10)
    np.testing.assert_allclose(d["/a"]["t_s"], k * 10 / 1e9)


def test_load_bag_selects_topics_and_checks_types(tmp_path: Path) -> None:
    bag = _write(tmp_path / "s", ["/a", "/v"])
    assert set(load_bag(bag, ["/v"])) == {"/v"}
    assert set(load_bag(bag, {"/a": "std_msgs/msg/Float64"})) == {"/a"}
    with pytest.raises(UnknownTopicError, match=r"'/nope' is not in .*topics: /a, /v"):
        load_bag(bag, ["/nope"])
    with pytest.raises(BagTypeError, match="is std_msgs/msg/Float64, not sensor_msgs/msg/Imu"):
        load_bag(bag, {"/a": "sensor_msgs/msg/Imu"})


def test_not_a_bag_is_refused_with_the_reason(tmp_path: Path) -> None:
    (tmp_path / "x.mcap").write_bytes(b"not an mcap at all")
    with pytest.raises(NotABagError, match="bad magic"):
        BagReader(tmp_path / "x.mcap")
    (tmp_path / "empty").mkdir()
    with pytest.raises(NotABagError, match="no .mcap files"):
        BagReader(tmp_path / "empty")
    with pytest.raises(NotABagError, match="no such bag"):
        BagReader(tmp_path / "missing")


def test_bag_package_reads_without_ros() -> None:
    import subprocess
    import sys

    code = "import sys, magsat_ros.bag as b; b.load_bag; print('rclpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr
