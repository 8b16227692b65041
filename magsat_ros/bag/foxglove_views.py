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
