"""The seed's analytic results (magsat_ros/paper/equations.py) against independent truths: numpy eigenvalues of the
linearized equations, the engine's nonlinear dynamics, scipy quad and solve_ivp, modified Bessel functions,
and the seed's own numbers (test/reference/seed_numbers.yaml, named tolerances)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import integrate, optimize, special

from magsat_ros.paper import equations as P
from magsat_ros.core.params import load_params

SEED = {r["key"]: r for r in yaml.safe_load(
    (Path(__file__).resolve().parents[1] / "reference" / "seed_numbers.yaml").read_text())["rows"]}

IXX, IYY, IZZ = 20.0, 303.4, 300.0          # ref inertias
H_REF = 3.0                                  # ref wheel momentum, N m s
W0 = 2 * math.pi / (92.26 * 60)              # seed's 92.26-min orbit


@pytest.fixture(scope="module")
def params():
    return load_params()


def _tol(key):
    return SEED[key]["seed"], SEED[key]["tolerance"]["value"]


def _rollyaw_state_matrix(gg: bool) -> np.ndarray:
    """Our own linearization of the gyrostat (wheel [0, -h, 0] in B) about the orbit frame, circular orbit,
    as a first-order system in [phi, psi, phi', psi']:
        Ixx phi'' + (k1 - Ixx w0) psi' + (w0 k1 + gg 3 w0^2 (Iyy - Izz)) phi = 0
        Izz psi'' + (Izz w0 - k3) phi' + w0 k3 psi = 0,  k1 = w0 (Iyy - Izz) + h, k3 = w0 (Iyy - Ixx) + h."""
    k1 = W0 * (IYY - IZZ) + H_REF
    k3 = W0 * (IYY - IXX) + H_REF
    a1 = W0 * k1 + (3 * W0 ** 2 * (IYY - IZZ) if gg else 0.0)
    a3 = W0 * k3
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0] = -a1 / IXX
    A[2, 3] = -(k1 - IXX * W0) / IXX
    A[3, 2] = -(IZZ * W0 - k3) / IZZ
    A[3, 1] = -a3 / IZZ
    return A


@pytest.mark.parametrize("gg", [False, True])
def test_eq26_roots_are_the_eigenvalues_of_the_linearized_roll_yaw_equations(gg):
    eq = P.rollyaw_characteristic_eq26(IXX, IYY, IZZ, -H_REF, W0, gravity_gradient=gg)
    ev = np.linalg.eigvals(_rollyaw_state_matrix(gg))
    np.testing.assert_allclose(np.sort(np.abs(ev.imag)), np.sort(np.abs(eq.roots_1_s.imag)), rtol=1e-9)
    assert np.all(np.abs(eq.roots_1_s.real) < 1e-12)         # no damping without products of inertia


def test_torque_free_eq26_long_root_is_exactly_the_orbital_rate():
    # a momentum vector fixed in inertial space, seen from the orbit frame, turns at the orbit rate
    eq = P.rollyaw_characteristic_eq26(IXX, IYY, IZZ, -H_REF, W0, gravity_gradient=False)
    assert eq.long_period_min == pytest.approx(92.26, rel=1e-10)


def test_eq26_with_gravity_gradient_gives_the_seed_periods():
    eq = P.rollyaw_characteristic_eq26(IXX, IYY, IZZ, -H_REF, W0, gravity_gradient=True)
    seed, rel = _tol("eq26_nutation_period_s")
    assert eq.nutation_period_s == pytest.approx(seed, rel=rel)
    seed, tol = _tol("eq26_long_period_min")
    assert abs(eq.long_period_min - seed) <= tol


def test_numerical_linearization_of_the_engine_dynamics_matches_eq26_and_the_ref(params):
    jw = H_REF / (params["wheel_speed_nominal_rpm"] * 2 * math.pi / 60)
    lin = P.linearize_full_dynamics(params.replace(wheel_inertia_kg_m2=jw), 92.26 * 60)
    eq = P.rollyaw_characteristic_eq26(IXX, IYY, IZZ, -H_REF, W0, gravity_gradient=True)
    # central differences with step 1e-6: truncation error ~1e-12 relative; round-off ~1e-10
    assert lin.nutation_period_s == pytest.approx(eq.nutation_period_s, rel=1e-7)
    assert lin.long_period_min == pytest.approx(eq.long_period_min, rel=1e-7)
    assert lin.pitch_growth_rate_1_s == pytest.approx(P.pitch_gg_growth_rate_1_s(IXX, IYY, IZZ, W0), rel=1e-7)
    for key, value in (("linearized_nutation_period_s", lin.nutation_period_s),
                       ("linearized_long_period_min", lin.long_period_min)):
        seed, tol = _tol(key)
        assert abs(value - seed) <= tol, key
    seed, rel = _tol("pitch_growth_rate_1_s")
    assert lin.pitch_growth_rate_1_s == pytest.approx(seed, rel=rel)


def test_eq24_25_series_are_the_modified_bessel_functions():
    for K0 in (0.3, 1.2, 1.7):
        K1, K2 = P.bessel_series_K1_K2(K0, 15, 15)
        assert K1 == pytest.approx(special.i0(K0), rel=1e-14)
        assert K2 == pytest.approx(special.i1(K0), rel=1e-14)


@pytest.mark.parametrize("date_elements", [(6378.137e3 + 420e3, 0.0122), (6378.137e3 + 330e3, 0.0064)])
@pytest.mark.parametrize("ixz", [-1.0, 0.0])
def test_eq23_series_agrees_with_quadrature_of_eq20(params, date_elements, ixz):
    a, e = date_elements
    quad = P.equilibrium_pitch_integral_quad_rad(a, e, params, Ixz_kg_m2=ixz)
    converged = P.equilibrium_pitch_integral_series_rad(a, e, params, Ixz_kg_m2=ixz, n_terms=(15, 15))
    assert converged == pytest.approx(quad, rel=1e-9, abs=1e-13)
    printed = P.equilibrium_pitch_integral_series_rad(a, e, params, Ixz_kg_m2=ixz)   # 3 + 2 terms, as printed
    _, tol_deg = _tol("eq23_series_vs_quad_deg")
    assert abs(math.degrees(printed - quad)) <= tol_deg


def test_eq23_and_eq16_coincide_for_a_circular_orbit(params):
    # e = 0: nothing varies over the orbit, so the instantaneous and the integral equilibria are one number
    a = 6378.137e3 + 380e3
    M = np.linspace(0, 2 * np.pi, 7)
    inst = P.equilibrium_pitch_instantaneous_rad(M, a, 0.0, params, Ixz_kg_m2=-1.0)
    integral = P.equilibrium_pitch_integral_series_rad(a, 0.0, params, Ixz_kg_m2=-1.0, n_terms=(1, 1))
    np.testing.assert_allclose(inst, integral, rtol=1e-12)


def test_eq16_angle_zeroes_the_pitch_equation_eq19(params):
    # theta_e from Eqs. 16-17 makes Eq. 19's two sides equal with theta'' = 0 at every point of the orbit
    a, e, ixz = 6378.137e3 + 400e3, 0.011, -1.0
    M = np.linspace(0, 2 * np.pi, 25)
    th = P.equilibrium_pitch_instantaneous_rad(M, a, e, params, Ixz_kg_m2=ixz)
    t = P.pitch_terms_eq19(M, a, e, params, Ixz_kg_m2=ixz)
    w0 = math.sqrt(params["earth_mu_km3_s2"] * 1e9 / a ** 3)
    n_b2, n_j22 = params["aero_N0_m3"][1], params["aero_NJ_m3_rad"][4]
    g = (1 + 3 * e * np.cos(t.f_rad)) / (1 - e * e) ** 3
    lhs = t.p0_Nm                                                # Iyy (0 - f'')
    rhs = t.P_d_Pa * (n_b2 + n_j22 * (th + t.theta_star_rad)) \
        - 3 * w0 ** 2 * g * (-ixz + (params["inertia_Ixx_kg_m2"] - params["inertia_Izz_kg_m2"]) * th)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-15)


def _coeffs(params, scale=1.0, L=None):
    mu = params["earth_mu_km3_s2"] * 1e9
    a = P.semi_major_axis_for_period_m(92.26 * 60, mu)
    w0 = math.sqrt(mu / a ** 3)
    rho = params["atmosphere_density_k_kg_m3"] * math.exp(-(a / 1e3 - params["earth_radius_km"]) / 62.0)
    L = P.trim_boom_length_m(params) + 1.3 if L is None else L
    return P.rollyaw_coefficients(params.replace(inertia_Ixz_kg_m2=-1.0, inertia_Iyz_kg_m2=0.5), L,
                                  scale * 0.5 * rho * mu / a, w0, 0.085, math.radians(97.0))


def _ivp(c, phi0, psi0, t):
    sol = integrate.solve_ivp(P.rollyaw_eqs29_30_rhs, (0, t[-1]), [phi0, psi0], t_eval=t, args=(c,),
                              method="DOP853", rtol=1e-12, atol=1e-15)
    return sol.y


def test_exact_solution_of_eqs29_30_matches_solve_ivp(params):
    c = _coeffs(params)
    t = np.linspace(0, 3 * 86400, 4001)
    y = _ivp(c, 0.01, -0.02, t)
    phi, psi = P.rollyaw_linear_exact(t, c, 0.01, -0.02)
    np.testing.assert_allclose(phi, y[0], atol=1e-10)
    np.testing.assert_allclose(psi, y[1], atol=1e-10)


@pytest.mark.parametrize("damped", [True, False])
def test_seed_closed_form_eqs33_37_solves_eqs29_30_to_first_order(params, damped):
    """Eqs. 33-37 are the seed's approximate solution of Eqs. 29-30: alpha exact at t = 0, and the error
    bounded by the neglected orders, (|eps1| + |eps2|) / w0 (gyroscopic split, G/omega_3 for G/(w0 + eps1))
    plus a / |omega_3 - w0| (the forced terms are written without the damping a), times the amplitude.
    Without damping the error falls with eps2 (the aerodynamic terms) down to the eps1 floor."""
    import dataclasses

    from magsat_ros.core import frames

    t = np.linspace(0, 3 * 86400, 4001)
    rel = []
    for scale in (1.0, 0.1):
        c = _coeffs(params, scale)
        if not damped:
            c = dataclasses.replace(c, a=0.0)
        y = _ivp(c, 0.01, -0.02, t)
        al, de = frames.ra_dec_from_rollyaw_small(y[0], y[1], c.w0 * t, c.incl_rad)
        al_s, de_s = P.rollyaw_closed_form_seed(t, c, 0.01, -0.02)
        assert al_s[0] * math.sin(c.incl_rad) == pytest.approx(0.01, rel=1e-12)
        amp = max(np.abs(al).max(), np.abs(de).max())
        err = max(np.abs(al_s - al).max(), np.abs(de_s - de).max())
        bound = (abs(c.eps1) + abs(c.eps2)) / c.w0 + abs(c.a) / abs(c.omega3 - c.w0)
        assert err <= bound * amp
        rel.append(err / amp)
    if not damped:
        assert rel[1] < 0.3 * rel[0]


def test_closed_form_centre_and_period_definitions(params):
    c = _coeffs(params)
    assert c.omega3 == pytest.approx(math.sqrt((c.w0 + c.eps1) * (c.w0 - c.eps2)))      # Eq. 37
    assert c.P == pytest.approx(c.eps2 * c.psi_c / (c.omega3 ** 2 - c.w0 ** 2))          # Eq. 35
    # the exact steady (eps2 psi_c cos w0 t)-forced solution is centred at P (w0 + eps1/2) in declination;
    # the seed's Eq. 36 writes P (w0 + (eps1 - eps2)/4): the two differ at second order only
    exact_centre = c.P * (c.w0 + c.eps1 / 2)
    assert c.delta_f == pytest.approx(exact_centre, rel=2 * (abs(c.eps1) + abs(c.eps2)) / c.w0)
    assert c.omega3 > c.w0                  # counterclockwise for Magsat (seed, after Eq. 37)


def test_trim_boom_length_from_eqs8_9(params):
    seed, tol = _tol("trim_boom_eq8_9_m")
    L = P.trim_boom_length_m(params)
    assert abs(L - seed) <= tol
    n0, nl = params["aero_N0_m3"][2], params["aero_NL_m"][2]
    assert n0 + nl * L ** 2 == pytest.approx(0.0, abs=1e-12)


def test_psi_star_ratio_350_vs_300_km(params):
    seed, tol = _tol("psi_star_ratio_percent")
    r = P.psi_star_ratio(350.0, 300.0, params)
    assert abs((r - 1) * 100 - seed) <= tol
    # independent: Eq. 1's lowest piece written out and Kepler's third law
    wa = lambda h: 0.8311 + 0.0015 * h                                       # noqa: E731  (Eq. 1, h <= 367)
    n = lambda h: ((params["earth_radius_km"] + h) * 1e3) ** -1.5           # noqa: E731
    assert r == pytest.approx(wa(350) / n(350) / (wa(300) / n(300)), rel=1e-12)


def test_superrotation_profile_of_eq1(params):
    s = P.superrotation_profile(params)
    seed, tol = _tol("superrotation_peak_km")
    assert abs(s["peak_altitude_km"] - seed) <= tol
    seed, tol = _tol("superrotation_top_km")
    assert abs(s["superrotation_top_km"] - seed) <= tol
    # closed form: the middle piece of Eq. 1 reaches the Earth's rate where 4.5713 - 0.0087 h = w_E [rev/day]
    w_e = params["earth_rate_rad_s"] * 86400 / (2 * math.pi)
    assert s["superrotation_top_km"] == pytest.approx((4.5713 - w_e) / 0.0087, abs=0.02)


def test_singularity_density_is_the_zero_of_eq23_denominator(params):
    a300 = (params["earth_radius_km"] + 300.0) * 1e3
    rho_star = P.singularity_density_kg_m3(params, a300)
    # independent: find the density scale at which Eq. 23's denominator vanishes for a circular orbit at 300 km
    rho_300 = params["atmosphere_density_k_kg_m3"] * math.exp(-300.0 / 62.0)
    s = optimize.brentq(lambda x: P.eq23_denominator(a300, 0.0, params.replace(atmosphere_density_scale=x)), 0.1, 10)
    assert s * rho_300 == pytest.approx(rho_star, rel=1e-9)
    seed, rel = _tol("singularity_density_kg_m3")
    assert rho_star == pytest.approx(seed, rel=rel)
