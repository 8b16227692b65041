"""Basilisk (AVS Lab, CU Boulder) as an outside authority for the gravity-gradient torque and the Kepler orbit.

Skipped unless Basilisk is installed (requirements-bsk.txt). Basilisk integrates a rigid spacecraft in a
point-mass field with its GravityGradientEffector; our kernels must reproduce its torque at each logged state
(full inertia tensor with products) and its two-body position/velocity."""
from __future__ import annotations

import math

import numpy as np
import pytest

bsk = pytest.importorskip("Basilisk")
pytest.importorskip("colorama")
from Basilisk.utilities import RigidBodyKinematics, orbitalMotion  # noqa: E402

from magsat_ros.core import orbit as orb  # noqa: E402
from magsat_ros.core.gravity_gradient import gg_torque_B, inertia_from_params  # noqa: E402
from magsat_ros.core.params import load_params  # noqa: E402
from magsat_ros.sim import basilisk  # noqa: E402

P = load_params().replace(inertia_Ixy_kg_m2=0.5, inertia_Ixz_kg_m2=1.5, inertia_Iyz_kg_m2=-0.4)
MU = P["earth_mu_km3_s2"] * 1e9
EL = orb.elements_from_params(P)


def _bsk_elements(f_rad: float):
    oe = orbitalMotion.ClassicElements()
    oe.a, oe.e, oe.i, oe.Omega, oe.omega, oe.f = EL.a_m, EL.e, EL.i_rad, EL.raan_rad, EL.argp_rad, f_rad
    return oe


def _run_basilisk(I_B: np.ndarray, rN, vN, seconds: float, step_s: float = 1.0):
    scene = basilisk.gravity_gradient_scene(MU, P["earth_radius_km"] * 1e3, P["mass_kg"], I_B, rN, vN,
                                            (0.1, 0.2, -0.3), (0.001, -0.002, 0.0005), step_s)
    rec_gg = scene.gravity_gradient.gravityGradientOutMsg.recorder()
    rec_sc = scene.spacecraft.scStateOutMsg.recorder()
    scene.sim.AddModelToTask("task", rec_gg)
    scene.sim.AddModelToTask("task", rec_sc)
    scene.run(seconds)
    return (np.array(rec_gg.gravityGradientTorque_B), np.array(rec_sc.r_BN_N), np.array(rec_sc.v_BN_N),
            np.array(rec_sc.sigma_BN), np.array(rec_sc.times()) * 1e-9)


def test_elem2rv_matches_our_kepler_positions():
    for f in (0.0, 0.7, 2.5, 4.0):
        rN, vN = orbitalMotion.elem2rv(MU, _bsk_elements(f))
        E = 2 * math.atan(math.sqrt((1 - EL.e) / (1 + EL.e)) * math.tan(f / 2))
        M = E - EL.e * math.sin(E)
        n = math.sqrt(MU / EL.a_m ** 3)
        r, v, _f = orb.elements_to_rv(EL.a_m, EL.e, EL.i_rad, EL.raan_rad, EL.argp_rad, M, MU, n, 0.0, 0.0)
        np.testing.assert_allclose(r, rN, rtol=0, atol=1e-6)
        np.testing.assert_allclose(v, vN, rtol=0, atol=1e-9)


def test_gravity_gradient_torque_and_orbit_against_basilisk():
    I_B = inertia_from_params(P)
    rN, vN = orbitalMotion.elem2rv(MU, _bsk_elements(0.3))
    T_bsk, r_bsk, v_bsk, sigma, t = _run_basilisk(I_B, rN, vN, 600.0)
    for k in range(0, len(t), 50):
        dcm_BN = RigidBodyKinematics.MRP2C(sigma[k])
        T_ours = gg_torque_B(np.ascontiguousarray(dcm_BN @ r_bsk[k]), I_B, MU)
        np.testing.assert_allclose(T_ours, T_bsk[k], rtol=1e-9, atol=1e-9 * np.abs(T_bsk[k]).max())
    # Basilisk's RK4 two-body orbit (1-s steps) against our Kepler solution over 10 minutes
    E0 = 2 * math.atan(math.sqrt((1 - EL.e) / (1 + EL.e)) * math.tan(0.15))
    M0 = E0 - EL.e * math.sin(E0)
    n = math.sqrt(MU / EL.a_m ** 3)
    for k in (0, len(t) // 2, len(t) - 1):
        r, v, _f = orb.elements_to_rv(EL.a_m, EL.e, EL.i_rad, EL.raan_rad, EL.argp_rad, M0 + n * t[k], MU, n,
                                      0.0, 0.0)
        np.testing.assert_allclose(r, r_bsk[k], atol=1e-3)      # RK4 at 1 s: mm-level after 600 s
        np.testing.assert_allclose(v, v_bsk[k], atol=1e-6)
