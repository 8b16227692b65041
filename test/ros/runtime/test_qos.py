"""A replayed topic's publisher QoS reproduces what the bag says its publishers offered: the rosbag2 metadata
written by the bag writer, parsed back by rosbags' own QoS parser."""
from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from magsat_ros.bag.reader import TopicMeta  # noqa: E402
from magsat_ros.bag.writer import qos_dicts_to_yaml  # noqa: E402
from magsat_ros.ros.runtime.qos import COMMAND, STATS, TELEMETRY, qos_from_offered, qos_to_dict  # noqa: E402


def _meta(yaml_text: str) -> TopicMeta:
    return TopicMeta(name="/t", type="std_msgs/msg/Float64", schema_encoding="ros2msg", schema_text="float64 data",
                     offered_qos_profiles=yaml_text, type_hash="", count=0, first_log_time_ns=0, last_log_time_ns=0)


@pytest.mark.parametrize("profile", [TELEMETRY, COMMAND, STATS,
                                     QoSProfile(depth=3, reliability=ReliabilityPolicy.RELIABLE,
                                                durability=DurabilityPolicy.TRANSIENT_LOCAL)])
def test_offered_profile_round_trips_through_the_bag_metadata(profile: QoSProfile) -> None:
    q = qos_from_offered(_meta(qos_dicts_to_yaml([qos_to_dict(profile)])), min_depth=1)
    assert (q.reliability, q.durability, q.depth) == (profile.reliability, profile.durability, profile.depth)


def test_mixed_publishers_and_unreadable_metadata() -> None:
    both = qos_dicts_to_yaml([qos_to_dict(COMMAND), qos_to_dict(TELEMETRY)])
    q = qos_from_offered(_meta(both))
    assert q.reliability == ReliabilityPolicy.BEST_EFFORT        # the weaker of the two offered
    assert q.depth == 100                                         # at least min_depth
    for text in ("", "not: [valid", "- history: 1\n  depth: 5\n"):  # none, broken YAML, incomplete profile
        q = qos_from_offered(_meta(text))
        assert (q.reliability, q.durability) == (ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
