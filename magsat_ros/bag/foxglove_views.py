"""The derived channels a Foxglove viewer gets besides the graph's own topics (ROS-free).

Each channel is JSON-encoded with a JSON schema: the Foxglove schemas by their own names (``foxglove.FrameTransforms``
for the 3D panel, ``foxglove.Log`` for the Log panel), and plot-ready records of named numeric fields (units in
their names) for the Plot and State Transitions panels. The Foxglove bridge node (ros/nodes/foxglove_bridge.py)
fills them from the live graph, ``magsat bag export BAG --foxglove`` from a recorded bag; both through these
functions, so a layout (share/magsat_ros/foxglove/magsat.json) opens on either.

| channel | schema | from | fields |
|---|---|---|---|
| ``/foxglove/tf`` | foxglove.FrameTransforms | /magsat/truth/odom | N -> B (q_BN), N -> O (the orbit frame), zero translation |
| ``/foxglove/attitude`` | magsat.Attitude | /magsat/truth/odom | ra_deg, dec_deg (pitch axis +y_B minus NON), roll_deg, pitch_deg, yaw_deg (3-1-2 of B in O), altitude_km |
| ``/foxglove/wheel`` | magsat.Wheel | /magsat/truth/joints, /magsat/fsw/status | wheel_speed_rpm, boom_length_m; dump_band_rpm and its edges about the nominal speed, dump_band_high/low_rpm (fsw status) |
| ``/foxglove/environment`` | magsat.Environment | /magsat/environment/density | density_kg_m3 |
| ``/foxglove/coils`` | magsat.Coils | /magsat/cmd/coil_dipole | dipole_x/y/z_A_m2, firing_x/y/z (0/1), firing (any) |
| ``/foxglove/log`` | foxglove.Log | /magsat/events, command verdicts | fault starts/ends/schedules, commands refused or acknowledged |

Times: sim time (ns) as the message log time and in every ``timestamp``.
"""
from __future__ import annotations

import json
import math
from typing import Any, Iterable, Mapping

import numpy as np

from ..core.derived import attitude_sample, frame_quaternions

__all__ = ["CHANNELS", "SOURCES", "LOG_LEVEL", "stamp", "transforms", "attitude", "wheel", "environment", "coils",
           "log", "event_logs", "schema_json", "RPM_PER_RAD_S"]

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
#: foxglove.Log levels
LOG_LEVEL = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}

_TIME = {"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0},
                                                         "nsec": {"type": "integer", "minimum": 0}}}
_VEC = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_FRAME_TRANSFORM = {"type": "object", "title": "foxglove.FrameTransform", "properties": {
    "timestamp": _TIME, "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
    "translation": _VEC, "rotation": _QUAT}}


def _record(title: str, fields: Iterable[str]) -> dict[str, Any]:
    return {"type": "object", "title": title,
            "properties": {"timestamp": _TIME, **{f: {"type": "number"} for f in fields}}}


#: channel -> (schema name, JSON schema)
CHANNELS: dict[str, tuple[str, dict[str, Any]]] = {
    "/foxglove/tf": ("foxglove.FrameTransforms", {"type": "object", "title": "foxglove.FrameTransforms",
                                                  "properties": {"transforms": {"type": "array",
                                                                                "items": _FRAME_TRANSFORM}}}),
    "/foxglove/attitude": ("magsat.Attitude", _record("magsat.Attitude", ("ra_deg", "dec_deg", "roll_deg",
                                                                          "pitch_deg", "yaw_deg", "altitude_km"))),
    "/foxglove/wheel": ("magsat.Wheel", _record("magsat.Wheel", ("wheel_speed_rpm", "boom_length_m",
                                                                 "dump_band_rpm", "dump_band_high_rpm",
                                                                 "dump_band_low_rpm"))),
    "/foxglove/environment": ("magsat.Environment", _record("magsat.Environment", ("density_kg_m3",))),
    "/foxglove/coils": ("magsat.Coils", _record("magsat.Coils", ("dipole_x_A_m2", "dipole_y_A_m2", "dipole_z_A_m2",
                                                                 "firing_x", "firing_y", "firing_z", "firing"))),
    "/foxglove/log": ("foxglove.Log", {"type": "object", "title": "foxglove.Log", "properties": {
        "timestamp": _TIME, "level": {"type": "integer", "minimum": 0, "maximum": 5},
        "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0}}}),
}
#: channel -> the graph topics it is made from
SOURCES: dict[str, tuple[str, ...]] = {
    "/foxglove/tf": ("/magsat/truth/odom",), "/foxglove/attitude": ("/magsat/truth/odom",),
    "/foxglove/wheel": ("/magsat/truth/joints", "/magsat/fsw/status"),
    "/foxglove/environment": ("/magsat/environment/density",), "/foxglove/coils": ("/magsat/cmd/coil_dipole",),
    "/foxglove/log": ("/magsat/events",),
}


def schema_json(channel: str) -> bytes:
    return json.dumps(CHANNELS[channel][1]).encode()


def stamp(t_ns: int) -> dict[str, int]:
    return {"sec": int(t_ns) // 1_000_000_000, "nsec": int(t_ns) % 1_000_000_000}


def transforms(t_ns: int, q_BN: Any, r_N_m: Any, v_N_m_s: Any) -> dict[str, Any]:
    """foxglove.FrameTransforms: N -> B and N -> O at sim time ``t_ns``."""
    q = frame_quaternions(np.asarray(q_BN, float), np.asarray(r_N_m, float), np.asarray(v_N_m_s, float))
    ts = stamp(t_ns)
    return {"transforms": [
        {"timestamp": ts, "parent_frame_id": "N", "child_frame_id": child,
         "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
         "rotation": {k: float(v) for k, v in zip("xyzw", q[child])}} for child in ("B", "O")]}


def attitude(t_ns: int, q_BN: Any, r_N_m: Any, v_N_m_s: Any, earth_radius_km: float) -> dict[str, Any]:
    out: dict[str, Any] = {"timestamp": stamp(t_ns)}
    out.update(attitude_sample(np.asarray(q_BN, float), np.asarray(r_N_m, float), np.asarray(v_N_m_s, float)))
    out["altitude_km"] = float(np.linalg.norm(np.asarray(r_N_m, float))) / 1e3 - float(earth_radius_km)
    return out


def wheel(t_ns: int, wheel_rad_s: float, boom_length_m: float, dump_band_rpm: float | None,
          nominal_rpm: float) -> dict[str, Any]:
    """Wheel speed and boom length; with the fsw's dump band, the band's edges about the nominal speed."""
    out = {"timestamp": stamp(t_ns), "wheel_speed_rpm": float(wheel_rad_s) * RPM_PER_RAD_S,
           "boom_length_m": float(boom_length_m)}
    if dump_band_rpm is not None:
        out["dump_band_rpm"] = float(dump_band_rpm)
        out["dump_band_high_rpm"] = float(nominal_rpm) + float(dump_band_rpm)
        out["dump_band_low_rpm"] = float(nominal_rpm) - float(dump_band_rpm)
    return out


def environment(t_ns: int, density_kg_m3: float) -> dict[str, Any]:
    return {"timestamp": stamp(t_ns), "density_kg_m3": float(density_kg_m3)}


def coils(t_ns: int, dipole_A_m2: Any) -> dict[str, Any]:
    d = [float(x) for x in dipole_A_m2]
    out: dict[str, Any] = {"timestamp": stamp(t_ns)}
    for axis, v in zip("xyz", d):
        out[f"dipole_{axis}_A_m2"] = v
        out[f"firing_{axis}"] = int(v != 0.0)
    out["firing"] = int(any(v != 0.0 for v in d))
    return out


def log(t_ns: int, level: str, message: str, name: str) -> dict[str, Any]:
    return {"timestamp": stamp(t_ns), "level": LOG_LEVEL[level], "message": message, "name": name, "file": "",
            "line": 0}


def event_logs(t_ns: int, statuses: Iterable[tuple[str, str, Mapping[str, str]]]) -> list[dict[str, Any]]:
    """foxglove.Log records of one /magsat/events message: (status name, message, {key: value}) each."""
    out = []
    for name, message, kv in statuses:
        phase = kv.get("phase", "")
        level = "warning" if phase in ("start", "scheduled") else "info"
        out.append(log(t_ns, level, f"{kv.get('fault', name)} {phase}: {message}".strip(), "events"))
    return out


def derived_records(data: Mapping[str, Mapping[str, np.ndarray]], earth_radius_km: float,
                    nominal_rpm: float) -> list[tuple[str, int, dict[str, Any]]]:
    """(channel, log time ns, record) of every derived channel the loaded bag allows (``load_bag`` arrays)."""
    out: list[tuple[str, int, dict[str, Any]]] = []

    def stamps(d: Mapping[str, np.ndarray]) -> list[int]:
        if "header.stamp.sec" in d:
            return [int(s) * 1_000_000_000 + int(n) for s, n in zip(d["header.stamp.sec"], d["header.stamp.nanosec"])]
        return [int(t) for t in d["log_time_ns"]]

    o = data.get("/magsat/truth/odom")
    if o is not None:
        q = np.stack([o[f"pose.pose.orientation.{c}"] for c in "xyzw"], axis=1)
        r = np.stack([o[f"pose.pose.position.{c}"] for c in "xyz"], axis=1)
        v = np.stack([o[f"twist.twist.linear.{c}"] for c in "xyz"], axis=1)
        for t, qq, rr, vv in zip(stamps(o), q, r, v):
            out.append(("/foxglove/tf", t, transforms(t, qq, rr, vv)))
            out.append(("/foxglove/attitude", t, attitude(t, qq, rr, vv, earth_radius_km)))
    band: list[tuple[int, float]] = []
    st = data.get("/magsat/fsw/status")
    if st is not None:
        for t, sts in zip(st["log_time_ns"], st["status"]):
            kv = {x.key: x.value for x in sts[0].values} if len(sts) else {}
            try:
                band.append((int(t), float(kv["dump_band_rpm"])))
            except (KeyError, ValueError):
                pass
    j = data.get("/magsat/truth/joints")
    if j is not None:
        k = 0
        for t, vel, pos in zip(stamps(j), j["velocity"], j["position"]):
            while k < len(band) and band[k][0] <= t:
                k += 1
            if len(vel) and len(pos) > 1:
                out.append(("/foxglove/wheel", t, wheel(t, vel[0], pos[1], band[k - 1][1] if k else None,
                                                        nominal_rpm)))
    d = data.get("/magsat/environment/density")
    if d is not None:
        out += [("/foxglove/environment", int(t), environment(int(t), x)) for t, x in zip(d["log_time_ns"], d["data"])]
    c = data.get("/magsat/cmd/coil_dipole")
    if c is not None:
        out += [("/foxglove/coils", t, coils(t, (x, y, z)))
                for t, x, y, z in zip(stamps(c), c["vector.x"], c["vector.y"], c["vector.z"])]
    e = data.get("/magsat/events")
    if e is not None:
        for t, sts in zip(stamps(e), e["status"]):
            recs = event_logs(t, [(s.name, s.message, {x.key: x.value for x in s.values}) for s in sts])
            out += [("/foxglove/log", t, rec) for rec in recs]
    return sorted(out, key=lambda x: x[1])


def export_foxglove(path: Any, out: Any = None, params: Any = None) -> dict[str, Any]:
    """One MCAP file: every message of the bag as recorded (ros2msg / CDR) plus the derived channels (JSON)."""
    import os
    from pathlib import Path

    from mcap.writer import CompressionType, Writer

    from .errors import BagExistsError
    from .load import load_bag
    from .reader import BagReader

    if params is None:
        from ..core.params import load_params
        params = load_params()
    reader = BagReader(path)
    dest = Path(out) if out is not None else Path(str(Path(path)).rstrip(os.sep) + "_foxglove.mcap")
    if dest.exists():
        raise BagExistsError(f"{dest} exists already, not overwriting")
    sources = sorted({t for s in SOURCES.values() for t in s} & set(reader.topics))
    records = derived_records(load_bag(reader, sources), float(params["earth_radius_km"]),
                              float(params["wheel_speed_nominal_rpm"]))
    counts: dict[str, int] = {}
    with open(dest, "xb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="magsat_ros")
        ids: dict[str, int] = {}
        for name, meta in sorted(reader.topics.items()):
            sid = w.register_schema(name=meta.type, encoding=meta.schema_encoding or "ros2msg",
                                    data=meta.schema_text.encode())
            ids[name] = w.register_channel(topic=name, message_encoding="cdr", schema_id=sid)
        for name, (sname, _schema) in CHANNELS.items():
            sid = w.register_schema(name=sname, encoding="jsonschema", data=schema_json(name))
            ids[name] = w.register_channel(topic=name, message_encoding="json", schema_id=sid)
        it = iter(records)
        nxt = next(it, None)
        for m in reader.messages():
            while nxt is not None and nxt[1] <= m.log_time_ns:
                w.add_message(ids[nxt[0]], log_time=nxt[1], data=json.dumps(nxt[2]).encode(), publish_time=nxt[1])
                counts[nxt[0]] = counts.get(nxt[0], 0) + 1
                nxt = next(it, None)
            w.add_message(ids[m.topic], log_time=m.log_time_ns, data=m.data, publish_time=m.receive_time_ns,
                          sequence=m.sequence % 2**32)
            counts[m.topic] = counts.get(m.topic, 0) + 1
        while nxt is not None:
            w.add_message(ids[nxt[0]], log_time=nxt[1], data=json.dumps(nxt[2]).encode(), publish_time=nxt[1])
            counts[nxt[0]] = counts.get(nxt[0], 0) + 1
            nxt = next(it, None)
        w.finish()
    return {"bag": str(path), "output": str(dest), "messages": counts,
            "derived": {k: v for k, v in counts.items() if k in CHANNELS}}
