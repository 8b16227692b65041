"""Every conversion between ROS messages and core arrays, in one place (the nodes hold no physics).

Wire conventions (docs/ROS_INTERFACE.md is the table): SI units per REP-103 (m, s, rad, rad/s, T, A m^2, N m);
frame ids ``N`` (inertial ECI), ``B`` (body), ``O`` (the seed's orbit frame); header stamps carry the sim time
of the control step the sample belongs to, t_k = k * control_period_s, so every node recovers k exactly.

Truth travels exactly (float64 in, float64 out): nav_msgs/Odometry holds r_N and q_BN (which is numerically
the ROS orientation of B in N, core/frames.py), and in its twist the orbital velocity v_N (N components; the
one departure from Odometry's child-frame twist convention, so that the orbit state crosses the wire
untouched) and omega_BN_B (B components, as Odometry wants). The wheel state rides in sensor_msgs/JointState
as the wheel speed relative to the body; the sensor side rebuilds the stored momentum
h = J_w (Omega_rel - omega_y) (dynamics.py), exact to an ulp.

Ground-command values travel in SI; the operator's units (deg, rpm) are converted at both ends, and degrees
recovered on board are rounded to 1e-9 deg so that 10 deg -> rad -> deg is 10 again (a range check at the
edge of its schema range then sees the number the operator typed).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, Float64, String

from ...core.dynamics import E_LAM, E_V, E_WXR, IH, IL, IQ, IW, NA, NX, RPM_PER_RAD_S

__all__ = ["FRAME_N", "FRAME_B", "FRAME_O", "stamp", "step_of", "stamp_parts", "step_of_parts", "fill_truth", "state_from_truth",
           "fill_ir", "fill_tach", "fill_gyro", "meas_from_msgs", "fill_actuators", "act_from_msgs",
           "status_to_diagnostics", "diagnostics_to_dict", "GROUND_COMMANDS", "ground_to_msg",
           "ground_from_msg", "relative_wind_N", "JOINT_WHEEL", "JOINT_BOOM"]

FRAME_N, FRAME_B, FRAME_O = "N", "B", "O"
JOINT_WHEEL, JOINT_BOOM = "wheel", "trim_boom"


def stamp_parts(k: int, dt_s: float) -> tuple[int, int]:
    """(sec, nanosec) of the header stamp of control step k (t = k dt), integer nanoseconds."""
    return divmod(int(round(k * dt_s * 1e9)), 1_000_000_000)


def step_of_parts(sec: int, nanosec: int, dt_s: float) -> int:
    """Control step index of a (sec, nanosec) header stamp."""
    return int(round((sec * 1_000_000_000 + nanosec) / (dt_s * 1e9)))


def stamp(k: int, dt_s: float, out: Time | None = None) -> Time:
    """Header stamp of control step k (t = k dt), integer nanoseconds."""
    t = out if out is not None else Time()
    t.sec, t.nanosec = stamp_parts(k, dt_s)
    return t


def step_of(header_stamp: Time, dt_s: float) -> int:
    """Control step index of a header stamp."""
    return step_of_parts(header_stamp.sec, header_stamp.nanosec, dt_s)


# ---------------------------------------------------------------- truth (plant -> sensors, recorder)
def fill_truth(odom: Odometry, joints: JointState, x: np.ndarray, r_N_m: np.ndarray, v_N_m_s: np.ndarray,
               wheel_speed_rel_rad_s: float, wheel_torque_Nm: float, k: int, dt_s: float) -> None:
    """Write state x (dynamics layout) and the orbit state at step k into the two truth messages."""
    stamp(k, dt_s, odom.header.stamp)
    odom.header.frame_id = FRAME_N
    odom.child_frame_id = FRAME_B
    p = odom.pose.pose
    p.position.x, p.position.y, p.position.z = float(r_N_m[0]), float(r_N_m[1]), float(r_N_m[2])
    o = p.orientation
    o.x, o.y, o.z, o.w = float(x[IQ]), float(x[IQ + 1]), float(x[IQ + 2]), float(x[IQ + 3])
    tw = odom.twist.twist
    tw.linear.x, tw.linear.y, tw.linear.z = float(v_N_m_s[0]), float(v_N_m_s[1]), float(v_N_m_s[2])
    tw.angular.x, tw.angular.y, tw.angular.z = float(x[IW]), float(x[IW + 1]), float(x[IW + 2])
    joints.header.stamp = odom.header.stamp
    if len(joints.name) != 2:
        joints.name = [JOINT_WHEEL, JOINT_BOOM]
    joints.position = [0.0, float(x[IL])]
    joints.velocity = [float(wheel_speed_rel_rad_s), 0.0]
    joints.effort = [float(wheel_torque_Nm), 0.0]


def state_from_truth(odom: Odometry, joints: JointState | None, wheel_inertia_kg_m2: float
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x (NX,), r_N_m (3,), v_N_m_s (3,)) from the truth messages; h_wheel = J_w (Omega_rel - omega_y).

    Without ``joints`` (a consumer that needs neither wheel nor boom) those two entries are 0.
    """
    p = odom.pose.pose
    tw = odom.twist.twist
    x = np.empty(NX)
    x[IQ:IQ + 4] = (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
    x[IW:IW + 3] = (tw.angular.x, tw.angular.y, tw.angular.z)
    if joints is None:
        x[IH] = x[IL] = 0.0
    else:
        x[IH] = wheel_inertia_kg_m2 * (joints.velocity[0] - tw.angular.y)
        x[IL] = joints.position[1]
    r = np.array((p.position.x, p.position.y, p.position.z))
    v = np.array((tw.linear.x, tw.linear.y, tw.linear.z))
    return x, r, v


def truth_values(x: np.ndarray, r_N_m: np.ndarray, v_N_m_s: np.ndarray, wheel_speed_rel_rad_s: float,
                 wheel_torque_Nm: float, k: int, dt_s: float) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """The numbers of the two truth messages as ``fill_truth`` writes them, in the field order of
    ``wire.hot_layouts()["truth"]`` and ``["joints"]``."""
    sec, nsec = stamp_parts(k, dt_s)
    odom = (sec, nsec, float(r_N_m[0]), float(r_N_m[1]), float(r_N_m[2]), float(x[IQ]), float(x[IQ + 1]),
            float(x[IQ + 2]), float(x[IQ + 3]), float(v_N_m_s[0]), float(v_N_m_s[1]), float(v_N_m_s[2]),
            float(x[IW]), float(x[IW + 1]), float(x[IW + 2]))
    joints = (sec, nsec, 0.0, float(x[IL]), float(wheel_speed_rel_rad_s), 0.0, float(wheel_torque_Nm), 0.0)
    return odom, joints


def state_from_truth_values(odom: tuple[Any, ...], joints: tuple[Any, ...] | None, wheel_inertia_kg_m2: float
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``state_from_truth`` on the field values of the truth layouts (wire.py)."""
    x = np.empty(NX)
    x[IQ:IQ + 4] = odom[5:9]
    x[IW:IW + 3] = odom[12:15]
    if joints is None:
        x[IH] = x[IL] = 0.0
    else:
        x[IH] = wheel_inertia_kg_m2 * (joints[4] - odom[13])
        x[IL] = joints[3]
    return x, np.array(odom[2:5]), np.array(odom[9:12])


def relative_wind_N(env_row: np.ndarray, superrotation_scale: float) -> np.ndarray:
    """Air velocity relative to the spacecraft, N frame, from a packed environment row (core.dynamics E_*):
    v_N - Lambda (omega_E x r), Lambda = 1 + s (Lambda_KH - 1), the environment layer's contract
    (docs/INTERFACES.md, "Environment layer"), evaluated for telemetry."""
    lam = 1.0 + superrotation_scale * (float(env_row[E_LAM]) - 1.0)
    return env_row[E_V:E_V + 3] - lam * env_row[E_WXR:E_WXR + 3]


# ---------------------------------------------------------------- sensors (sensor nodes -> fsw)
def fill_ir(msg: Vector3Stamped, meas: np.ndarray, k: int, dt_s: float) -> None:
    """IR scanner: x = roll phi, y = pitch theta (rad, 3-1-2 angles of B vs O), z unused (0)."""
    stamp(k, dt_s, msg.header.stamp)
    msg.header.frame_id = FRAME_B
    msg.vector.x, msg.vector.y, msg.vector.z = float(meas[0]), float(meas[1]), 0.0


def fill_tach(msg: JointState, meas: np.ndarray, k: int, dt_s: float) -> None:
    """Wheel tachometer: joint "wheel" velocity relative to the body, rad/s (the core counts rpm)."""
    stamp(k, dt_s, msg.header.stamp)
    msg.name = [JOINT_WHEEL]
    msg.velocity = [float(meas[3]) / RPM_PER_RAD_S]


def fill_gyro(msg: Imu, meas: np.ndarray, k: int, dt_s: float, sigma_rad_s: float) -> None:
    """Pitch-rate gyro: angular_velocity.y (rad/s, inertial rate about y_B); x and z are not sensed (NaN)."""
    stamp(k, dt_s, msg.header.stamp)
    msg.header.frame_id = FRAME_B
    msg.orientation_covariance[0] = -1.0          # orientation not provided (sensor_msgs/Imu convention)
    msg.linear_acceleration_covariance[0] = -1.0  # acceleration not provided
    msg.angular_velocity.x = math.nan
    msg.angular_velocity.y = float(meas[2])
    msg.angular_velocity.z = math.nan
    msg.angular_velocity_covariance[4] = sigma_rad_s * sigma_rad_s


def meas_from_msgs(ir: Vector3Stamped, tach: JointState, gyro: Imu) -> np.ndarray:
    """Core measurement vector [ir_roll_rad, ir_pitch_rad, gyro_rate_y_rad_s, tach_rpm]."""
    return np.array((ir.vector.x, ir.vector.y, gyro.angular_velocity.y, tach.velocity[0] * RPM_PER_RAD_S))


def meas_from_values(ir: tuple[Any, ...], tach: tuple[Any, ...], gyro: tuple[Any, ...]) -> np.ndarray:
    """``meas_from_msgs`` on the field values of the ir, tach and gyro layouts (wire.py)."""
    return np.array((ir[2], ir[3], gyro[2], tach[2] * RPM_PER_RAD_S))


# ---------------------------------------------------------------- actuators (fsw -> plant)
def fill_actuators(joints: JointState, coil: Vector3Stamped, act: np.ndarray, k: int, dt_s: float) -> None:
    """Actuator vector [wheel_torque_Nm, m_x, m_y, m_z, boom_length_cmd_m] -> joint command + coil dipole."""
    stamp(k, dt_s, joints.header.stamp)
    joints.name = [JOINT_WHEEL, JOINT_BOOM]
    joints.position = [math.nan, float(act[4])]       # wheel angle not commanded; boom length (m)
    joints.velocity = []
    joints.effort = [float(act[0]), math.nan]          # wheel motor torque (N m); boom has no effort command
    coil.header.stamp = joints.header.stamp
    coil.header.frame_id = FRAME_B
    coil.vector.x, coil.vector.y, coil.vector.z = float(act[1]), float(act[2]), float(act[3])


def act_from_msgs(joints: JointState, coil: Vector3Stamped) -> np.ndarray:
    act = np.empty(NA)
    act[0] = joints.effort[0]
    act[1:4] = (coil.vector.x, coil.vector.y, coil.vector.z)
    act[4] = joints.position[1]
    return act


def act_from_values(joints: tuple[Any, ...], coil: tuple[Any, ...]) -> np.ndarray:
    """``act_from_msgs`` on the field values of the cmd_joints and cmd_coil layouts (wire.py)."""
    act = np.empty(NA)
    act[0] = joints[3]
    act[1:4] = coil[2:5]
    act[4] = joints[2]
    return act


# ---------------------------------------------------------------- status (fsw -> ground, recorder)
def _kv(key: str, value: Any) -> KeyValue:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = repr(value)
    else:
        text = str(value)
    return KeyValue(key=key, value=text)


def status_to_diagnostics(name: str, status: dict[str, Any], extra: dict[str, Any], k: int, dt_s: float,
                          level_error: bool = False) -> DiagnosticArray:
    """FlightLogic.status() (flattened) + node extras -> DiagnosticArray with one DiagnosticStatus."""
    msg = DiagnosticArray()
    stamp(k, dt_s, msg.header.stamp)
    st = DiagnosticStatus(name=name, hardware_id="magsat")
    st.level = DiagnosticStatus.ERROR if level_error else DiagnosticStatus.OK
    st.message = str(status.get("mode", ""))
    flat: dict[str, Any] = {}
    for key, value in status.items():
        if isinstance(value, dict):
            for k2, v2 in value.items():
                flat[f"{key}.{k2}"] = v2
        elif value is None:
            flat[key] = ""
        else:
            flat[key] = value
    flat.update(extra)
    st.values = [_kv(k2, v2) for k2, v2 in flat.items()]
    msg.status = [st]
    return msg


def diagnostics_to_dict(msg: DiagnosticArray) -> dict[str, str]:
    """The key/value pairs of the first status (strings, as on the wire)."""
    if not msg.status:
        return {}
    return {kv.key: kv.value for kv in msg.status[0].values}


# ---------------------------------------------------------------- ground commands (ground -> fsw)
# core command name -> (topic, message type, operator unit, SI unit, operator -> SI, SI -> operator)
_D2R = math.pi / 180.0
GROUND_COMMANDS: dict[str, tuple[str, Any, str, str, Any, Any]] = {
    "boom_length_m": ("/magsat/ground/boom_length", Float64, "m", "m", lambda v: float(v), lambda v: float(v)),
    "pitch_bias_deg": ("/magsat/ground/pitch_bias", Float64, "deg", "rad", lambda v: float(v) * _D2R,
                       lambda v: round(float(v) / _D2R, 9)),
    "rollyaw_error_bound_deg": ("/magsat/ground/rollyaw_error_bound", Float64, "deg", "rad",
                                lambda v: float(v) * _D2R, lambda v: round(float(v) / _D2R, 9)),
    "dump_band_rpm": ("/magsat/ground/dump_band", Float64, "rpm", "rad/s", lambda v: float(v) / RPM_PER_RAD_S,
                      lambda v: round(float(v) * RPM_PER_RAD_S, 9)),
    "coils_enabled": ("/magsat/ground/coils_enabled", Bool, "on/off", "bool", bool, bool),
    "fsw_mode": ("/magsat/ground/fsw_mode", String, "mode", "string", str, str),
}


def ground_to_msg(name: str, value: Any) -> Any:
    """Operator value (deg, rpm, m, bool, mode string) -> the command topic's message."""
    _, mtype, _, _, to_si, _ = GROUND_COMMANDS[name]
    return mtype(data=to_si(value))


def ground_from_msg(name: str, msg: Any) -> Any:
    """Command message -> value in the core's units for FlightLogic.apply_command (NaN/inf pass through)."""
    _, _, _, _, _, from_si = GROUND_COMMANDS[name]
    v = msg.data
    if isinstance(v, float) and not math.isfinite(v):
        return v
    return from_si(v)
