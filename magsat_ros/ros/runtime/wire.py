"""Fixed-layout CDR codecs for the lockstep hot path, derived from rclpy's own serializer at start-up.

Why: a lockstep control cycle moves ~13 messages; building and reading rosidl Python message objects
(``Odometry()`` alone is ~40 nested property setters, its deserialization ~100 us) costs more CPU than the
physics. Every hot message of the graph has a fixed layout once its strings (frame ids, joint names) and
sequence lengths are fixed, so its CDR bytes are a constant template with numbers at constant offsets.

``FixedLayout(msg_type, template, fields)``:
- ``template`` is a message filled exactly as the node's slow-path fill function fills it (conversions.py);
  its bytes come from ``rclpy.serialization.serialize_message``;
- ``fields`` are dotted paths (``"header.stamp.sec"``, ``"pose.pose.position.x"``, ``"position[1]"``) of the
  numbers that change per message, in wire order; the offset of each is found by serializing the template
  with that field set to two values that differ in every byte and reading where the bytes differ;
- ``free`` paths are numbers a foreign publisher may set differently (covariances, unsensed axes) and that
  this reader ignores.

``encode(values)`` returns bytes identical to rclpy's serialization of the same message (tested);
``decode(data)`` returns the field values, or ``None`` when ``data`` does not have the template's layout
(another frame id, other joint names, a big-endian writer...): the caller then falls back to
``deserialize_message`` and the slow path, so a foreign publisher on a hot topic is still understood.
"""
from __future__ import annotations

import re
import struct
from typing import Any, Sequence

from rclpy.serialization import serialize_message

from .conversions import stamp_parts, step_of_parts   # re-exported: the nodes' hot paths take them from here

__all__ = ["FixedLayout", "cdr_layout", "hot_layouts", "stamp_parts", "step_of_parts"]

_PRIM = {"double": "d", "float": "f", "int64": "q", "uint64": "Q", "int32": "i", "uint32": "I", "int16": "h",
         "uint16": "H", "int8": "b", "uint8": "B", "byte": "B", "char": "B", "octet": "B", "boolean": "?"}
_SEQ = re.compile(r"sequence<(.+?)(?:, *\d+)?>")
_ARR = re.compile(r"(.+)\[(\d+)\]")
_PATH = re.compile(r"([A-Za-z_][A-Za-z_0-9]*)(?:\[(\d+|\*)\])?")
_ORIGIN = 4          # CDR alignment is relative to the end of the 4-byte encapsulation header


def _align(off: int, size: int) -> int:
    return _ORIGIN + -(-(off - _ORIGIN) // size) * size


def _walk_field(ftype: str, value: Any, path: str, off: int, out: list[tuple[str, int, int, str | None]]) -> int:
    if ftype in _PRIM:
        code = _PRIM[ftype]
        size = struct.calcsize("<" + code)
        off = _align(off, size)
        out.append((path, off, size, code))
        return off + size
    if ftype == "string":
        off = _align(off, 4)
        n = len(value.encode("utf-8")) + 1
        out.append((path + "#len", off, 4, "I"))
        out.append((path + "#str", off + 4, n, None))
        return off + 4 + n
    m = _SEQ.fullmatch(ftype)
    if m is not None:
        off = _align(off, 4)
        out.append((path + "#len", off, 4, "I"))
        off += 4
        for i, e in enumerate(value):
            off = _walk_field(m.group(1), e, f"{path}[{i}]", off, out)
        return off
    m = _ARR.fullmatch(ftype)
    if m is not None:
        for i in range(int(m.group(2))):
            off = _walk_field(m.group(1), value[i], f"{path}[{i}]", off, out)
        return off
    return _walk_msg(value, path + ".", off, out)


def _walk_msg(msg: Any, prefix: str, off: int, out: list[tuple[str, int, int, str | None]]) -> int:
    for name, ftype in msg.get_fields_and_field_types().items():
        off = _walk_field(ftype, getattr(msg, name), prefix + name, off, out)
    return off


def cdr_layout(msg: Any) -> tuple[int, list[tuple[str, int, int, str | None]]]:
    """(length, [(path, offset, size, struct code or None for string bytes)]) of ``msg``'s CDR (XCDR1, LE).

    Bytes of the message not listed are alignment padding (their content is unspecified on the wire).
    """
    out: list[tuple[str, int, int, str | None]] = []
    return _walk_msg(msg, "", _ORIGIN, out), out


def _expand(msg: Any, paths: Sequence[str]) -> list[str]:
    """``"a.b[*]"`` -> ``"a.b[0]" ... "a.b[n-1]"`` for an array of the template."""
    out: list[str] = []
    for path in paths:
        if path.endswith("[*]"):
            obj: Any = msg
            for part in path[:-3].split("."):
                obj = getattr(obj, part)
            out += [f"{path[:-3]}[{i}]" for i in range(len(obj))]
        else:
            out.append(path)
    return out


class FixedLayout:
    """CDR codec of one message type with a fixed layout (module docstring)."""

    def __init__(self, msg_type: Any, template: Any, fields: Sequence[str], free: Sequence[str] = ()) -> None:
        if not isinstance(template, msg_type):
            raise TypeError(f"template is a {type(template).__name__}, not a {msg_type.__name__}")
        self.msg_type = msg_type
        self.fields = tuple(fields)
        data = bytearray(serialize_message(template))
        n, items = cdr_layout(template)
        if n > len(data) or data[:2] != b"\x00\x01":
            raise ValueError(f"{msg_type.__name__}: CDR layout of {n} bytes does not fit the {len(data)} "
                             "serialized (not little-endian XCDR1?)")
        del data[n:]        # serialize_message may return spare capacity past the content; the wire carries n
        where = {path: (off, size, code) for path, off, size, code in items}
        # self-check of the walker against rclpy's serializer: every number where the walker says it is
        content = [False] * n
        content[0:4] = [True] * 4
        for path, off, size, code in items:
            content[off:off + size] = [True] * size
            if code is not None and code != "?":
                parts = path.split("#")[0]
                if path.endswith("#len"):
                    continue
                val = _value(template, parts)
                if struct.pack("<" + code, val) != bytes(data[off:off + size]) and val == val:
                    raise ValueError(f"{msg_type.__name__}.{path}: walker offset {off} disagrees with rclpy")
        for i in range(n):
            if not content[i]:
                data[i] = 0            # padding: zero, so that encodings are deterministic
        self.template = bytes(data)
        spans = []
        for path in self.fields:
            if path not in where or where[path][2] is None:
                raise ValueError(f"{msg_type.__name__}: no number field {path!r}")
            spans.append(where[path])
        offs = [sp[0] for sp in spans]
        if offs != sorted(offs) or len(set(offs)) != len(offs):
            raise ValueError(f"{msg_type.__name__}: fields must be given in wire order, without repeats")
        ignored = [not c for c in content]
        for off, size, _c in spans:
            ignored[off:off + size] = [True] * size
        for path in _expand(template, free):
            if path not in where:
                raise ValueError(f"{msg_type.__name__}: no field {path!r}")
            off, size, _c = where[path]
            ignored[off:off + size] = [True] * size
        # runs of contiguous fields (no padding between) -> one struct each
        groups: list[tuple[struct.Struct, int, int, int]] = []
        a = 0
        while a < len(spans):
            b = a + 1
            while b < len(spans) and spans[b][0] == spans[b - 1][0] + spans[b - 1][1]:
                b += 1
            groups.append((struct.Struct("<" + "".join(str(sp[2]) for sp in spans[a:b])), spans[a][0], a, b))
            a = b
        self._groups = tuple(groups)
        # what a reader checks: every content byte that is neither a field nor free (encapsulation, string
        # lengths and contents, sequence lengths, constant numbers); padding is never compared
        checks: list[tuple[int, int, bytes]] = []
        i = 0
        while i < n:
            if ignored[i]:
                i += 1
                continue
            j = i
            while j < n and not ignored[j]:
                j += 1
            checks.append((i, j, self.template[i:j]))
            i = j
        self._checks = tuple(checks)

    def encode(self, values: Sequence[Any]) -> bytes:
        """CDR bytes of the template with ``values`` (one per field, in the order given)."""
        buf = bytearray(self.template)
        for st, off, a, b in self._groups:
            st.pack_into(buf, off, *values[a:b])
        return bytes(buf)

    def values_of(self, msg: Any) -> tuple[Any, ...]:
        """The field values of a message object (the slow path; same order as ``decode``)."""
        return tuple(_value(msg, path) for path in self.fields)

    def read(self, data: bytes) -> tuple[Any, ...] | None:
        """``decode``, else rclpy's deserializer + ``values_of``; None if the message lacks a field (e.g. a
        foreign JointState without the joint this reader needs) or does not deserialize."""
        vals = self.decode(data)
        if vals is not None:
            return vals
        from rclpy.serialization import deserialize_message

        try:
            return self.values_of(deserialize_message(data, self.msg_type))
        except (IndexError, AttributeError, TypeError, ValueError, RuntimeError):
            return None

    def decode(self, data: bytes) -> tuple[Any, ...] | None:
        """The field values of ``data``, or None if ``data`` is not of this layout."""
        if len(data) < len(self.template):
            return None
        for a, b, ref in self._checks:
            if data[a:b] != ref:
                return None
        out: list[Any] = []
        for st, off, _a, _b in self._groups:
            out.extend(st.unpack_from(data, off))
        return tuple(out)


def _value(msg: Any, path: str) -> Any:
    obj: Any = msg
    for part in path.split("."):
        m = _PATH.fullmatch(part)
        if m is None:
            raise ValueError(f"bad field path {path!r}")
        obj = getattr(obj, m.group(1))
        if m.group(2) is not None:
            obj = obj[int(m.group(2))]
    return obj


# ---------------------------------------------------------------- the graph's hot layouts (docs/ROS_INTERFACE.md)
_STAMP = ("header.stamp.sec", "header.stamp.nanosec")
_XYZ = (".x", ".y", ".z")


def hot_layouts(gyro_sigma_rad_s: float = 0.0) -> dict[str, FixedLayout]:
    """The fixed layouts of the lockstep messages, templates filled by conversions.py's own fill functions."""
    import numpy as np
    from geometry_msgs.msg import Vector3Stamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState, MagneticField
    from std_msgs.msg import Float64

    from ...core.dynamics import NA, NX
    from . import conversions as cv

    odom, joints = Odometry(), JointState()
    cv.fill_truth(odom, joints, np.zeros(NX), np.zeros(3), np.zeros(3), 0.0, 0.0, 0, 1.0)
    ir, tach, gyro = Vector3Stamped(), JointState(), Imu()
    cv.fill_ir(ir, np.zeros(4), 0, 1.0)
    cv.fill_tach(tach, np.zeros(4), 0, 1.0)
    cv.fill_gyro(gyro, np.zeros(4), 0, 1.0, gyro_sigma_rad_s)
    cmd_j, cmd_c = JointState(), Vector3Stamped()
    cv.fill_actuators(cmd_j, cmd_c, np.zeros(NA), 0, 1.0)

    def frame(msg: Any, frame_id: str) -> Any:
        msg.header.frame_id = frame_id
        return msg

    return {
        "clock": FixedLayout(Clock, Clock(), ("clock.sec", "clock.nanosec")),
        "truth": FixedLayout(Odometry, odom, _STAMP + tuple("pose.pose.position" + a for a in _XYZ)
                             + tuple("pose.pose.orientation" + a for a in (".x", ".y", ".z", ".w"))
                             + tuple("twist.twist.linear" + a for a in _XYZ)
                             + tuple("twist.twist.angular" + a for a in _XYZ),
                             free=("pose.covariance[*]", "twist.covariance[*]")),
        "joints": FixedLayout(JointState, joints, _STAMP + ("position[0]", "position[1]", "velocity[0]",
                                                             "velocity[1]", "effort[0]", "effort[1]")),
        "euler": FixedLayout(Vector3Stamped, frame(Vector3Stamped(), cv.FRAME_O),
                             _STAMP + tuple("vector" + a for a in _XYZ)),
        "torque": FixedLayout(WrenchStamped, frame(WrenchStamped(), cv.FRAME_B),
                              _STAMP + tuple("wrench.torque" + a for a in _XYZ),
                              free=tuple("wrench.force" + a for a in _XYZ)),
        "field": FixedLayout(MagneticField, frame(MagneticField(), cv.FRAME_B),
                             _STAMP + tuple("magnetic_field" + a for a in _XYZ),
                             free=("magnetic_field_covariance[*]",)),
        "density": FixedLayout(Float64, Float64(), ("data",)),
        "wind": FixedLayout(Vector3Stamped, frame(Vector3Stamped(), cv.FRAME_B),
                            _STAMP + tuple("vector" + a for a in _XYZ)),
        "ir": FixedLayout(Vector3Stamped, ir, _STAMP + ("vector.x", "vector.y"), free=("vector.z",)),
        "tach": FixedLayout(JointState, tach, _STAMP + ("velocity[0]",)),
        "gyro": FixedLayout(Imu, gyro, _STAMP + ("angular_velocity.y",),
                            free=("orientation.x", "orientation.y", "orientation.z", "orientation.w",
                                  "orientation_covariance[*]", "angular_velocity.x", "angular_velocity.z",
                                  "angular_velocity_covariance[*]", "linear_acceleration.x",
                                  "linear_acceleration.y", "linear_acceleration.z",
                                  "linear_acceleration_covariance[*]")),
        "cmd_joints": FixedLayout(JointState, cmd_j, _STAMP + ("position[1]", "effort[0]")),
        "cmd_coil": FixedLayout(Vector3Stamped, cmd_c, _STAMP + tuple("vector" + a for a in _XYZ)),
    }
