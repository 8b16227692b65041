"""QoS profiles of the magsat graph (the interface table in docs/ROS_INTERFACE.md names one per topic).

- ``TELEMETRY``: rclpy's sensor-data profile (best effort, keep last 5, volatile) for truth, environment,
  sensor and status streams, as the issue asks. Lockstep stays loss-proof on it: the plant re-publishes the
  truth of the step it waits on every ``lockstep_retry_s``, and sensors and fsw answer a repeated step from
  their cache (never stepping a model twice), so a dropped sample costs time, not determinism.
- ``COMMAND``: reliable, keep last 10, volatile, for actuator commands (fsw -> plant) and ground commands.
- ``CLOCK``: /clock as rclpy's time source subscribes to it (best effort, keep last 1 on the subscriber side);
  published best effort, keep last 1.
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

__all__ = ["TELEMETRY", "COMMAND", "CLOCK", "describe"]

TELEMETRY = qos_profile_sensor_data
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                   durability=DurabilityPolicy.VOLATILE)


def describe(profile: QoSProfile) -> str:
    """One-line description used by the interface table ("best_effort keep_last(5) volatile")."""
    rel = "reliable" if profile.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
    dur = "transient_local" if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return f"{rel} keep_last({profile.depth}) {dur}"
