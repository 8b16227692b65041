"""``gyro`` node: the pitch-rate gyro (inertial rate about y_B), a thin adapter around ``core.sensors``.

Subscribes to /magsat/truth/odom, publishes /magsat/sensors/gyro (sensor_msgs/Imu: angular_velocity.y in
rad/s; x and z are not sensed and carry NaN; orientation and acceleration flagged "not provided" with
covariance[0] = -1). Noise, bias and update rate from the config (gyro_*).
"""
from __future__ import annotations

from sensor_msgs.msg import Imu

from ..runtime.wire import stamp_parts
from ..runtime.node import SensorNode, run_node
from ..runtime.qos import TELEMETRY

__all__ = ["GyroNode", "main"]


class GyroNode(SensorNode):
    needs_joints = False

    def __init__(self) -> None:
        super().__init__("gyro")
        self.pub = self.create_publisher(Imu, "/magsat/sensors/gyro", TELEMETRY)
        self.subscribe_truth()

    def publish_measurement(self, k: int) -> None:
        # the numbers cv.fill_gyro writes (its sigma is in the layout's template), encoded straight to CDR
        sec, nsec = stamp_parts(k, self.dt)
        self.b_msg = self.wire["gyro"].encode((sec, nsec, float(self.hold[2])))
        self.republish()

    def republish(self) -> None:
        self.pub.publish(self.b_msg)
        self.n_pub += 1


def main(args: list[str] | None = None) -> int:
    return run_node(GyroNode, "magsat pitch-rate gyro node", args)


if __name__ == "__main__":
    raise SystemExit(main())
