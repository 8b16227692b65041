"""Aerodynamics: free-molecular closed forms, panel-model symmetry, wind angles vs seed Eqs. 13-14, the fit."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from magsat_ros.core import aerodynamics as ae
from magsat_ros.core import atmosphere as atm
from magsat_ros.core import orbit as orb
from magsat_ros.core.params import load_params

P = load_params()
SN, ST = P["aero_sigma_n"], P["aero_sigma_t"]
RHO, V = 1.0e-11, 7700.0


@pytest.mark.parametrize("alpha_deg", [0.0, 20.0, 60.0, 89.0])
def test_flat_plate_closed_form(alpha_deg):
    """Plate at incidence alpha (angle between the flow and the inward normal): normal pressure
    rho V^2 (2 - s_n) cos^2 a, shear rho V^2 s_t cos a sin a (Schaaf & Chambre's specular/diffuse split)."""
    a = math.radians(alpha_deg)
    n = np.array([1.0, 0.0, 0.0])
    e_v = np.array([-math.cos(a), -math.sin(a), 0.0])      # hits the +x face
    F = ae.plate_force(e_v, n, 2.0, False, RHO * V * V, SN, ST)
    q = RHO * V * V * 2.0
    assert F[0] == pytest.approx(-q * (2 - SN) * math.cos(a) ** 2, rel=1e-12, abs=1e-30)
    assert F[1] == pytest.approx(-q * ST * math.cos(a) * math.sin(a), rel=1e-12, abs=1e-30)
    # the back of a one-sided plate is not hit; a two-sided plate is hit on its other face
    assert np.all(ae.plate_force(-e_v, n, 2.0, False, RHO * V * V, SN, ST) == 0.0)
    np.testing.assert_allclose(ae.plate_force(-e_v, n, 2.0, True, RHO * V * V, SN, ST), -F, rtol=1e-12)


def test_flat_plate_normal_drag_coefficient():
    # Cd = F / (1/2 rho V^2 A) = 2 (2 - s_n) = 2.2 at normal incidence for s_n = 0.9
    F = ae.plate_force(np.array([-1.0, 0, 0]), np.array([1.0, 0, 0]), 1.0, False, RHO * V * V, SN, ST)
    assert -F[0] / (0.5 * RHO * V * V) == pytest.approx(2 * (2 - SN), rel=1e-12)


@pytest.mark.parametrize("gamma_deg", [90.0, 45.0, 10.0])
def test_cylinder_closed_form_against_faceted_eq3(gamma_deg):
    """The cylinder's closed form equals Eq. 3 summed over many flat facets around the circumference."""
    g = math.radians(gamma_deg)
    axis = np.array([0.0, -1.0, 0.0])
    e_v = np.array([-math.sin(g), -math.cos(g), 0.0])   # angle gamma between the flow and the axis
    D, Lc = 0.013, 5.0
    Fc = ae.cylinder_force(e_v, axis, Lc, D, RHO * V * V, SN, ST)
    nf = 4000
    beta = (np.arange(nf) + 0.5) * 2 * np.pi / nf
    normals = np.stack([np.cos(beta), np.zeros(nf), np.sin(beta)], axis=1)
    facet_area = Lc * (math.pi * D / nf)
    Ff = sum(ae.plate_force(e_v, normals[k], facet_area, False, RHO * V * V, SN, ST) for k in range(nf))
    np.testing.assert_allclose(Fc, Ff, rtol=1e-5, atol=1e-9 * np.abs(Ff).max())


def test_panel_model_roll_and_pitch_torque_vanish_at_zero_attitude():
    geom = ae.panel_geometry_from_params(P)
    for L in (0.0, 4.7, 12.0):
        T = ae.panel_torque_B(np.array([V, 0.0, 0.0]), RHO, L, *geom)
        scale = 0.5 * RHO * V * V
        assert abs(T[0]) < 1e-12 * scale and abs(T[1]) < 1e-12 * scale
    # a symmetric roll gives a zero roll torque by mirror symmetry in y-z (panels and box)
    geom0 = ae.panel_geometry_from_params(P.replace(aero_trim_boom_root_m=[0.0, 0.0, 0.0]))
    for phi in (0.05, -0.05):
        vB = ae.dcm_BO_312(0.0, phi, 0.0) @ np.array([V, 0.0, 0.0])
        assert abs(ae.panel_torque_B(vB, RHO, 0.0, *geom0)[0]) < 1e-12 * 0.5 * RHO * V * V


def test_trim_boom_yaw_torque_closed_form():
    """Boom along -y from y0, flow along -x: F = rho V^2 D L (s_t + 2/3 (2 - s_n - s_t)) at y0 - L/2."""
    geom = ae.panel_geometry_from_params(P)
    y0 = P["aero_trim_boom_root_m"][1]
    D = P["trim_boom_diameter_m"]
    vB = np.array([V, 0.0, 0.0])
    T0 = ae.panel_torque_B(vB, RHO, 0.0, *geom)
    for L in (2.0, 4.7, 9.0):
        T = ae.panel_torque_B(vB, RHO, L, *geom) - T0
        F = RHO * V * V * D * L * (ST + 2 / 3 * (2 - SN - ST))
        assert T[2] == pytest.approx((y0 - L / 2) * F, rel=1e-12)


def test_com_offset_torque_equals_shifted_panel_model():
    """Moving the centre of mass by d changes the torque by -d x F: compare with the panel model evaluated
    about the shifted point (geometry translated by -d)."""
    d = np.array([0.05, -0.1, 0.08])
    p2 = P.replace(aero_body_centre_m=list(-d), aero_trim_boom_root_m=list(np.array(P["aero_trim_boom_root_m"]) - d),
                   aero_panel_centre_x_m=P["aero_panel_centre_x_m"] - d[0])
    g1 = ae.panel_geometry_from_params(P)
    g2 = ae.panel_geometry_from_params(p2)
    vB = np.array([V, 0.0, 0.0])
    F1, T1 = ae.panel_force_torque_B(vB, RHO, 4.7, *g1)
    _F2, T2 = ae.panel_force_torque_B(vB, RHO, 4.7, *g2)
    P_d = 0.5 * RHO * V * V
    cd_area = np.linalg.norm(F1) / P_d      # at zero attitude the net force is along the flow
    np.testing.assert_allclose(T2, T1 + ae.com_offset_torque_B(P_d, vB, cd_area, d), rtol=1e-9,
                               atol=1e-12 * np.abs(T1).max())


def test_coefficient_model_matches_seed_eqs_8_10():
    N0, NL, NJ, NLl, off, _cda, _d = ae.aero_coefficients_from_params(P)
    P_d = 0.5 * RHO * V * V
    # at the printed coefficients the yaw bias is cancelled at L = sqrt(0.7593 / 0.0156) = 6.977 m
    L0 = math.sqrt(0.7593 / 0.0156)
    T = ae.coefficient_torque_B(P_d, 0.0, 0.0, 0.0, 0.0, 0.0, L0, N0, NL, NJ, NLl, off)
    assert abs(T[2]) < 1e-9 * P_d
    # a pitch of 1 deg (or theta* of 1 deg) gives the pitch stiffness N_J22 P_d theta
    a = math.radians(1.0)
    for args in ((0.0, a, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, a, 0.0)):
        dT = ae.coefficient_torque_B(P_d, *args, L0, N0, NL, NJ, NLl, off) - T
        np.testing.assert_allclose(dT, P_d * np.array([-0.1249, -0.9354, 0.0094]) * a, rtol=1e-12)
    # effect terms: linear boom term and root offset, L_eff = max(L + offset, 0)
    T2 = ae.coefficient_torque_B(P_d, 0, 0, 0, 0, 0, 4.0, N0, NL, NJ, np.array([0, 0, 0.01]), -1.0)
    assert T2[2] == pytest.approx(P_d * (0.7593 + 0.01 * 3.0 - 0.0156 * 9.0), rel=1e-12)
    T3 = ae.coefficient_torque_B(P_d, 0, 0, 0, 0, 0, 1.0, N0, NL, NJ, NLl, -2.0)
    assert T3[2] == pytest.approx(P_d * 0.7593, rel=1e-12)


def _wind_angle_errors(scale: float):
    el = orb.elements_from_params(P)
    el = replace(el, e=el.e * scale, j2=0.0)
    n = math.sqrt(el.mu_m3_s2 / el.a_m ** 3)
    t = np.linspace(0, 2 * math.pi / n, 721)
    r, v = orb.propagate(el, t, j2=False)
    lam = 1.3 * scale
    vrel = atm.relative_wind_N(v, r, np.full(t.size, lam), P["earth_rate_rad_s"])
    z = -r / np.linalg.norm(r, axis=1)[:, None]
    h = np.cross(r, v)
    y = -h / np.linalg.norm(h, axis=1)[:, None]
    x = np.cross(y, z)
    vO = np.stack([np.sum(x * vrel, 1), np.sum(y * vrel, 1), np.sum(z * vrel, 1)], 1)
    ang = ae.wind_angles_O_batch(vO)
    f = orb.true_anomaly_exact(el.M0_rad + n * t, el.e)
    th, ps = ae.wind_angles_eq13_14(f, el.e, el.i_rad, el.argp_rad, lam * P["earth_rate_rad_s"] / n)
    return np.abs(ang[:, 1] - th).max(), np.abs(ang[:, 2] - ps).max(), np.abs(ps).max(), ang


def test_eqs_13_14_are_small_e_small_ratio_approximations_of_exact_wind_angles():
    e_th1, e_ps1, amp1, ang = _wind_angle_errors(1.0)
    e_th2, e_ps2, _amp2, _ = _wind_angle_errors(0.5)
    # at Magsat's e = 0.015 and omega_a/omega_0 = 0.085 the seed's forms are within 1.5% of psi*'s amplitude
    assert e_ps1 < 0.015 * amp1 and e_th1 < 0.03 * 0.015
    # halving e and the rate ratio together shrinks both errors ~4x: the neglected terms are second order
    assert e_th1 / e_th2 > 3.5 and e_ps1 / e_ps2 > 3.5


def test_psi_star_positive_at_ascending_node():
    el = replace(orb.elements_from_params(P), j2=0.0)
    # time of the ascending node: argument of latitude u = argp + f = 0 -> f = -argp
    f = -el.argp_rad
    E = 2 * math.atan(math.sqrt((1 - el.e) / (1 + el.e)) * math.tan(f / 2))
    M = E - el.e * math.sin(E)
    n = math.sqrt(el.mu_m3_s2 / el.a_m ** 3)
    t = np.array([(M - el.M0_rad) / n])
    r, v = orb.propagate(el, t, j2=False)
    assert abs(r[0, 2]) < 1.0 and v[0, 2] > 0        # at the equator going north
    vrel = atm.relative_wind_N(v, r, np.array([1.3]), P["earth_rate_rad_s"])[0]
    z = -r[0] / np.linalg.norm(r[0])
    y = -np.cross(r[0], v[0]) / np.linalg.norm(np.cross(r[0], v[0]))
    x = np.cross(y, z)
    _phi, _th, psi = ae.wind_angles_O(np.array([x @ vrel, y @ vrel, z @ vrel]))
    assert psi > 0


def test_fit_recovers_trim_boom_closed_form_at_small_angles():
    """With a tiny attitude grid the fitted boom terms are the boom's closed form: N_L,z = -D c and
    N~_L,z = 2 y0 D c, c = s_t + 2/3 (2 - s_n - s_t) (torque -(|y0| + L/2) rho V^2 D L c over P_d)."""
    p = P.replace(aero_fit_max_angle_deg=0.1)
    f = ae.fit_coefficients(p, linear_boom_term=True, n_angles=3)
    D, y0 = P["trim_boom_diameter_m"], P["aero_trim_boom_root_m"][1]
    c = ST + 2 / 3 * (2 - SN - ST)
    assert f["NL_m"][2] == pytest.approx(-D * c, rel=1e-4)
    assert f["NL_linear_m2"][2] == pytest.approx(2 * y0 * D * c, rel=1e-4)


def test_panel_fit_report_has_seed_and_fit_side_by_side():
    rep = ae.panel_fit_report(P)
    assert rep["seed"]["N0_m3"] == [0.0, 2.6490e-3, 0.7593]
    assert rep["seed"]["zero_yaw_boom_length_m"] == pytest.approx(6.9766, abs=1e-3)
    nj = np.array(rep["panel_fit"]["NJ_m3_rad"])
    # the fitted pitch and yaw stiffness are restoring (negative), like the seed's N_J22, N_J33
    assert nj[1, 1] < 0 and nj[2, 2] < 0
    assert rep["conditions"]["self_shadowing"] is False
