"""``ir_scanner`` node: the wheel-mounted IR horizon scanner (roll, pitch) and the wheel tachometer.

A thin adapter around ``core.sensors.measure`` (see ``common.SensorNode``): subscribes to the truth
(/magsat/truth/odom + /magsat/truth/joints), publishes /magsat/sensors/ir (geometry_msgs/Vector3Stamped,
x = roll, y = pitch, rad) and /magsat/sensors/wheel_tach (sensor_msgs/JointState, wheel speed relative to the
body, rad/s). The tachometer lives here because Magsat's scanner rides on the wheel (SAS heritage: the scan
pulses clock the wheel speed). Noise, bias, quantization and update rate come from the config (ir_*, tach_*).
"""
from __future__ import annotations

from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import JointState

from . import conversions as cv
from .common import SensorNode, run_node
from .qos import TELEMETRY

__all__ = ["IrScannerNode", "main"]


class IrScannerNode(SensorNode):
    needs_joints = True

    def __init__(self) -> None:
        super().__init__("ir_scanner")
        self.pub_ir = self.create_publisher(Vector3Stamped, "/magsat/sensors/ir", TELEMETRY)
        self.pub_tach = self.create_publisher(JointState, "/magsat/sensors/wheel_tach", TELEMETRY)
        self.m_ir, self.m_tach = Vector3Stamped(), JointState()
        self.subscribe_truth()

    def publish_measurement(self, k: int) -> None:
        cv.fill_ir(self.m_ir, self.hold, k, self.dt)
        cv.fill_tach(self.m_tach, self.hold, k, self.dt)
        self.republish()

    def republish(self) -> None:
        self.pub_ir.publish(self.m_ir)
        self.pub_tach.publish(self.m_tach)
        self.n_pub += 2


def main(args: list[str] | None = None) -> int:
    return run_node(IrScannerNode, "magsat IR horizon scanner + wheel tachometer node", args)


if __name__ == "__main__":
    raise SystemExit(main())
