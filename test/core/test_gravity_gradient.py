"""Gravity-gradient torque: principal-axis equilibria, the small-pitch stiffness and the product-of-inertia bias
(seed Eq. 19's gravity-gradient term) from the closed form for a nadir-pointing body in a circular orbit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core.aerodynamics import dcm_BO_312
from magsat_ros.core.gravity_gradient import gg_torque_B, gg_torque_B_batch, inertia_from_params
from magsat_ros.core.params import load_params

P = load_params()
MU = P["earth_mu_km3_s2"] * 1e9
R = (P["earth_radius_km"] + 450.0) * 1e3
W0SQ = MU / R ** 3


def _r_B(psi, phi, theta):
    # position of the spacecraft from the geocentre: -z_O (z_O points to the geocentre), in B
    return dcm_BO_312(psi, phi, theta) @ np.array([0.0, 0.0, -R])


def test_zero_torque_along_principal_axes():
    I = np.diag([20.0, 303.4, 300.0])
    for axis in np.eye(3):
        for s in (1.0, -1.0):
            np.testing.assert_allclose(gg_torque_B(s * R * axis, I, MU), 0.0, atol=1e-18)


@pytest.mark.parametrize("theta_deg", [0.1, 1.0, -2.0])
def test_small_pitch_torque_is_3_w0sq_Iz_minus_Ix_theta(theta_deg):
    I = inertia_from_params(P)
    th = math.radians(theta_deg)
    T = gg_torque_B(_r_B(0.0, 0.0, th), I, MU)
    # exact: 3 w0^2 (Iz - Ix) sin th cos th; linear: 3 w0^2 (Iz - Ix) th (destabilizing when Iz > Ix)
    assert T[1] == pytest.approx(3 * W0SQ * (I[2, 2] - I[0, 0]) * math.sin(th) * math.cos(th), rel=1e-12)
    assert T[1] == pytest.approx(3 * W0SQ * (I[2, 2] - I[0, 0]) * th, rel=2 * th * th + 1e-12)
    assert abs(T[0]) < 1e-15 and abs(T[2]) < 1e-15


def test_product_of_inertia_bias_term_seed_eq19():
    """Seed Eq. 19 (e = 0): T_gg,y = -3 w0^2 [-Ixz + (Ixx - Izz) theta]; Ixz is the tensor element."""
    p = P.replace(inertia_Ixz_kg_m2=1.5)
    I = inertia_from_params(p)
    assert I[0, 2] == I[2, 0] == 1.5
    for th in (0.0, math.radians(0.5)):
        T = gg_torque_B(_r_B(0.0, 0.0, th), I, MU)
        exact = 3 * W0SQ * ((I[2, 2] - I[0, 0]) * math.sin(th) * math.cos(th) + 1.5 * math.cos(2 * th))
        assert T[1] == pytest.approx(exact, rel=1e-12)
        assert T[1] == pytest.approx(-3 * W0SQ * (-1.5 + (I[0, 0] - I[2, 2]) * th), rel=1e-4)


def test_roll_torque_and_batch_form_agree():
    I = inertia_from_params(P.replace(inertia_Ixy_kg_m2=0.7, inertia_Iyz_kg_m2=-0.4))
    rng = np.random.default_rng(3)
    r = rng.normal(size=(20, 3)) * R
    Tb = gg_torque_B_batch(r, I, MU)
    for k in range(20):
        np.testing.assert_allclose(gg_torque_B(r[k], I, MU), Tb[k], rtol=1e-12, atol=1e-20)
        # the torque is perpendicular to r (a central force field's gradient couple)
        assert abs(Tb[k] @ r[k]) < 1e-9 * np.linalg.norm(Tb[k]) * R
    # small roll: T_x = -3 w0^2 (Iy - Iz) phi (Wertz (17-44), nadir-pointing, circular)
    Id = np.diag([20.0, 303.4, 300.0])
    ph = 1e-3
    assert gg_torque_B(_r_B(0.0, ph, 0.0), Id, MU)[0] == pytest.approx(-3 * W0SQ * (303.4 - 300.0) * ph, rel=1e-5)
