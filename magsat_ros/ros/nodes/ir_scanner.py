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

from ...core.dynamics import RPM_PER_RAD_S
from ..runtime.wire import stamp_parts
from ..runtime.node import SensorNode, run_node
from ..runtime.qos import TELEMETRY

__all__ = ["IrScannerNode", "main"]


class IrScannerNode(SensorNode):
    needs_joints = True

    def __init__(self) -> None:
        super().__init__("ir_scanner")
        self.pub_ir = self.create_publisher(Vector3Stamped, "/magsat/sensors/ir", TELEMETRY)
        self.pub_tach = self.create_publisher(JointState, "/magsat/sensors/wheel_tach", TELEMETRY)
        self.subscribe_truth()

    def publish_measurement(self, k: int) -> None:
        # the numbers cv.fill_ir / cv.fill_tach write, encoded straight to CDR (wire.py)
        sec, nsec = stamp_parts(k, self.dt)
        h = self.hold
        self.b_ir = self.wire["ir"].encode((sec, nsec, float(h[0]), float(h[1])))
        self.b_tach = self.wire["tach"].encode((sec, nsec, float(h[3]) / RPM_PER_RAD_S))
        self.republish()

    def republish(self) -> None:
        self.pub_ir.publish(self.b_ir)
        self.pub_tach.publish(self.b_tach)
        self.n_pub += 2


def main(args: list[str] | None = None) -> int:
    return run_node(IrScannerNode, "magsat IR horizon scanner + wheel tachometer node", args)


if __name__ == "__main__":
    raise SystemExit(main())
