"""Flight data <-> rosbag2 bag, through the bag layer (``magsat_ros.bag.BagWriter`` and ``load_bag``).

Topics of a flight bag (standard message types, SI units, frame ids of docs/INTERFACES.md; header stamps and log
times are seconds since the flight's epoch, like the graph's sim time t_k = k * control_period_s):

| topic | type | content |
|---|---|---|
| ``/magsat/attitude/definitive`` | geometry_msgs/msg/QuaternionStamped | definitive attitude q_BN (frame_id N) |
| ``/magsat/sensors/wheel_tach`` | sensor_msgs/msg/JointState | joint ``wheel``: velocity = wheel speed relative to the body, rad/s |
| ``/magsat/cmd/coil_dipole`` | geometry_msgs/msg/Vector3Stamped | commanded coil dipole x, y, z, A m^2 (non-zero = firing) |
| ``/magsat/trim_boom`` | sensor_msgs/msg/JointState | joint ``trim_boom``: position = boom length, m |
| ``/magsat/ground/<command>`` | std_msgs Float64 / Bool / String | ground commands, SI (the graph's command topics) |
| ``/magsat/sensors/ir`` | geometry_msgs/msg/Vector3Stamped | IR scanner output: x = roll, y = pitch, rad (z = 0) |
| ``/magsat/sensors/gyro`` | sensor_msgs/msg/Imu | pitch gyro output: angular_velocity.y, rad/s (x, z NaN) |

The tachometer, coil, IR scanner and gyro topics are the ROS graph's own (docs/ROS_INTERFACE.md), with its message
types and conventions, so a bag recorded from the graph gives the diagnoser the same sensor channels. A bag recorded from the graph has
no definitive-attitude topic: the reader then takes q_BN from the graph's truth odometry ``/magsat/truth/odom``
(exact, no star-camera noise) and the boom length from ``/magsat/truth/joints`` (joint ``trim_boom`` position).

The flight-logic settings in force are telemetry too: the graph's ``/magsat/fsw/status`` (DiagnosticArray, keys
``mode``, ``coils_enabled``, ``pitch_bias_deg``, ``dump_band_rpm``, ``rollyaw_error_bound_deg``) reports them.
When present, the first report gives the power-on settings (a command at t = 0 for each one no ground command
set before that report), and a later change that no recorded ground command explains becomes a command at the
report's time. Without this, a graph flown with a non-default parameter file (e.g. a loose roll-yaw bound) is
compared with a model whose flight logic fires the coils where the flight's did not.

The flight's UTC epoch is stored in the bag's rosbag2 ``custom_data`` as ``epoch_utc`` (no label of any effect
is ever written to a bag). A bag recorded from the ROS graph carries the same topic names when the graph publishes
them; a bag without ``epoch_utc`` takes the epoch of the model config.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import MagsatError
from ..core.params import parse_utc
from .flightdata import FlightData, FlightDataError

__all__ = ["TOPICS", "SENSOR_TOPICS", "GROUND_TOPICS", "write_flight_bag", "read_flight_bag", "read_flight"]

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
TOPICS = {
    "attitude": ("/magsat/attitude/definitive", "geometry_msgs/msg/QuaternionStamped"),
    "tach": ("/magsat/sensors/wheel_tach", "sensor_msgs/msg/JointState"),
    "coil": ("/magsat/cmd/coil_dipole", "geometry_msgs/msg/Vector3Stamped"),
    "boom": ("/magsat/trim_boom", "sensor_msgs/msg/JointState"),
}
#: the flight logic's sensor outputs (the graph's own sensor topics); written only when the flight data have them
SENSOR_TOPICS = {
    "ir": ("/magsat/sensors/ir", "geometry_msgs/msg/Vector3Stamped"),
    "gyro": ("/magsat/sensors/gyro", "sensor_msgs/msg/Imu"),
}
# ground command name (operator units) -> (topic, type, operator -> SI factor or None for non-numeric)
GRAPH_TRUTH = {"odom": ("/magsat/truth/odom", "nav_msgs/msg/Odometry"),
               "joints": ("/magsat/truth/joints", "sensor_msgs/msg/JointState")}
FSW_STATUS = ("/magsat/fsw/status", "diagnostic_msgs/msg/DiagnosticArray")
#: fsw status key -> ground command name (the settings the flight logic reports in its status)
FSW_STATUS_KEYS = {"mode": "fsw_mode", "coils_enabled": "coils_enabled", "pitch_bias_deg": "pitch_bias_deg",
                   "dump_band_rpm": "dump_band_rpm", "rollyaw_error_bound_deg": "rollyaw_error_bound_deg"}
GROUND_TOPICS = {
    "boom_length_m": ("/magsat/ground/boom_length", "std_msgs/msg/Float64", 1.0),
    "pitch_bias_deg": ("/magsat/ground/pitch_bias", "std_msgs/msg/Float64", math.pi / 180.0),
    "rollyaw_error_bound_deg": ("/magsat/ground/rollyaw_error_bound", "std_msgs/msg/Float64", math.pi / 180.0),
    "dump_band_rpm": ("/magsat/ground/dump_band", "std_msgs/msg/Float64", 1.0 / RPM_PER_RAD_S),
    "coils_enabled": ("/magsat/ground/coils_enabled", "std_msgs/msg/Bool", None),
    "fsw_mode": ("/magsat/ground/fsw_mode", "std_msgs/msg/String", None),
}


def _store() -> Any:
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def write_flight_bag(fd: FlightData, path: str | Path) -> dict[str, int]:
    """Write ``fd`` as a rosbag2 MCAP bag at ``path`` (refuses an existing path). Returns message counts."""
    from ..bag import BagWriter
    from ..bag.errors import BagExistsError

    st = _store()
    T = st.types
    Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    Quat, QuatS = T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/QuaternionStamped"]
    Vec, VecS = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Vector3Stamped"]
    Joint = T["sensor_msgs/msg/JointState"]

    def hdr(t_s: float, frame: str) -> tuple[Any, int]:
        ns = int(round(t_s * 1e9))
        return Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=frame), ns

    counts: dict[str, int] = {}
    try:
        w = BagWriter(path, custom_data={"epoch_utc": fd.epoch.strftime("%Y-%m-%dT%H:%M:%S.%f"),
                                         "producer": "magsat flight"})
    except BagExistsError as exc:
        raise MagsatError(str(exc)) from None
    with w:
        tp = {k: w.add_topic(name, typ) for k, (name, typ) in TOPICS.items()}
        for t, q in zip(fd.t_s, fd.q_BN):
            h, ns = hdr(float(t), "N")
            msg = QuatS(header=h, quaternion=Quat(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])))
            w.write(tp["attitude"], ns, st.serialize_cdr(msg, TOPICS["attitude"][1]))
        for t, rpm in zip(fd.tach_t_s, fd.wheel_speed_rpm):
            h, ns = hdr(float(t), "B")
            msg = Joint(header=h, name=["wheel"], position=np.zeros(1), velocity=np.array([rpm / RPM_PER_RAD_S]),
                        effort=np.zeros(0))
            w.write(tp["tach"], ns, st.serialize_cdr(msg, TOPICS["tach"][1]))
        for t, on in zip(fd.coil_t_s, fd.coil_on):
            h, ns = hdr(float(t), "B")
            msg = VecS(header=h, vector=Vec(x=float(on[0]), y=float(on[1]), z=float(on[2])))
            w.write(tp["coil"], ns, st.serialize_cdr(msg, TOPICS["coil"][1]))
        for t, L in zip(fd.boom_t_s, fd.boom_length_m):
            h, ns = hdr(float(t), "B")
            msg = Joint(header=h, name=["trim_boom"], position=np.array([float(L)]), velocity=np.zeros(0),
                        effort=np.zeros(0))
            w.write(tp["boom"], ns, st.serialize_cdr(msg, TOPICS["boom"][1]))
        if fd.ir_t_s.size:
            tir = w.add_topic(*SENSOR_TOPICS["ir"])
            for t, (r, pch) in zip(fd.ir_t_s, fd.ir_roll_pitch_rad):
                h, ns = hdr(float(t), "B")
                msg = VecS(header=h, vector=Vec(x=float(r), y=float(pch), z=0.0))
                w.write(tir, ns, st.serialize_cdr(msg, SENSOR_TOPICS["ir"][1]))
        if fd.gyro_t_s.size:
            Imu = T["sensor_msgs/msg/Imu"]
            tg = w.add_topic(*SENSOR_TOPICS["gyro"])
            nocov = np.zeros(9)
            nocov[0] = -1.0          # "not provided" (REP 145), as the graph's gyro node
            zero_q = Quat(x=0.0, y=0.0, z=0.0, w=1.0)
            for t, wy in zip(fd.gyro_t_s, fd.gyro_rate_rad_s):
                h, ns = hdr(float(t), "B")
                msg = Imu(header=h, orientation=zero_q, orientation_covariance=nocov,
                          angular_velocity=Vec(x=math.nan, y=float(wy), z=math.nan),
                          angular_velocity_covariance=np.zeros(9), linear_acceleration=Vec(x=0.0, y=0.0, z=0.0),
                          linear_acceleration_covariance=nocov)
                w.write(tg, ns, st.serialize_cdr(msg, SENSOR_TOPICS["gyro"][1]))
        gtp: dict[str, Any] = {}
        for t, name, value in fd.commands:
            if name not in GROUND_TOPICS:
                raise MagsatError(f"ground command {name!r} unknown; known: {', '.join(GROUND_TOPICS)}")
            topic, typ, k = GROUND_TOPICS[name]
            if name not in gtp:
                gtp[name] = w.add_topic(topic, typ)
            ns = int(round(float(t) * 1e9))
            if typ.endswith("Float64"):
                msg = T[typ](data=float(value) * float(k))
            elif typ.endswith("Bool"):
                msg = T[typ](data=bool(value))
            else:
                msg = T[typ](data=str(value))
            w.write(gtp[name], ns, st.serialize_cdr(msg, typ))
        counts = {t.name: t.count for t in w.topics.values()}
    return counts


def read_flight_bag(path: str | Path, default_epoch_utc: str | None = None) -> FlightData:
    """Read a flight bag (topics above) through ``magsat_ros.bag.load_bag``."""
    from ..bag import BagReader, load_bag
    from ..bag.errors import BagError

    try:
        reader = BagReader(path)
    except BagError as exc:
        raise FlightDataError(f"{path}: {exc}") from None
    if reader.truncated:    # a half-written bag is refused (docs/ROBUSTNESS.md), not diagnosed in part
        raise FlightDataError(f"{path}: truncated bag (no summary, unreadable tail); run `magsat bag repair` first")
    cd = reader.custom_data()
    epoch_text = cd.get("epoch_utc") or default_epoch_utc
    if not epoch_text:
        raise FlightDataError(f"{path}: no epoch_utc in the bag's custom_data; give a model config with epoch_utc")
    epoch = parse_utc(epoch_text)
    names = {v[0] for v in TOPICS.values()} | {v[0] for v in SENSOR_TOPICS.values()}
    need = TOPICS["attitude"][0]
    odom = GRAPH_TRUTH["odom"][0]
    if need not in reader.topics and odom not in reader.topics:
        raise FlightDataError(f"{path}: no definitive attitude topic {need} nor the graph's {odom} "
                              f"(topics: {', '.join(sorted(reader.topics))})")
    ground = {v[0]: k for k, v in GROUND_TOPICS.items()}
    extra = set()
    if need not in reader.topics:
        extra.add(odom)
    if TOPICS["boom"][0] not in reader.topics and GRAPH_TRUTH["joints"][0] in reader.topics:
        extra.add(GRAPH_TRUTH["joints"][0])
    if FSW_STATUS[0] in reader.topics:
        extra.add(FSW_STATUS[0])
    wanted = [n for n in reader.topics if n in names or n in ground or n in extra]
    data = load_bag(reader, wanted)

    def stamp_s(d: dict[str, np.ndarray]) -> np.ndarray:
        if "header.stamp.sec" in d and d["header.stamp.sec"].size:
            return d["header.stamp.sec"].astype(float) + d["header.stamp.nanosec"].astype(float) * 1e-9
        return d["t_s"].astype(float)

    if need in data:
        a = data[need]
        pre = "quaternion."
    else:
        a = data[odom]
        pre = "pose.pose.orientation."
    t = stamp_s(a)
    q = np.stack([a[pre + "x"], a[pre + "y"], a[pre + "z"], a[pre + "w"]], axis=1).astype(float)
    order = np.argsort(t, kind="stable")
    t, q = t[order], q[order]
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, q = t[keep], q[keep]

    def joint(topic: str, field: str) -> tuple[np.ndarray, np.ndarray]:
        if topic not in data or data[topic]["t_s"].size == 0:
            return np.zeros(0), np.zeros(0)
        d = data[topic]
        col = d[field]
        vals = np.array([float(np.asarray(v).ravel()[0]) if np.size(v) else np.nan for v in col]) \
            if col.dtype == object else np.asarray(col, dtype=float).reshape(col.shape[0], -1)[:, 0]
        return stamp_s(d), vals

    tt, w = joint(TOPICS["tach"][0], "velocity")
    tb, L = joint(TOPICS["boom"][0], "position")
    if tb.size == 0 and GRAPH_TRUTH["joints"][0] in data and data[GRAPH_TRUTH["joints"][0]]["t_s"].size:
        d = data[GRAPH_TRUTH["joints"][0]]
        names_j = list(d["name"][0])
        j = names_j.index("trim_boom") if "trim_boom" in names_j else 1
        tb = stamp_s(d)
        L = np.array([float(np.asarray(v)[j]) for v in d["position"]])
    ctopic = TOPICS["coil"][0]
    if ctopic in data and data[ctopic]["t_s"].size:
        c = data[ctopic]
        tc = stamp_s(c)
        coil = np.stack([c["vector.x"], c["vector.y"], c["vector.z"]], axis=1).astype(float)
    else:
        tc, coil = np.zeros(0), np.zeros((0, 3))
    commands: list[tuple[float, str, Any]] = []
    for topic, name in ground.items():
        if topic not in data:
            continue
        d = data[topic]
        k = GROUND_TOPICS[name][2]
        for ts, v in zip(stamp_s(d), d["data"]):
            value: Any = float(v) / k if k is not None else (bool(v) if name == "coils_enabled" else str(v))
            if k is not None and name != "boom_length_m":
                value = round(value, 9)
            commands.append((float(ts), name, value))
    commands.sort(key=lambda c: c[0])
    if FSW_STATUS[0] in data and data[FSW_STATUS[0]]["t_s"].size:
        commands = _with_status_settings(commands, stamp_s(data[FSW_STATUS[0]]), data[FSW_STATUS[0]]["status"])
    fd = FlightData(epoch, t, q, tt, w * RPM_PER_RAD_S, tc, coil, tb, L, commands, str(path))
    itopic, gtopic = SENSOR_TOPICS["ir"][0], SENSOR_TOPICS["gyro"][0]
    if itopic in data and data[itopic]["t_s"].size:
        d = data[itopic]
        ti = stamp_s(d)
        ir = np.stack([d["vector.x"], d["vector.y"]], axis=1).astype(float)
        ok = np.all(np.isfinite(ir), axis=1)
        o = np.argsort(ti[ok], kind="stable")
        fd.ir_t_s, fd.ir_roll_pitch_rad = ti[ok][o], ir[ok][o]
    if gtopic in data and data[gtopic]["t_s"].size:
        d = data[gtopic]
        tg = stamp_s(d)
        wy = np.asarray(d["angular_velocity.y"], dtype=float)
        ok = np.isfinite(wy)
        o = np.argsort(tg[ok], kind="stable")
        fd.gyro_t_s, fd.gyro_rate_rad_s = tg[ok][o], wy[ok][o]
    fd.check()
    return fd


def _status_value(name: str, text: str) -> Any:
    if name == "coils_enabled":
        return text.strip().lower() == "true"
    if name == "fsw_mode":
        return text.strip()
    return round(float(text), 9)


def _with_status_settings(commands: list[tuple[float, str, Any]], t_s: np.ndarray,
                          statuses: Any) -> list[tuple[float, str, Any]]:
    """Ground commands plus the settings the fsw status reports (module docstring): power-on values at t = 0,
    and changes no recorded ground command explains at the report's time."""
    out = list(commands)
    prev: dict[str, Any] = {}
    t_prev = -math.inf
    for ts, arr in sorted(zip((float(t) for t in t_s), statuses), key=lambda x: x[0]):
        st = next((x for x in arr if getattr(x, "name", "") == "fsw"), arr[0] if len(arr) else None)
        if st is None:
            continue
        vals = {kv.key: kv.value for kv in st.values}
        for key, name in FSW_STATUS_KEYS.items():
            if key not in vals:
                continue
            try:
                v = _status_value(name, vals[key])
            except ValueError:
                continue
            if name not in prev:                                   # first report: the setting in force
                if not any(n == name and t <= ts for t, n, _ in commands):
                    out.append((0.0, name, v))
            elif v != prev[name]:
                if not any(n == name and t_prev < t <= ts and cv == v for t, n, cv in commands):
                    out.append((ts, name, v))
            prev[name] = v
        t_prev = ts
    out.sort(key=lambda c: c[0])
    return out


def read_flight(path: str | Path, default_epoch_utc: str | None = None) -> FlightData:
    """A bag directory / .mcap, or the documented CSV (``*.csv``)."""
    from .flightdata import read_flight_csv
    p = Path(path)
    if p.suffix.lower() == ".csv":
        return read_flight_csv(p)
    if not p.exists():
        raise FlightDataError(f"{p}: no such bag or CSV file")
    return read_flight_bag(p, default_epoch_utc)
