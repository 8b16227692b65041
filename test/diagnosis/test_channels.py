"""Residual channels: known attitudes give back their angles; bin averages equal direct means."""
from __future__ import annotations

import numpy as np

from magsat_ros.core.frames import dcm_312, dcm_ON, quat_from_dcm, ra_dec_from_rollyaw_small
from magsat_ros.diagnosis.channels import attitude_channels, bin_average


def test_known_312_attitude_and_pitch_axis_angles():
    r = np.array([[6.7e6, 1.0e5, 2.0e5]])
    v = np.array([[-50.0, -900.0, 7600.0]])
    psi, phi, theta = np.radians([0.3, -0.4, 0.2])
    c_bn = dcm_312(psi, phi, theta) @ dcm_ON(r[0], v[0])
    q = quat_from_dcm(c_bn)[None, :]
    ch = attitude_channels(q, r, v)
    np.testing.assert_allclose([ch["yaw_deg"][0], ch["roll_deg"][0], ch["pitch_deg"][0]], [0.3, -0.4, 0.2],
                               atol=1e-9)
    # RA/Dec of the pitch axis vs NON for small roll/yaw: seed Eqs. 31-32 inverse, second-order accurate
    h = np.cross(r[0], v[0])
    incl = np.arccos(h[2] / np.linalg.norm(h))
    node = np.cross([0, 0, 1.0], h)
    beta = np.arctan2(np.dot(np.cross(node, r[0]), h) / np.linalg.norm(h), np.dot(node, r[0]))
    a, d = ra_dec_from_rollyaw_small(phi, psi, beta, incl)
    assert abs(ch["ra_deg"][0] - np.degrees(a)) < 2e-3 and abs(ch["dec_deg"][0] - np.degrees(d)) < 2e-3


def test_bin_average_equals_direct_means_and_marks_empty_bins():
    t = np.array([0.0, 10.0, 20.0, 65.0, 130.0, 170.0])
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, np.nan])
    m, cnt = bin_average(t, x, np.array([0.0, 60.0, 120.0, 180.0, 240.0]))
    np.testing.assert_allclose(m[:3], [2.0, 4.0, 5.0])
    assert np.isnan(m[3]) and list(cnt) == [3, 1, 1, 0]


def test_pitch_rate_of_a_uniform_rotation_is_exact():
    """A body turning at a constant rate w about a fixed body axis: dcm_BN(t) = R_axis(w t) dcm_B0N; the central
    difference rate is exact (a uniform rotation is a straight line in the rotation vector), body y = w a_y."""
    from scipy.spatial.transform import Rotation

    from magsat_ros.core.frames import dcm_from_quat
    from magsat_ros.diagnosis.channels import attitude_pitch_rate
    axis = np.array([0.3, -0.9, 0.2]) / np.linalg.norm([0.3, -0.9, 0.2])
    w = 1.1e-3
    t = np.arange(0.0, 600.0, 10.0)
    c0 = Rotation.from_rotvec([0.2, -0.1, 0.4]).as_matrix()
    q = []
    for tk in t:
        # rotation of the body by w t about axis: dcm_BN(t) = exp(-[w t axis x]) dcm_B0N
        c = Rotation.from_rotvec(-w * tk * axis).as_matrix() @ c0
        from magsat_ros.core.frames import quat_from_dcm
        q.append(quat_from_dcm(np.ascontiguousarray(c)))
        assert np.allclose(dcm_from_quat(q[-1]), c, atol=1e-12)
    r = attitude_pitch_rate(t, np.array(q))
    assert np.isnan(r[0]) and np.isnan(r[-1])
    np.testing.assert_allclose(r[1:-1], w * axis[1], rtol=1e-9)


def test_pitch_rate_from_simulated_attitude_matches_the_state_rate():
    """On the simulator's recorded attitude (10 s samples) the rate equals its state omega_BN_B y to within 1% of
    the orbit rate (central difference error ~ rate-variation x dt^2 / 6)."""
    from magsat_ros.diagnosis.channels import attitude_pitch_rate
    from magsat_ros.diagnosis.effects import nominal_params
    from magsat_ros.sim import simulate
    res = simulate(nominal_params(), 0.02, seeds=[0], record_every=10)
    r = attitude_pitch_rate(res.t_s, res.q_BN[0])
    w = res.omega_BN_B_rad_s[0][:, 1]
    ok = np.isfinite(r)
    assert ok.sum() == r.size - 2
    assert np.max(np.abs(r[ok] - w[ok])) < 0.01 * abs(np.mean(w))


def test_sensor_minus_definitive_channels_hold_the_injected_biases():
    """Flight with an IR pitch bias of 0.075 deg and a gyro bias of 0.0015 deg/s: the binned IR-pitch-minus-
    definitive and gyro-minus-definitive-rate channels average to the injected biases within 4 standard errors
    (bin means' sd / sqrt(bins)), and the IR roll channel (no roll bias) to zero."""
    from magsat_ros.diagnosis.effects import nominal_params
    from magsat_ros.diagnosis.flight import generate_flight
    from magsat_ros.diagnosis.pipeline import flight_binned
    from magsat_ros.diagnosis.channels import bin_edges
    fd, _ = generate_flight({"ir_pitch_bias_deg": 0.075, "gyro_bias_deg_s": 0.0015}, 0.1, seed=3)
    fb = flight_binned(fd, nominal_params(), bin_edges(0.0, fd.t_end_s, 60.0))
    for name, truth in (("ir_pitch_minus_def_deg", 0.075), ("gyro_minus_def_deg_s", 0.0015),
                        ("ir_roll_minus_def_deg", 0.0)):
        x = fb[name][np.isfinite(fb[name])]
        assert x.size > 100
        se = x.std(ddof=1) / np.sqrt(x.size)
        assert abs(x.mean() - truth) < 4 * se, (name, x.mean(), truth, se)
