"""The hot-path CDR codecs (ros/runtime/wire.py) against rclpy's own serializer and deserializer (the truth).

- encode: rclpy deserializes our bytes into a message whose every field equals the template's, except the
  encoded numbers, which equal the values given; and our bytes equal rclpy's serialization of that message
  on every content byte (padding excluded, as it is unspecified on the wire; ours is zero);
- decode: reads back the numbers of any message rclpy serializes with the template's layout, and refuses
  (None) one whose layout differs (another frame id, other joint names), which ``read`` then parses through
  rclpy;
- the conversions' value forms equal their message forms (fill_truth/state_from_truth, meas, act).
"""
from __future__ import annotations

import math
import random
import struct
import zlib

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from magsat_ros.ros.runtime import conversions as cv
from magsat_ros.ros.runtime.wire import cdr_layout, hot_layouts, stamp_parts, step_of_parts

LAYOUTS = hot_layouts(gyro_sigma_rad_s=3.0e-5)


def _rand_values(layout, rng):
    vals = []
    for path in layout.fields:
        if path.endswith(".sec"):
            vals.append(rng.randrange(0, 2**31 - 1))
        elif path.endswith(".nanosec"):
            vals.append(rng.randrange(0, 10**9))
        else:
            vals.append(rng.choice([rng.uniform(-1e7, 1e7), rng.uniform(-1, 1) * 1e-9, 0.0, -0.0, math.inf]))
    return tuple(vals)


def _set(msg, path, value):
    parts = path.split(".")
    obj = msg
    for p in parts[:-1]:
        obj = getattr(obj, p)
    last = parts[-1]
    if last.endswith("]"):
        name, idx = last[:-1].split("[")
        seq = list(getattr(obj, name))
        seq[int(idx)] = value
        setattr(obj, name, seq)
    else:
        setattr(obj, last, value)


def _content_mask(msg):
    n, items = cdr_layout(msg)
    mask = np.zeros(n, bool)
    mask[:4] = True
    for _p, off, size, _c in items:
        mask[off:off + size] = True
    return n, mask


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_encode_is_what_rclpy_reads_and_writes(name: str) -> None:
    layout = LAYOUTS[name]
    rng = random.Random(zlib.crc32(name.encode()))          # fixed per layout (hash() is salted per process)
    template = deserialize_message(layout.template, layout.msg_type)
    for _ in range(20):
        vals = _rand_values(layout, rng)
        data = layout.encode(vals)
        got = deserialize_message(data, layout.msg_type)
        want = deserialize_message(layout.template, layout.msg_type)
        for path, v in zip(layout.fields, vals):
            _set(want, path, v)
        ref = serialize_message(want)
        n, mask = _content_mask(want)
        again = serialize_message(got)          # (message equality would fail on the NaN fields)
        assert bytes(np.frombuffer(again[:n], np.uint8)[mask]) == bytes(np.frombuffer(ref[:n], np.uint8)[mask])
        assert layout.values_of(got) == vals
        assert len(data) == n
        assert bytes(np.frombuffer(data, np.uint8)[mask]) == bytes(np.frombuffer(ref[:n], np.uint8)[mask])
        assert not any(np.frombuffer(data, np.uint8)[~mask])          # padding is zero
        assert layout.decode(ref) == vals                              # rclpy's bytes (spare capacity too)
    assert type(got) is type(template)


def test_decode_refuses_another_layout_and_read_falls_back_to_rclpy() -> None:
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    odom = Odometry()
    odom.header.frame_id = "earth"           # a foreign publisher's frame id: another layout
    odom.pose.pose.position.x = 7.5
    odom.header.stamp.sec = 12
    data = serialize_message(odom)
    lay = LAYOUTS["truth"]
    assert lay.decode(data) is None
    vals = lay.read(data)
    assert vals[0] == 12 and vals[2] == 7.5
    # a JointState without the joints the reader needs: read refuses instead of raising
    js = JointState(name=["other"], position=[1.0])
    assert LAYOUTS["joints"].read(serialize_message(js)) is None
    # covariances are free in the truth layout: a publisher that fills them is still read by offset
    odom2 = deserialize_message(lay.template, Odometry)
    odom2.pose.covariance = [1.0] * 36
    assert lay.decode(serialize_message(odom2)) is not None


def test_value_forms_equal_the_message_forms() -> None:
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from magsat_ros.core.dynamics import NA, NX

    rng = np.random.default_rng(3)
    x = rng.normal(size=NX)
    r, v = rng.normal(size=3) * 7e6, rng.normal(size=3) * 7e3
    odom, joints = Odometry(), JointState()
    cv.fill_truth(odom, joints, x, r, v, 12.5, -3e-4, 1234, 1.0)
    ov, jv = cv.truth_values(x, r, v, 12.5, -3e-4, 1234, 1.0)
    assert LAYOUTS["truth"].values_of(odom) == ov and LAYOUTS["joints"].values_of(joints) == jv
    x1, r1, v1 = cv.state_from_truth(odom, joints, 0.02)
    x2, r2, v2 = cv.state_from_truth_values(ov, jv, 0.02)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_array_equal(v1, v2)
    act = rng.normal(size=NA)
    cj, cc = JointState(), __import__("geometry_msgs.msg", fromlist=["Vector3Stamped"]).Vector3Stamped()
    cv.fill_actuators(cj, cc, act, 9, 1.0)
    np.testing.assert_array_equal(
        cv.act_from_values(LAYOUTS["cmd_joints"].values_of(cj), LAYOUTS["cmd_coil"].values_of(cc)),
        cv.act_from_msgs(cj, cc))
    for k in (0, 1, 86399, 10**7):
        sec, nsec = stamp_parts(k, 0.25)
        t = cv.stamp(k, 0.25)
        assert (sec, nsec) == (t.sec, t.nanosec) and step_of_parts(sec, nsec, 0.25) == k


def test_layout_walker_matches_rclpy_on_every_number() -> None:
    """cdr_layout's offsets, checked by writing each number of a Imu/Odometry through struct at its offset."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Imu

    for msg in (Odometry(), Imu()):
        n, items = cdr_layout(msg)
        data = serialize_message(msg)
        assert n <= len(data)
        buf = bytearray(data[:n])
        for i, (_p, off, size, code) in enumerate(items):
            if code == "d":
                struct.pack_into("<d", buf, off, float(i) + 0.5)
        back = deserialize_message(bytes(buf), type(msg))
        for i, (path, _off, _size, code) in enumerate(items):
            if code == "d":
                obj = back
                for part in path.split("."):
                    if part.endswith("]"):
                        name, idx = part[:-1].split("[")
                        obj = getattr(obj, name)[int(idx)]
                    else:
                        obj = getattr(obj, part)
                assert obj == float(i) + 0.5, path
