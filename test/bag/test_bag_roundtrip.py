"""Writer -> reader round trips: every message deserializes, with rosbags and with the mcap readers, to the
value that rclpy (an independent serializer) was given; schemas carry full ROS names and definitions."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from rclpy.serialization import serialize_message

from magsat_ros.bag.errors import BagExistsError
from magsat_ros.bag.reader import BagReader
from magsat_ros.bag.writer import BagWriter

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, String

N = 300
TYPES = {"/f": ("std_msgs/msg/Float64", Float64), "/s": ("std_msgs/msg/String", String),
         "/imu": ("sensor_msgs/msg/Imu", Imu), "/pose": ("geometry_msgs/msg/PoseStamped", PoseStamped),
         "/odom": ("nav_msgs/msg/Odometry", Odometry), "/diag": ("diagnostic_msgs/msg/DiagnosticArray", DiagnosticArray),
         "/clock": ("rosgraph_msgs/msg/Clock", Clock)}


def _msg(topic: str, k: int):
    if topic == "/f":
        return Float64(data=k * 0.125)
    if topic == "/s":
        return String(data=f"msg {k}")
    if topic == "/imu":
        m = Imu()
        m.header.frame_id = "B"
        m.header.stamp.sec = k
        m.angular_velocity.z = -0.5 * k
        m.orientation_covariance = [float(k * 10 + i) for i in range(9)]
        return m
    if topic == "/pose":
        m = PoseStamped()
        m.pose.position.x = float(k)
        m.pose.orientation.w = 1.0
        return m
    if topic == "/odom":
        m = Odometry()
        m.child_frame_id = "body"
        m.twist.twist.linear.y = 3.0 * k
        m.pose.covariance = [float(i == k % 36) for i in range(36)]
        return m
    if topic == "/diag":
        return DiagnosticArray(status=[DiagnosticStatus(name="n", message=str(k), values=[KeyValue(key="a", value=str(k))])])
    m = Clock()
    m.clock.sec = k
    return m


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rt") / "bag"
    with BagWriter(path, chunk_size_bytes=8192) as w:
        infos = {t: w.add_topic(t, typ, qos_profiles=[{"history": "keep_last", "depth": 10, "reliability": "reliable",
                                                        "durability": "volatile", "deadline": {"sec": 0, "nsec": 0},
                                                        "lifespan": {"sec": 0, "nsec": 0}, "liveliness": "automatic",
                                                        "liveliness_lease_duration": {"sec": 0, "nsec": 0},
                                                        "avoid_ros_namespace_conventions": False}])
                 for t, (typ, _cls) in TYPES.items()}
        for k in range(N):
            for t in TYPES:
                w.write(infos[t], k * 1_000_000_000, serialize_message(_msg(t, k)), 10**18 + k, k + 1)
    return path


def test_rosbags_reads_every_message_with_the_published_values(bag: Path) -> None:
    from rosbags.highlevel import AnyReader

    seen = {t: 0 for t in TYPES}
    with AnyReader([bag]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == {t: v[0] for t, v in TYPES.items()}
        assert all(c.msgcount == N for c in reader.connections)
        for conn, t_ns, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            k = seen[conn.topic]
            assert t_ns == k * 1_000_000_000
            if conn.topic == "/f":
                assert msg.data == k * 0.125
            elif conn.topic == "/imu":
                assert msg.header.frame_id == "B" and msg.angular_velocity.z == -0.5 * k
                np.testing.assert_array_equal(msg.orientation_covariance, [k * 10 + i for i in range(9)])
            elif conn.topic == "/diag":
                assert msg.status[0].values[0].value == str(k)
            elif conn.topic == "/odom":
                assert msg.child_frame_id == "body" and msg.twist.twist.linear.y == 3.0 * k
            seen[conn.topic] += 1
    assert seen == {t: N for t in TYPES}


def test_mcap_ros2_decoder_reads_every_message_from_the_stored_schemas(bag: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    seen = {t: 0 for t in TYPES}
    with open(next(bag.glob("*.mcap")), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            k = seen[channel.topic]
            assert schema.name == TYPES[channel.topic][0] and schema.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
            if channel.topic == "/s":
                assert decoded.data == f"msg {k}"
            elif channel.topic == "/pose":
                assert decoded.pose.position.x == float(k) and decoded.pose.orientation.w == 1.0
            elif channel.topic == "/clock":
                assert decoded.clock.sec == k
            elif channel.topic == "/imu":
                assert list(decoded.orientation_covariance) == [k * 10.0 + i for i in range(9)]
            assert message.publish_time == 10**18 + k and message.sequence == k + 1
            seen[channel.topic] += 1
    assert seen == {t: N for t in TYPES}


def test_schemas_hold_full_definitions_with_dependencies_as_rosbag2(bag: Path) -> None:
    r = BagReader(bag)
    imu = r.topics["/imu"].schema_text
    sep = "=" * 80 + "\n"
    # sensor_msgs/Imu depends on Header (-> builtin_interfaces/Time), Quaternion and Vector3: each once
    for dep in ("MSG: std_msgs/Header\n", "MSG: builtin_interfaces/Time\n", "MSG: geometry_msgs/Quaternion\n",
                "MSG: geometry_msgs/Vector3\n"):
        assert imu.count(sep + dep) == 1
    assert r.topics["/f"].schema_text.count(sep) == 0
    assert all(t.type_hash.startswith("RIHS01_") for t in r.topics.values())


def test_metadata_yaml_counts_match_the_messages_written(bag: Path) -> None:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == N * len(TYPES)
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]} == \
        {t: N for t in TYPES}
    assert meta["duration"]["nanoseconds"] == (N - 1) * 1_000_000_000
    assert all((bag / p).is_file() for p in meta["relative_file_paths"])


def test_chunks_are_zstd_compressed(bag: Path) -> None:
    from mcap.reader import make_reader

    with open(next(bag.glob("*.mcap")), "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and len(summary.chunk_indexes) > 1
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}


def test_writer_refuses_to_overwrite_an_existing_bag(bag: Path) -> None:
    with pytest.raises(BagExistsError, match="exists already, not overwriting"):
        BagWriter(bag)
