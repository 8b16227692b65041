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
