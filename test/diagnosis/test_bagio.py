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


def test_flight_logic_settings_come_from_the_fsw_status(tmp_path):
    """A graph bag's /magsat/fsw/status gives the settings in force: power-on values at t = 0 (those no ground
    command set first), a change explained by a recorded ground command adds nothing, an unexplained change is a
    command at the report's time. Truth: the settings written into the status messages."""
    from rosbags.typesys import Stores, get_typestore

    from magsat_ros.bag import BagWriter
    st = get_typestore(Stores.ROS2_JAZZY)
    T = st.types
    KV, DS, DA = (T["diagnostic_msgs/msg/KeyValue"], T["diagnostic_msgs/msg/DiagnosticStatus"],
                  T["diagnostic_msgs/msg/DiagnosticArray"])
    Hd, Tm = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    # (t_s, rollyaw bound deg, dump band rpm)
    reports = [(70, 10.0, 150.0), (80, 10.0, 150.0), (100, 5.0, 150.0), (150, 5.0, 120.0), (160, 5.0, 120.0)]
    with BagWriter(tmp_path / "g", custom_data={"epoch_utc": "1979-11-01T00:00:00"}) as w:
        att = w.add_topic("/magsat/attitude/definitive", "geometry_msgs/msg/QuaternionStamped")
        fsw = w.add_topic("/magsat/fsw/status", "diagnostic_msgs/msg/DiagnosticArray")
        cmd = w.add_topic("/magsat/ground/rollyaw_error_bound", "std_msgs/msg/Float64")
        for k in range(20):
            msg = T["geometry_msgs/msg/QuaternionStamped"](header=Hd(stamp=Tm(sec=10 * k, nanosec=0), frame_id="N"),
                                                          quaternion=q)
            w.write(att, k * 10 * 10**9, st.serialize_cdr(msg, "geometry_msgs/msg/QuaternionStamped"))
        w.write(cmd, 95 * 10**9, st.serialize_cdr(T["std_msgs/msg/Float64"](data=np.radians(5.0)),
                                                  "std_msgs/msg/Float64"))
        for t, bound, band in reports:
            vals = [KV(key="mode", value="mission"), KV(key="coils_enabled", value="true"),
                    KV(key="pitch_bias_deg", value="0.0"), KV(key="dump_band_rpm", value=repr(band)),
                    KV(key="rollyaw_error_bound_deg", value=repr(bound))]
            msg = DA(header=Hd(stamp=Tm(sec=t, nanosec=0), frame_id=""),
                     status=[DS(level=0, name="fsw", message="mission", hardware_id="magsat", values=vals)])
            w.write(fsw, t * 10**9, st.serialize_cdr(msg, "diagnostic_msgs/msg/DiagnosticArray"))
    fd = read_flight(tmp_path / "g")
    assert sorted(fd.commands, key=lambda c: (c[0], c[1])) == [
        (0.0, "coils_enabled", True), (0.0, "dump_band_rpm", 150.0), (0.0, "fsw_mode", "mission"),
        (0.0, "pitch_bias_deg", 0.0), (0.0, "rollyaw_error_bound_deg", 10.0),
        (95.0, "rollyaw_error_bound_deg", 5.0), (150.0, "dump_band_rpm", 120.0)]


def test_sensor_telemetry_round_trips_through_bag_and_csv(flight, tmp_path):
    """The IR scanner and gyro outputs go out on the graph's own topics and come back sample for sample."""
    fd, _ = flight
    assert fd.ir_t_s.size > 100 and fd.gyro_t_s.size > 100
    write_flight_bag(fd, tmp_path / "bag")
    g = read_flight(tmp_path / "bag")
    np.testing.assert_array_equal(g.ir_t_s, fd.ir_t_s)
    np.testing.assert_array_equal(g.ir_roll_pitch_rad, fd.ir_roll_pitch_rad)
    np.testing.assert_array_equal(g.gyro_rate_rad_s, fd.gyro_rate_rad_s)
    from magsat_ros.bag import BagReader
    topics = BagReader(tmp_path / "bag").topics
    assert "/magsat/sensors/ir" in topics and "/magsat/sensors/gyro" in topics
    write_flight_csv(fd, tmp_path / "f.csv")
    c = read_flight(tmp_path / "f.csv")
    np.testing.assert_array_equal(c.ir_roll_pitch_rad, fd.ir_roll_pitch_rad)
    np.testing.assert_array_equal(c.gyro_rate_rad_s, fd.gyro_rate_rad_s)


def test_sensor_outputs_are_the_flight_logic_inputs(flight):
    """The downlinked IR and gyro samples are the simulator's own sensor outputs (noise, biases, quantization),
    i.e. the values the flight logic used: the truth run re-simulated with the same seed gives them back."""
    from magsat_ros.diagnosis.effects import nominal_params
    from magsat_ros.sim import simulate
    fd, man = flight
    p = nominal_params().replace(inertia_Ixz_kg_m2=1.25, trim_boom_length_initial_m=man["commands"][0][2],
                                 dynamics_substeps=4)
    res = simulate(p, 0.05, seeds=[11], record_every=10, commands=man["commands"])
    idx = np.searchsorted(res.t_s, fd.ir_t_s)
    np.testing.assert_array_equal(fd.ir_roll_pitch_rad, res.meas[0, idx, 0:2])
    q = float(nominal_params()["ir_quantization_deg"])
    steps = np.degrees(fd.ir_roll_pitch_rad) / q
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)     # on the scanner's quantization grid
