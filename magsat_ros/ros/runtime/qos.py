"""QoS profiles of the magsat graph (the interface table in docs/ROS_INTERFACE.md names one per topic).

- ``TELEMETRY``: rclpy's sensor-data profile (best effort, keep last 5, volatile) for truth, environment,
  sensor and status streams, as the issue asks. Lockstep stays loss-proof on it: the plant re-publishes the
  truth of the step it waits on every ``lockstep_retry_s``, and sensors and fsw answer a repeated step from
  their cache (never stepping a model twice), so a dropped sample costs time, not determinism.
- ``COMMAND``: reliable, keep last 10, volatile, for actuator commands (fsw -> plant) and ground commands.
- ``STATS``: reliable, keep last 20, volatile, for the nodes' statistics and failure records (/magsat/stats).
- ``CLOCK``: /clock as rclpy's time source subscribes to it (best effort, keep last 1 on the subscriber side);
  published best effort, keep last 1.
"""
from __future__ import annotations

from typing import Any

from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import parse_qos
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from ...bag.reader import TopicMeta

__all__ = ["TELEMETRY", "COMMAND", "CLOCK", "STATS", "describe", "qos_to_dict", "qos_from_offered"]

TELEMETRY = qos_profile_sensor_data
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                   durability=DurabilityPolicy.VOLATILE)
# the nodes' statistics and failure records for the launch supervisor: reliable, so that a record sent just
# before a node ends (its last counts, a failure, a node_restart) is acknowledged before the process goes
STATS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)


def describe(profile: QoSProfile) -> str:
    """One-line description used by the interface table ("best_effort keep_last(5) volatile")."""
    rel = "reliable" if profile.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
    dur = "transient_local" if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return f"{rel} keep_last({profile.depth}) {dur}"


def _duration_dict(d: Any) -> dict[str, int]:
    ns = int(getattr(d, "nanoseconds", 0))
    sec, nsec = divmod(ns, 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def qos_to_dict(q: QoSProfile) -> dict[str, Any]:
    """rosbag2 (metadata v9) form of one offered QoS profile."""
    return {
        "history": q.history.name.lower(),
        "depth": int(q.depth),
        "reliability": q.reliability.name.lower(),
        "durability": q.durability.name.lower(),
        "deadline": _duration_dict(q.deadline),
        "lifespan": _duration_dict(q.lifespan),
        "liveliness": q.liveliness.name.lower(),
        "liveliness_lease_duration": _duration_dict(q.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
    }


def qos_from_offered(meta: TopicMeta, min_depth: int = 100) -> QoSProfile:
    """Publisher QoS reproducing the recorded publishers' reliability and durability (the channel's
    ``offered_qos_profiles`` parsed by rosbags; a profile list it cannot parse counts as none: reliable, volatile)."""
    try:
        profiles = parse_qos(meta.offered_qos_profiles) if meta.offered_qos_profiles else []
    except (ReaderError, KeyError, TypeError, ValueError, AttributeError):
        profiles = []
    depth = max([int(p.depth) for p in profiles] + [min_depth])
    best_effort = any(p.reliability == QosReliability.BEST_EFFORT for p in profiles)
    transient = bool(profiles) and all(p.durability == QosDurability.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)
