"""Frames: quaternion/DCM algebra against scipy, the 3-1-2 sequence, dcm_ON geometry, Eqs. 31-32."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from magsat_ros.core import frames as fr

RNG = np.random.default_rng(7)
MACHINE = 1e-12   # round-off tolerance for exact identities on O(1) numbers


def _rand_q() -> np.ndarray:
    q = RNG.standard_normal(4)
    return q / np.linalg.norm(q)


def test_dcm_from_quat_is_scipy_transpose() -> None:
    """Our passive dcm_BN equals scipy's active orientation matrix transposed (same four numbers)."""
    for _ in range(20):
        q = _rand_q()
        np.testing.assert_allclose(fr.dcm_from_quat(q), Rotation.from_quat(q).as_matrix().T, atol=MACHINE)


def test_quat_roundtrip_and_composition() -> None:
    for _ in range(20):
        qa, qb = _rand_q(), _rand_q()
        c = fr.dcm_from_quat(qa)
        q2 = fr.quat_from_dcm(c)
        np.testing.assert_allclose(fr.dcm_from_quat(q2), c, atol=MACHINE)
        assert q2[3] >= 0.0
        np.testing.assert_allclose(fr.dcm_from_quat(fr.quat_mul(qa, qb)),
                                   fr.dcm_from_quat(qa) @ fr.dcm_from_quat(qb), atol=MACHINE)


def test_quat_kinematics_matches_dcm_derivative() -> None:
    """dC/dt = -[w x] C for C = dcm_BN; q' = 1/2 q (x) [w, 0]; check by central difference."""
    q = _rand_q()
    w = np.array([0.01, -0.02, 0.03])
    qd = 0.5 * fr.quat_hamilton(q, np.array([w[0], w[1], w[2], 0.0]))
    eps = 1e-6
    cdot = (fr.dcm_from_quat(q + eps * qd) - fr.dcm_from_quat(q - eps * qd)) / (2 * eps)
    wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    np.testing.assert_allclose(cdot, -wx @ fr.dcm_from_quat(q), atol=1e-9)


def test_dcm_312_is_product_and_inverts() -> None:
    for _ in range(20):
        psi, phi, th = RNG.uniform(-3, 3), RNG.uniform(-1.5, 1.5), RNG.uniform(-3, 3)
        c = fr.dcm_312(psi, phi, th)
        np.testing.assert_allclose(c, fr.rot_y(th) @ fr.rot_x(phi) @ fr.rot_z(psi), atol=MACHINE)
        # scipy intrinsic 'ZXY' (active) for the same sequence
        np.testing.assert_allclose(c, Rotation.from_euler("ZXY", [psi, phi, th]).as_matrix().T, atol=MACHINE)
        np.testing.assert_allclose(fr.euler312_from_dcm(c), (psi, phi, th), atol=1e-10)


def test_dcm_ON_axes() -> None:
    r = np.array([7.0e6, 1.0e5, -2.0e5])
    v = np.array([100.0, 1000.0, 7500.0])
    c = fr.dcm_ON(r, v)
    np.testing.assert_allclose(c @ c.T, np.eye(3), atol=MACHINE)
    assert np.linalg.det(c) == pytest.approx(1.0)
    np.testing.assert_allclose(c @ (-r / np.linalg.norm(r)), [0, 0, 1], atol=MACHINE)   # z_O to geocentre
    h = np.cross(r, v)
    np.testing.assert_allclose(c @ (-h / np.linalg.norm(h)), [0, 1, 0], atol=MACHINE)   # y_O = NON
    assert (c @ v)[0] > 0.99 * np.linalg.norm(v)                                         # x_O near velocity


def _orbit_rv(raan: float, incl: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
    r = 7.0e6 * np.array([math.cos(raan) * math.cos(beta) - math.sin(raan) * math.sin(beta) * math.cos(incl),
                          math.sin(raan) * math.cos(beta) + math.cos(raan) * math.sin(beta) * math.cos(incl),
                          math.sin(beta) * math.sin(incl)])
    v = 7.5e3 * np.array([-math.cos(raan) * math.sin(beta) - math.sin(raan) * math.cos(beta) * math.cos(incl),
                          -math.sin(raan) * math.sin(beta) + math.cos(raan) * math.cos(beta) * math.cos(incl),
                          math.cos(beta) * math.sin(incl)])
    return r, v


def test_aligned_body_has_zero_ra_dec_error() -> None:
    r, v = _orbit_rv(0.3, math.radians(97.0), 1.1)
    a, d = fr.pitch_axis_ra_dec_rel_non(fr.dcm_ON(r, v), r, v)
    assert abs(a) < MACHINE and abs(d) < MACHINE


@pytest.mark.parametrize("beta", [0.0, 0.4, 1.3, 2.5, -2.0, math.pi / 2])
def test_eqs_31_32_agree_with_exact_geometry_to_second_order(beta: float) -> None:
    """Exact alpha, delta from a small roll/yaw vs the seed's small-angle inverse: error O(eps^2).

    Halving the angles must cut the error by ~4 (second order), and the error must be below eps^2.
    """
    incl, raan = math.radians(97.0), 1.7
    r, v = _orbit_rv(raan, incl, beta)
    errs = []
    for eps in (1e-2, 5e-3):
        phi, psi = 0.7 * eps, -0.5 * eps
        c_bn = fr.dcm_312(psi, phi, 0.3) @ fr.dcm_ON(r, v)
        a, d = fr.pitch_axis_ra_dec_rel_non(c_bn, r, v)
        # seed Eqs. 31-32 from the exact alpha, delta reproduce phi, psi
        phi_s, psi_s = fr.rollyaw_from_ra_dec_small(a, d, beta, incl)
        errs.append(max(abs(phi_s - phi), abs(psi_s - psi)))
        assert errs[-1] < 2.0 * eps ** 2
        a_s, d_s = fr.ra_dec_from_rollyaw_small(phi, psi, beta, incl)
        assert abs(a_s - a) < 3.0 * eps ** 2 and abs(d_s - d) < 3.0 * eps ** 2
    assert errs[1] < errs[0] / 3.0 or errs[0] < 1e-12
