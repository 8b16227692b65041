"""Message <-> core conversions: the truth crosses the wire exactly; SI on the wire, operator units back."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from magsat_ros.core.dynamics import IH, IW, RPM_PER_RAD_S
from magsat_ros.core.params import load_params
from magsat_ros.core.sensors import measure_row
from magsat_ros.ros.runtime import conversions as cv
from magsat_ros.sim.plant import Plant


def test_stamp_round_trips_every_step_index_for_fractional_periods():
    for dt in (1.0, 0.5, 0.1, 0.25):
        for k in (0, 1, 7, 86399, 10 ** 7 + 3):
            assert cv.step_of(cv.stamp(k, dt), dt) == k


def test_truth_through_messages_gives_the_plant_state_and_the_same_sensor_outputs():
    p = load_params()
    plant = Plant(p, seed=3)
    for _ in range(5):
        plant.step(np.array([1e-4, 0.0, 0.0, 0.0, 4.7]))
    x = plant.x
    row = plant._rows()[0]
    odom, joints = Odometry(), JointState()
    jw = p["wheel_inertia_kg_m2"]
    cv.fill_truth(odom, joints, x, row[0:3], row[3:6], x[IH] / jw + x[IW + 1], 1e-4, plant.k, 1.0)
    x2, r2, v2 = cv.state_from_truth(odom, joints, jw)
    np.testing.assert_array_equal(np.delete(x2, IH), np.delete(x, IH))      # exact
    assert abs(x2[IH] - x[IH]) <= 4 * np.spacing(x[IH])                   # rebuilt momentum: an ulp or so
    np.testing.assert_array_equal(r2, row[0:3])
    np.testing.assert_array_equal(v2, row[3:6])
    # the sensors computed from the rebuilt state equal the plant's own measurement
    noise = np.ascontiguousarray(plant.noise.chunk(0)[plant.k])
    env = np.zeros_like(row)
    env[0:6] = np.concatenate([r2, v2])
    hold = plant.hold.copy()
    measure_row(x2, env, noise, plant.sp, plant.k, hold)
    np.testing.assert_array_equal(hold, plant.measure())


def test_sensor_and_actuator_messages_carry_the_core_vectors():
    meas = np.array([0.01, -0.02, -1.1e-3, 1501.0])
    ir, tach, gyro = Vector3Stamped(), JointState(), Imu()
    cv.fill_ir(ir, meas, 5, 1.0)
    cv.fill_tach(tach, meas, 5, 1.0)
    cv.fill_gyro(gyro, meas, 5, 1.0, 3e-5)
    back = cv.meas_from_msgs(ir, tach, gyro)
    np.testing.assert_array_equal(back[:3], meas[:3])
    assert abs(back[3] - meas[3]) <= 2 * np.spacing(meas[3])             # rpm -> rad/s -> rpm: an ulp
    assert tach.velocity[0] == meas[3] / RPM_PER_RAD_S                     # SI on the wire
    assert math.isnan(gyro.angular_velocity.x) and gyro.orientation_covariance[0] == -1.0
    act = np.array([-2e-3, 1.0, -20.0, 3.0, 6.5])
    j, c = JointState(), Vector3Stamped()
    cv.fill_actuators(j, c, act, 9, 1.0)
    np.testing.assert_array_equal(cv.act_from_msgs(j, c), act)


def test_ground_values_go_in_si_and_come_back_in_operator_units_exactly():
    for name, value in [("pitch_bias_deg", 20.0), ("pitch_bias_deg", -3.3), ("rollyaw_error_bound_deg", 30.0),
                        ("dump_band_rpm", 10.0), ("dump_band_rpm", 1000.0), ("boom_length_m", 12.0),
                        ("coils_enabled", False), ("fsw_mode", "standby")]:
        msg = cv.ground_to_msg(name, value)
        assert cv.ground_from_msg(name, msg) == value
    assert cv.ground_to_msg("pitch_bias_deg", 180.0).data == math.pi
    assert math.isnan(cv.ground_from_msg("boom_length_m", cv.ground_to_msg("boom_length_m", math.nan)))
