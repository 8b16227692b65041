"""The derived Foxglove channels (ROS-free) and the shipped layout: every field the layout plots is a field of its
channel's schema, and the records hold what they name (the wheel's band about the nominal speed, coil firings)."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

from magsat_ros.bag import foxglove_views as fv

LAYOUT = Path(__file__).resolve().parents[2] / "foxglove" / "magsat.json"


def test_every_layout_path_is_a_field_of_its_channel() -> None:
    layout = json.loads(LAYOUT.read_text())
    paths = re.findall(r'"(/foxglove/[a-z]+)\.([a-z_A-Z0-9]+)"', json.dumps(layout))
    assert len(paths) >= 10
    for channel, field in paths:
        assert field in fv.CHANNELS[channel][1]["properties"], (channel, field)
    topics = json.dumps(layout["configById"])
    assert '"/foxglove/tf"' in topics and '"/foxglove/log"' in topics


def test_records_hold_what_they_name() -> None:
    w = fv.wheel(1_500_000_000, 2 * math.pi * 25.0, 5.1, 150.0, 1500.0)
    assert w["timestamp"] == {"sec": 1, "nsec": 500_000_000} and math.isclose(w["wheel_speed_rpm"], 1500.0, rel_tol=1e-15)
    assert (w["dump_band_low_rpm"], w["dump_band_high_rpm"]) == (1350.0, 1650.0)
    c = fv.coils(0, (0.0, -12.5, 0.0))
    assert (c["firing_x"], c["firing_y"], c["firing_z"], c["firing"]) == (0, 1, 0, 1) and c["dipole_y_A_m2"] == -12.5
    logs = fv.event_logs(7, [("fault/boom_jam", "boom_jam for=60", {"fault": "boom_jam", "phase": "start"})])
    assert logs == [fv.log(7, "warning", "boom_jam start: boom_jam for=60", "events")]


def test_export_foxglove_keeps_every_message_and_adds_the_derived_channels(tmp_path: Path, capsys) -> None:
    from mcap.reader import make_reader
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from scipy.spatial.transform import Rotation
    from std_msgs.msg import Float64

    from magsat_ros.bag.writer import BagWriter
    from magsat_ros.cli.main import main

    bag = tmp_path / "bag"
    sent = {}
    with BagWriter(bag) as w:
        o = w.add_topic("/magsat/truth/odom", "nav_msgs/msg/Odometry")
        d = w.add_topic("/magsat/environment/density", "std_msgs/msg/Float64")
        for k in range(20):
            m = Odometry()
            m.header.stamp.sec = k
            m.pose.pose.position.x, m.twist.twist.linear.y = 6.9e6, 7.6e3
            q = Rotation.from_rotvec([0.01 * k, 0.02, -0.03 * k]).as_quat()
            m.pose.pose.orientation.x, m.pose.pose.orientation.y, m.pose.pose.orientation.z, m.pose.pose.orientation.w = q
            sent[k * 10**9] = (serialize_message(m), q)
            w.write(o, k * 10**9, sent[k * 10**9][0])
            w.write(d, k * 10**9, serialize_message(Float64(data=1e-12 * k)))
    out = tmp_path / "fox.mcap"
    assert main(["bag", "export", str(bag), "--foxglove", "-o", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["derived"] == {"/foxglove/tf": 20, "/foxglove/attitude": 20, "/foxglove/environment": 20}
    got: dict[str, list] = {}
    with open(out, "rb") as f:
        for schema, channel, msg in make_reader(f).iter_messages():
            got.setdefault(channel.topic, []).append((msg.log_time, msg.data, schema.name, channel.message_encoding))
    assert [(t, data) for t, data, *_ in got["/magsat/truth/odom"]] == [(t, s[0]) for t, s in sorted(sent.items())]
    for t, data, sname, enc in got["/foxglove/tf"]:
        rec = json.loads(data)
        rot = next(x for x in rec["transforms"] if x["child_frame_id"] == "B")["rotation"]
        assert sname == "foxglove.FrameTransforms" and enc == "json"
        assert [rot[c] for c in "xyzw"] == list(sent[t][1])          # q_BN itself (JSON floats round-trip)
    assert main(["bag", "export", str(bag), "--foxglove", "-o", str(out)]) == 2    # never overwrites
    assert "exists already" in capsys.readouterr().err
