"""`magsat bag plot`: each figure's lines hold the bag's values (read back from the matplotlib Line2D objects and
compared with ``load_bag``'s arrays, the pitch-axis angles with scipy's rotation of the odometry); commands and
fault starts are the figures' vertical markers; bad input is one line and exit 2 and writes nothing."""
from __future__ import annotations

import json
import math
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from magsat_ros.bag import BagReader, load_bag
from magsat_ros.bag.plot import build_views, draw
from magsat_ros.bag.writer import BagWriter
from magsat_ros.cli.main import main
from magsat_ros.core.params import load_params

N = 60
DT_NS = 1_000_000_000


def _odom(k: int) -> Odometry:
    m = Odometry()
    m.header.frame_id, m.child_frame_id = "N", "B"
    a = 0.001 * k   # the orbit: 6.9e6 m circle, the attitude: a slow tumble about an oblique axis
    m.pose.pose.position.x, m.pose.pose.position.y = 6.9e6 * math.cos(a), 0.0
    m.pose.pose.position.z = 6.9e6 * math.sin(a)
    m.twist.twist.linear.x, m.twist.twist.linear.z = -7.6e3 * math.sin(a), 7.6e3 * math.cos(a)
    q = Rotation.from_rotvec([0.01 * k, -0.02 * k, 0.005 * k]).as_quat()
    o = m.pose.pose.orientation
    o.x, o.y, o.z, o.w = (float(c) for c in q)
    return m


@pytest.fixture(scope="module")
def graph_bag(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("plot") / "graph"
    with BagWriter(path) as w:
        tp = {n: w.add_topic(n, t) for n, t in (
            ("/magsat/truth/odom", "nav_msgs/msg/Odometry"), ("/magsat/truth/euler_BO", "geometry_msgs/msg/Vector3Stamped"),
            ("/magsat/sensors/wheel_tach", "sensor_msgs/msg/JointState"),
            ("/magsat/cmd/coil_dipole", "geometry_msgs/msg/Vector3Stamped"),
            ("/magsat/environment/density", "std_msgs/msg/Float64"),
            ("/magsat/ground/boom_length", "std_msgs/msg/Float64"), ("/magsat/events", "diagnostic_msgs/msg/DiagnosticArray"),
            ("/magsat/fsw/status", "diagnostic_msgs/msg/DiagnosticArray"), ("/rosout", "std_msgs/msg/Float64"))}
        for k in range(N):
            ns = k * DT_NS
            w.write(tp["/magsat/truth/odom"], ns, serialize_message(_odom(k)))
            e = Vector3Stamped()
            e.vector.x, e.vector.y, e.vector.z = 1e-3 * k, -2e-3 * k, 0.5e-3 * k * k
            w.write(tp["/magsat/truth/euler_BO"], ns, serialize_message(e))
            j = JointState(name=["wheel"], position=[0.0], velocity=[157.0 + 0.01 * k], effort=[0.0])
            w.write(tp["/magsat/sensors/wheel_tach"], ns, serialize_message(j))
            c = Vector3Stamped()
            c.vector.x = 10.0 if k % 7 == 0 else 0.0
            w.write(tp["/magsat/cmd/coil_dipole"], ns, serialize_message(c))
            w.write(tp["/magsat/environment/density"], ns, serialize_message(Float64(data=1e-12 * (1 + 0.1 * k))))
            w.write(tp["/rosout"], ns, serialize_message(Float64(data=float(k))))
            if k % 10 == 0:
                st = DiagnosticStatus(name="fsw", values=[KeyValue(key="dump_band_rpm", value=repr(150.0 + k))])
                w.write(tp["/magsat/fsw/status"], ns, serialize_message(DiagnosticArray(status=[st])))
        w.write(tp["/magsat/ground/boom_length"], 20 * DT_NS, serialize_message(Float64(data=5.1)))
        ev = DiagnosticStatus(name="fault/boom_jam", values=[KeyValue(key="fault", value="boom_jam"),
                                                             KeyValue(key="phase", value="start"),
                                                             KeyValue(key="t_s", value="30.0")])
        w.write(tp["/magsat/events"], 30 * DT_NS, serialize_message(DiagnosticArray(status=[ev])))
    return path


@pytest.fixture(scope="module")
def flight_bag(tmp_path_factory) -> Path:
    from magsat_ros.diagnosis.bagio import write_flight_bag
    from magsat_ros.diagnosis.flightdata import FlightData

    t = np.arange(40.0)
    q = Rotation.from_rotvec(np.outer(t, [0.0, 1e-3, 0.0])).as_quat()
    fd = FlightData(epoch=datetime(1979, 11, 15), t_s=t, q_BN=q, tach_t_s=t, wheel_speed_rpm=1500.0 + t,
                    coil_t_s=t, coil_on=np.outer(t % 2, [1.0, 0.0, 0.0]), boom_t_s=t[::10],
                    boom_length_m=4.7 + 0.1 * t[::10], commands=[(12.0, "pitch_bias_deg", 0.5)],
                    ir_t_s=t, ir_roll_pitch_rad=np.stack([1e-3 * t, -1e-3 * t], axis=1))
    path = tmp_path_factory.mktemp("plot") / "flight"
    write_flight_bag(fd, path)
    return path


def _lines(fig) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {ln.get_label(): (np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float))
            for ax in fig.axes for ln in ax.get_lines() if not ln.get_gid()}


def _figures(bag: Path, **kw):
    figs, marks = build_views(BagReader(bag), **kw)
    return {name: _lines(draw(title, panels, marks)) for name, title, panels in figs}, marks, figs


def test_graph_figures_hold_the_bag_values(graph_bag: Path) -> None:
    data = load_bag(graph_bag)
    figs, marks, _ = _figures(graph_bag)
    assert set(figs) == {"attitude", "pitch_axis", "wheel", "coils", "environment"}
    e, deg = data["/magsat/truth/euler_BO"], 180 / math.pi
    for label, key in (("roll", "vector.x"), ("pitch", "vector.y"), ("yaw", "vector.z")):
        x, y = figs["attitude"][label]
        np.testing.assert_array_equal(x, e["log_time_ns"] / 1e9)
        np.testing.assert_allclose(y, e[key] * deg, rtol=1e-15)
    x, y = figs["wheel"]["wheel speed"]
    np.testing.assert_allclose(y, data["/magsat/sensors/wheel_tach"]["velocity"][:, 0] * 60 / (2 * math.pi), rtol=1e-15)
    nominal = load_params()["wheel_speed_nominal_rpm"]
    np.testing.assert_allclose(figs["wheel"]["dump band high"][1], nominal + 150.0 + np.arange(0, N, 10))
    np.testing.assert_allclose(figs["wheel"]["dump band low"][1], nominal - 150.0 - np.arange(0, N, 10))
    np.testing.assert_array_equal(figs["coils"]["x"][1], data["/magsat/cmd/coil_dipole"]["vector.x"])
    np.testing.assert_array_equal(figs["environment"]["density"][1], data["/magsat/environment/density"]["data"])
    # the pitch axis +y_B (scipy: column 1 of the orientation matrix) against NON = -(r x v), in RA and Dec
    o = data["/magsat/truth/odom"]
    q = np.stack([o[f"pose.pose.orientation.{c}"] for c in "xyzw"], axis=1)
    r = np.stack([o[f"pose.pose.position.{c}"] for c in "xyz"], axis=1)
    v = np.stack([o[f"twist.twist.linear.{c}"] for c in "xyz"], axis=1)
    yb = Rotation.from_quat(q).as_matrix()[:, :, 1]
    non = -np.cross(r, v)
    ra = np.degrees(np.angle(np.exp(1j * (np.arctan2(yb[:, 1], yb[:, 0]) - np.arctan2(non[:, 1], non[:, 0])))))
    dec = np.degrees(np.arcsin(yb[:, 2]) - np.arcsin(non[:, 2] / np.linalg.norm(non, axis=1)))
    np.testing.assert_allclose(figs["pitch_axis"]["right ascension"][1], ra, atol=1e-9)
    np.testing.assert_allclose(figs["pitch_axis"]["declination"][1], dec, atol=1e-9)
    alt = figs["environment"]["altitude"][1]
    np.testing.assert_allclose(alt, 6900.0 - 6378.137, atol=1e-6)
    assert [(m.t_s, m.label, m.kind) for m in marks] == [(20.0, "boom 5.1", "command"),
                                                         (30.0, "boom_jam start", "fault")]


def test_flight_figures_and_markers(flight_bag: Path) -> None:
    data = load_bag(flight_bag)
    figs, marks, _ = _figures(flight_bag)
    assert set(figs) == {"definitive_attitude", "sensors", "wheel", "coils", "boom"}
    np.testing.assert_array_equal(figs["definitive_attitude"]["y"][1], data["/magsat/attitude/definitive"]["quaternion.y"])
    np.testing.assert_allclose(figs["wheel"]["wheel speed"][1], 1500.0 + np.arange(40.0), rtol=1e-12)
    x, y = figs["boom"]["boom"]
    np.testing.assert_array_equal(x, [0.0, 10.0, 20.0, 30.0])
    np.testing.assert_array_equal(y, data["/magsat/trim_boom"]["position"][:, 0])
    np.testing.assert_allclose(figs["sensors"]["pitch"][1], np.degrees(-1e-3 * np.arange(40.0)), rtol=1e-12)
    assert [(m.t_s, m.label) for m in marks] == [(12.0, "pitch_bias_deg 0.5")]


def test_cli_writes_one_png_per_view_and_lists_the_series(graph_bag: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "figs"
    rc = main(["bag", "plot", str(graph_bag), "--out", str(out), "--topics", "/magsat/sensors/wheel_tach",
               "/rosout", "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert rc == 0 and [f["name"] for f in rep["figures"]] == ["wheel", "topic_rosout"]
    for f in rep["figures"]:
        assert Path(f["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {s["label"]: s["points"] for s in rep["figures"][0]["series"]} == {"wheel speed": N, "dump band high": 6,
                                                                             "dump band low": 6}
    assert sorted(p.name for p in out.iterdir()) == ["topic_rosout.png", "wheel.png"]


@pytest.mark.parametrize("args, needle", [
    (["--topics", "/nope"], "'/nope' is not in"),
    (["--views", "attitude"], "view 'attitude' needs one of /magsat/truth/euler_BO"),
    (["--views", "spin"], "view 'spin' is unknown"),
    ([], "has none of the topics the standard views need"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path: Path, capsys, args, needle) -> None:
    bag = tmp_path / "bare"
    with BagWriter(bag) as w:
        a = w.add_topic("/a", "std_msgs/msg/Float64")
        w.write(a, 0, serialize_message(Float64(data=1.0)))
    rc = main(["bag", "plot", str(bag), "--out", str(tmp_path / "o"), *args])
    out, err = capsys.readouterr()
    assert rc == 2 and needle in err and err.count("\n") == 1 and "Traceback" not in err and not out
    assert not (tmp_path / "o").exists()
