"""The interface control table of the graph, as data (docs/ROS_INTERFACE.md is rendered from it).

Each row: kind (topic | service | parameter), name, ROS type, frame, units, rate, QoS, publisher (or server),
subscribers, notes. ``render_markdown()`` gives the table; ``message_type("pkg/msg/T")`` imports a type.
Rates are per control step in lockstep ("step") or per wall second where stated.
"""
from __future__ import annotations

import importlib
from typing import Any

from ...bag.errors import BagTypeError
from .qos import CLOCK, COMMAND, STATS, TELEMETRY, describe

__all__ = ["TOPIC_TABLE", "PER_STEP_TOPICS", "render_markdown", "message_type", "message_class", "STATS_TOPIC", "STATS_READER",
           "STATUS_TOPIC", "NOT_RECORDED"]

STATS_TOPIC = "/magsat/stats"                   # statistics and failure records of the nodes (the supervisor)
STATS_READER = "magsat_launch"                  # the node of the launch process that subscribes to them
STATUS_TOPIC = "/magsat/recorder/status"        # the recorder's readiness report
NOT_RECORDED = (STATUS_TOPIC, STATS_TOPIC)      # about the run, not graph traffic: never in a bag

_T, _C, _K = describe(TELEMETRY), describe(COMMAND), describe(CLOCK)


def _row(kind: str, topic: str, typ: str, frame: str, units: str, rate: str, qos: str, pub: str, subs: str,
         notes: str) -> dict[str, str]:
    return {"kind": kind, "topic": topic, "type": typ, "frame": frame, "units": units, "rate": rate, "qos": qos,
            "publisher": pub, "subscribers": subs, "notes": notes}


TOPIC_TABLE: list[dict[str, str]] = [
    _row("topic", "/clock", "rosgraph_msgs/msg/Clock", "-", "s (sim time)", "every step", _K, "plant", "all nodes",
         "t_k = k * control_period_s; every node runs with use_sim_time"),
    _row("topic", "/magsat/truth/odom", "nav_msgs/msg/Odometry", "N -> B", "m, m/s, rad/s", "every step", _T,
         "plant", "ir_scanner, gyro", "pose: r_N and q_BN (= ROS orientation of B in N, [x,y,z,w]); twist.linear "
         "= v_N in N components (orbit state, not the child-frame twist); twist.angular = omega_BN_B; "
         "the lockstep trigger of the sensors"),
    _row("topic", "/magsat/truth/joints", "sensor_msgs/msg/JointState", "B", "m, rad/s, N m", "every step", _T,
         "plant", "ir_scanner", "joints [wheel, trim_boom]: position [0, boom length m], velocity [wheel speed "
         "relative to body rad/s, 0], effort [wheel motor torque applied N m, 0]"),
    _row("topic", "/magsat/truth/euler_BO", "geometry_msgs/msg/Vector3Stamped", "O", "rad", "every "
         "telemetry_every_n_steps", _T, "plant", "-", "x = roll phi, y = pitch theta, z = yaw psi (seed 3-1-2 "
         "angles of B vs O)"),
    _row("topic", "/magsat/truth/external_torque", "geometry_msgs/msg/WrenchStamped", "B", "N m",
         "every telemetry_every_n_steps", _T, "plant", "-", "torque = gravity gradient + aero + coil/residual "
         "m x B + SRP (core dynamics.external_torque_B); force = 0"),
    _row("topic", "/magsat/environment/magnetic_field", "sensor_msgs/msg/MagneticField", "B", "T",
         "every telemetry_every_n_steps", _T, "plant", "-", "geomagnetic field (IGRF or dipole) in body axes"),
    _row("topic", "/magsat/environment/density", "std_msgs/msg/Float64", "-", "kg/m^3",
         "every telemetry_every_n_steps", _T, "plant", "-", "atmospheric density incl. atmosphere_density_scale "
         "(no header: time from /clock)"),
    _row("topic", "/magsat/environment/relative_wind", "geometry_msgs/msg/Vector3Stamped", "B", "m/s",
         "every telemetry_every_n_steps", _T, "plant", "-", "air velocity relative to the spacecraft, v_N - "
         "Lambda (omega_E x r), in body axes"),
    _row("topic", "/magsat/plant/status", "diagnostic_msgs/msg/DiagnosticArray", "-", "-",
         "1 per wall s + on pause/resume", _T, "plant", "ground", "keys: mode (lockstep|free_running), paused, "
         "step, t_s, done, real_time_factor, real_time_factor_target, wheel_speed_rpm"),
    _row("topic", STATUS_TOPIC, "diagnostic_msgs/msg/DiagnosticArray", "-", "count",
         "on change of a count + 1 per wall s (while recording)", "reliable keep_last(1) transient_local", "recorder", "plant",
         "one status 'recorder': key = each recorded topic, value = publishers its subscription has matched "
         "(reader side); with --record the plant starts stepping once these cover every publisher; not recorded"),
    _row("topic", STATS_TOPIC, "diagnostic_msgs/msg/DiagnosticArray", "-", "count, s",
         "at most 1 per wall s per node + at a ground command (fsw), a node_restart, a failure and the end",
         describe(STATS), "plant, ir_scanner, gyro, fsw", "magsat launch", "one status per record: name = the "
         "node, hardware_id magsat, level OK (ERROR for a failure); each key a field, its value JSON: t_s, pub, "
         "sub, bad, wake, cpu_s, cpu_s_at_first_step, final; the plant's step, paused, done, run_wall_s, "
         "lockstep_retries; the fsw's step, commands, ground_state; a node_restart's dying_at_step or "
         "resumed_at_step and restart_index; a failure's failure (the one-line reason) and failed_node; not "
         "recorded"),
    _row("topic", "/magsat/events", "diagnostic_msgs/msg/DiagnosticArray", "-", "s", "at step 0 + on each fault "
         "start/end/scheduling", _C, "plant (a restarted node: its restart)", "-", "one status per event: name fault/NAME (fault/schedule at step 0: "
         "the loaded scenario in message), level WARN (start, scheduled) or OK (end, loaded), message = the "
         "one-line spec; keys fault, phase (loaded|scheduled|start|end), t_s, step, start, end (s; empty = until "
         "the end), params (JSON); stamp = sim time of the event (docs/FAULTS.md)"),
    _row("topic", "/magsat/sensors/ir", "geometry_msgs/msg/Vector3Stamped", "B", "rad", "every step", _T,
         "ir_scanner", "fsw", "x = roll, y = pitch (IR horizon scanner, noise/bias/quantization from config), "
         "z = 0 (the plant subscribes to ir and gyro only after re-sending an awaited step, to name a silent "
         "sensor at a lockstep timeout)"),
    _row("topic", "/magsat/sensors/wheel_tach", "sensor_msgs/msg/JointState", "B", "rad/s", "every step", _T,
         "ir_scanner", "fsw", "joint wheel: velocity = measured wheel speed relative to the body"),
    _row("topic", "/magsat/sensors/gyro", "sensor_msgs/msg/Imu", "B", "rad/s", "every step", _T, "gyro",
         "fsw", "angular_velocity.y = inertial pitch rate; x, z = NaN (not sensed); orientation and "
         "acceleration covariance[0] = -1 (not provided)"),
    _row("topic", "/magsat/cmd/joints", "sensor_msgs/msg/JointState", "B", "N m, m", "every step", _C, "fsw",
         "plant", "joints [wheel, trim_boom]: effort[0] = wheel motor torque command, position[1] = boom length "
         "command; stamped with the step it answers (lockstep)"),
    _row("topic", "/magsat/cmd/coil_dipole", "geometry_msgs/msg/Vector3Stamped", "B", "A m^2", "every step", _C,
         "fsw", "plant", "commanded X, Y, Z coil dipoles (the plant applies coil gain error and limits)"),
    _row("topic", "/magsat/fsw/status", "diagnostic_msgs/msg/DiagnosticArray", "-", "-",
         "every fsw_status_every_n_steps + 1 per wall s + after each command", _T, "fsw", "ground",
         "FlightLogic.status() flattened: mode, coils_enabled, pitch_bias_deg, dump_band_rpm, "
         "rollyaw_error_bound_deg, boom_length_cmd_m, dump_active, coil_x/y/z_firing, rollyaw_window, "
         "rollyaw_error_deg, last_command.name/value, last_verdict.accepted/reason; plus command_count, "
         "last_command_step, last_command_t_s, step, t_s"),
    _row("topic", "/magsat/ground/boom_length", "std_msgs/msg/Float64", "-", "m", "on command", _C, "ground",
         "fsw", "trim boom length command, [0, trim_boom_length_max_m]"),
    _row("topic", "/magsat/ground/pitch_bias", "std_msgs/msg/Float64", "-", "rad", "on command", _C, "ground",
         "fsw", "pitch bias (schema.yaml pitch_bias_deg range)"),
    _row("topic", "/magsat/ground/rollyaw_error_bound", "std_msgs/msg/Float64", "-", "rad", "on command", _C,
         "ground", "fsw", "roll-yaw error bound (rollyaw_error_bound_deg range)"),
    _row("topic", "/magsat/ground/dump_band", "std_msgs/msg/Float64", "-", "rad/s", "on command", _C, "ground",
         "fsw", "momentum-dump band on wheel speed (dump_band_rpm range)"),
    _row("topic", "/magsat/ground/coils_enabled", "std_msgs/msg/Bool", "-", "-", "on command", _C, "ground",
         "fsw", "coil enable/disable"),
    _row("topic", "/magsat/ground/fsw_mode", "std_msgs/msg/String", "-", "-", "on command", _C, "ground", "fsw",
         "mission | pitch_only | standby"),
    _row("service", "/magsat/plant/pause", "std_srvs/srv/Trigger", "-", "-", "-", "services default", "plant",
         "ground", "hold before the next step"),
    _row("service", "/magsat/plant/resume", "std_srvs/srv/Trigger", "-", "-", "-", "services default", "plant",
         "ground", "run on (until days end)"),
    _row("service", "/magsat/plant/step", "std_srvs/srv/Trigger", "-", "-", "-", "services default", "plant",
         "ground", "one control step while paused"),
    _row("service", "/magsat/plant/run_until", "std_srvs/srv/Trigger", "-", "s", "-", "services default", "plant",
         "ground", "set parameter run_until_s on node /plant first (rcl_interfaces SetParameters, e.g. "
         "`ros2 param set /plant run_until_s 600.0`), then call: runs and pauses at the first step t >= it"),
    _row("service", "/magsat/plant/fault", "std_srvs/srv/Trigger", "-", "-", "-", "services default", "plant",
         "ground", "set parameter fault_spec on node /plant first (`ros2 param set /plant fault_spec \"boom_jam "
         "for=60\"`), then call: schedules it (plant-side faults: coil_stuck_on/off, wheel_friction_rise, "
         "wheel_stuck, boom_jam; default start = the next step); refusals name the reason"),
    _row("parameter", "/plant: lockstep, real_time_factor, days, run_until_s, start_paused, "
         "faults_file, fault_spec", "bool, double, double, double, bool, string, string", "-", "-, x, d, s, -", "-", "-", "plant", "launcher, ground",
         "plus the node's own keys of config/magsat.yaml via --params-file (docs/PARAMETERS.md)"),
]


def message_type(name: str) -> Any:
    """'pkg/msg/Type' -> the Python class."""
    pkg, kind, typ = name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), typ)


def message_class(type_name: str) -> Any:
    """Python class of ``pkg/msg/Name`` (raises BagTypeError if the interface package is not importable)."""
    try:
        return message_type(type_name)
    except (ValueError, ImportError, AttributeError):
        raise BagTypeError(f"message type {type_name!r} is not importable (install its interface package)") from None


def render_markdown() -> str:
    cols = ["kind", "topic", "type", "frame", "units", "rate", "qos", "publisher", "subscribers", "notes"]
    head = ["kind", "name", "type", "frame", "units", "rate", "QoS", "publisher / server", "subscribers", "notes"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in TOPIC_TABLE:
        lines.append("| " + " | ".join(r[c].replace("|", "\\|") for c in cols) + " |")
    return "\n".join(lines) + "\n"


def _per_step_topics() -> frozenset[str]:
    return frozenset(r["topic"] for r in TOPIC_TABLE if r["kind"] == "topic"
                     and r["rate"] in ("every step", "every telemetry_every_n_steps"))


# the streams sent every step or every telemetry_every_n_steps (truth, sensors, actuator commands, environment
# and torque telemetry): the recorder's decimation and the Foxglove bridge's rate cap apply to these
PER_STEP_TOPICS = _per_step_topics()
