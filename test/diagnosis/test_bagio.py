"""Flight data round trips through the bag layer and the CSV form; labels never reach the bag."""
from __future__ import annotations

import json

import numpy as np
import pytest

from magsat_ros.diagnosis.bagio import read_flight, write_flight_bag
from magsat_ros.diagnosis.flight import generate_flight, read_manifest, write_manifest
from magsat_ros.diagnosis.flightdata import FlightDataError, write_flight_csv


@pytest.fixture(scope="module")
def flight():
    return generate_flight({"inertia_Ixz_kg_m2": 1.25}, 0.05, seed=11)


def test_bag_round_trip_is_exact(flight, tmp_path):
    fd, man = flight
    write_flight_bag(fd, tmp_path / "bag")
    g = read_flight(tmp_path / "bag")
    np.testing.assert_array_equal(g.t_s, fd.t_s)
    np.testing.assert_array_equal(g.q_BN, fd.q_BN)
    np.testing.assert_allclose(g.wheel_speed_rpm, fd.wheel_speed_rpm, rtol=1e-14)
    np.testing.assert_array_equal(g.boom_length_m, fd.boom_length_m)
    assert g.commands == fd.commands and g.epoch == fd.epoch


def test_labels_go_to_the_manifest_only(flight, tmp_path):
    fd, man = flight
    write_flight_bag(fd, tmp_path / "bag")
    write_manifest(man, tmp_path / "m.json")
    blob = b"".join(p.read_bytes() for p in (tmp_path / "bag").iterdir())
    assert b"inertia_Ixz" not in blob and b"1.25" not in blob
    assert read_manifest(tmp_path / "m.json")["effects"] == {"inertia_Ixz_kg_m2": 1.25}


def test_csv_round_trip_and_bad_csv(flight, tmp_path):
    fd, _ = flight
    write_flight_csv(fd, tmp_path / "f.csv")
    g = read_flight(tmp_path / "f.csv")
    np.testing.assert_array_equal(g.q_BN, fd.q_BN)
    assert g.commands == fd.commands
    (tmp_path / "bad.csv").write_text("t_s,q_x\n0,1\n")
    with pytest.raises(FlightDataError, match="epoch_utc"):
        read_flight(tmp_path / "bad.csv")


def test_definitive_attitude_noise_is_20_arcsec(flight):
    """The definitive attitude differs from the truth by the reference sheet's 20 arcsec (1 sigma per axis)."""
    from magsat_ros.diagnosis.effects import nominal_params
    from magsat_ros.sim import simulate
    fd, man = flight
    p = nominal_params().replace(inertia_Ixz_kg_m2=1.25, trim_boom_length_initial_m=man["commands"][0][2],
                                 dynamics_substeps=4)
    res = simulate(p, 0.05, seeds=[11], record_every=10, commands=man["commands"])
    from scipy.spatial.transform import Rotation
    idx = np.searchsorted(res.t_s, fd.t_s)
    d = (Rotation.from_quat(res.q_BN[0, idx]).inv() * Rotation.from_quat(fd.q_BN)).as_rotvec()
    sd = np.degrees(d.std(axis=0)) * 3600.0
    # n ~ 400 samples: the sample sd is within 15% of 20 arcsec
    np.testing.assert_allclose(sd, 20.0, rtol=0.15)


def test_a_graph_recorded_bag_is_read_through_its_truth_odometry(tmp_path):
    """Without a definitive-attitude topic the reader takes q_BN from the graph's /magsat/truth/odom."""
    from rosbags.typesys import Stores, get_typestore

    from magsat_ros.bag import BagWriter
    st = get_typestore(Stores.ROS2_JAZZY)
    T = st.types
    q = np.array([0.1, 0.2, 0.3, np.sqrt(1 - 0.14)])
    with BagWriter(tmp_path / "g", custom_data={"epoch_utc": "1979-11-01T00:00:00"}) as w:
        odom = w.add_topic("/magsat/truth/odom", "nav_msgs/msg/Odometry")
        tach = w.add_topic("/magsat/sensors/wheel_tach", "sensor_msgs/msg/JointState")
        for k in range(20):
            ns = k * 10 * 10**9
            h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=k * 10, nanosec=0), frame_id="N")
            pose = T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=7e6, y=0.0, z=0.0),
                                                 orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2],
                                                                                               w=q[3])),
                covariance=np.zeros(36))
            tw = T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=7.6e3, z=0.0),
                                                   angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=-1e-3, z=0.0)),
                covariance=np.zeros(36))
            msg = T["nav_msgs/msg/Odometry"](header=h, child_frame_id="B", pose=pose, twist=tw)
            w.write(odom, ns, st.serialize_cdr(msg, "nav_msgs/msg/Odometry"))
            j = T["sensor_msgs/msg/JointState"](header=h, name=["wheel"], position=np.zeros(1),
                                                velocity=np.array([157.0]), effort=np.zeros(0))
            w.write(tach, ns, st.serialize_cdr(j, "sensor_msgs/msg/JointState"))
    fd = read_flight(tmp_path / "g")
    np.testing.assert_allclose(fd.q_BN, np.tile(q, (20, 1)))
    np.testing.assert_allclose(fd.wheel_speed_rpm, 157.0 * 60 / (2 * np.pi))
    assert fd.epoch.day == 1 and fd.t_s[-1] == 190.0
