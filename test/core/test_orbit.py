"""Orbit: checks against conservation laws, closed forms, scipy's integrator and published examples."""
from __future__ import annotations

import math
from dataclasses import replace
from datetime import datetime, timezone

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from magsat_ros.core import orbit as orb
from magsat_ros.core.params import load_params

P = load_params()
EL = orb.elements_from_params(P)
MU = EL.mu_m3_s2
RE = EL.earth_radius_m
DAY = 86400.0


def test_elements_from_perigee_apogee():
    # r_p = a (1 - e), r_a = a (1 + e) over a spherical Earth
    assert EL.a_m * (1 - EL.e) == pytest.approx(RE + 350e3, abs=1e-6)
    assert EL.a_m * (1 + EL.e) == pytest.approx(RE + 560e3, abs=1e-6)


def test_kepler_equation_residual_and_exact_true_anomaly():
    rng = np.random.default_rng(1)
    M = rng.uniform(-20, 20, 2000)
    e = rng.uniform(0, 0.9, 2000)
    E = orb.solve_kepler(M, e)
    np.testing.assert_allclose(E - e * np.sin(E), M, atol=1e-12)
    f = orb.true_anomaly_exact(M, e)
    # independent relation: tan(f/2) = sqrt((1+e)/(1-e)) tan(E/2)  <=>  cos f = (cos E - e)/(1 - e cos E)
    np.testing.assert_allclose(np.cos(f), (np.cos(E) - e) / (1 - e * np.cos(E)), atol=1e-12)


def test_two_body_energy_angular_momentum_and_period():
    el = replace(EL, j2=0.0)
    Tp = orb.period_s(el.a_m, MU)
    t = np.linspace(0.0, 3 * Tp, 3001)
    r, v = orb.propagate(el, t, j2=False)
    rn = np.linalg.norm(r, axis=1)
    energy = 0.5 * np.sum(v * v, axis=1) - MU / rn
    h = np.linalg.norm(np.cross(r, v), axis=1)
    np.testing.assert_allclose(energy, -MU / (2 * el.a_m), rtol=1e-12)            # vis-viva
    np.testing.assert_allclose(h, math.sqrt(MU * el.a_m * (1 - el.e ** 2)), rtol=1e-12)
    r2, v2 = orb.propagate(el, t + Tp, j2=False)                                    # periodic in T
    np.testing.assert_allclose(r2, r, atol=1e-5)
    assert rn.min() == pytest.approx(RE + 350e3, abs=1e-3)
    assert rn.max() == pytest.approx(RE + 560e3, abs=1e-2)


def test_circular_orbit_limit():
    el = replace(EL, e=0.0, a_m=RE + 450e3)
    t = np.linspace(0, 20000, 777)
    r, v = orb.propagate(el, t, j2=False)
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), el.a_m, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), math.sqrt(MU / el.a_m), rtol=1e-13)
    np.testing.assert_allclose(np.sum(r * v, axis=1), 0.0, atol=1e-6 * el.a_m)


def test_velocity_is_time_derivative_of_position_with_j2_drift():
    t = np.linspace(1000.0, 90000.0, 50)
    dt = 0.05
    rp, _ = orb.propagate(EL, t + dt)
    rm, _ = orb.propagate(EL, t - dt)
    _, v = orb.propagate(EL, t)
    np.testing.assert_allclose((rp - rm) / (2 * dt), v, atol=2e-5)   # central difference error ~ dt^2 a_dot


def test_j2_rates_match_curtis_closed_form():
    # Curtis (4.52), (4.53): written from n, a, e directly (a different algebraic arrangement)
    a, e, i = EL.a_m, EL.e, EL.i_rad
    pre = -1.5 * math.sqrt(MU) * EL.j2 * RE ** 2 / ((1 - e * e) ** 2 * a ** 3.5)
    raan_dot, argp_dot, _ = orb.j2_secular_rates(a, e, i, MU, EL.j2, RE)
    assert raan_dot == pytest.approx(pre * math.cos(i), rel=1e-12)
    assert argp_dot == pytest.approx(pre * (2.5 * math.sin(i) ** 2 - 2.0), rel=1e-12)


def test_sun_synchronous_node_rate_and_perigee_regression():
    raan_dot, argp_dot, _ = orb.j2_secular_rates(EL.a_m, EL.e, EL.i_rad, MU, EL.j2, RE)
    deg_day = math.degrees(raan_dot) * DAY
    # the Sun's mean motion 360 deg / 365.2422 d = 0.9856 deg/day; the seed's orbit is near-sun-synchronous
    assert deg_day == pytest.approx(0.9856, rel=0.05)
    # reference sheet: argument of perigee regresses ~ -3.6 deg/day at i = 97 deg
    assert math.degrees(argp_dot) * DAY == pytest.approx(-3.6, abs=0.15)


def test_j2_secular_rates_against_numerical_integration():
    """Full J2 equations of motion (osculating) integrated by scipy for 2 days: the secular drift of the
    node and of the perigee (linear fit through the short-period wiggles) matches the mean-element rates."""
    J2 = EL.j2
    r0, v0 = orb.propagate(EL, np.array([0.0]))

    def rhs(_t, y):
        x, yy, z = y[:3]
        r2 = x * x + yy * yy + z * z
        r = math.sqrt(r2)
        k = 1.5 * J2 * MU * RE ** 2 / r ** 5
        zr = 5 * z * z / r2
        ax = -MU * x / r ** 3 - k * x * (1 - zr)
        ay = -MU * yy / r ** 3 - k * yy * (1 - zr)
        az = -MU * z / r ** 3 - k * z * (3 - zr)
        return [y[3], y[4], y[5], ax, ay, az]
    t = np.linspace(0, 2 * DAY, 2001)
    sol = solve_ivp(rhs, (0, t[-1]), np.concatenate([r0[0], v0[0]]), t_eval=t, method="DOP853",
                    rtol=1e-10, atol=1e-4)
    osc = orb.rv_to_elements(sol.y[:3].T, sol.y[3:].T, MU)
    raan_fit = np.polyfit(t, np.unwrap(osc["raan_rad"]), 1)[0]
    argp_fit = np.polyfit(t, np.unwrap(osc["argp_rad"]), 1)[0]
    raan_dot, argp_dot, _ = orb.j2_secular_rates(EL.a_m, EL.e, EL.i_rad, MU, J2, RE)
    assert raan_fit == pytest.approx(raan_dot, rel=0.02)
    assert argp_fit == pytest.approx(argp_dot, rel=0.05)


@pytest.mark.parametrize("e", [0.01, 0.02, 0.04])
def test_eq18_error_is_third_order_in_e(e):
    M = np.linspace(0, 2 * np.pi, 2001)
    err = np.abs(orb.true_anomaly_eq18(M, e) - orb.true_anomaly_exact(M, e)).max()
    # next series term: e^3/12 (13 sin 3M - 3 sin M), |.| <= 16/12 e^3
    assert err <= 16 / 12 * e ** 3 * 1.05
    err2 = np.abs(orb.true_anomaly_eq18(M, e / 2) - orb.true_anomaly_exact(M, e / 2)).max()
    assert 6.5 < err / err2 < 9.5          # halving e divides the error by ~8


def test_tangential_drag_average_rates_circular_closed_form():
    # e = 0: da/dt = -B rho(a) sqrt(mu a), de/dt = 0
    a = RE + 400e3
    B = 0.014
    da, de = orb.drag_decay_rates(a, 0.0, B, MU, RE, 5.293e-9, 62.0)
    rho = 5.293e-9 * math.exp(-400 / 62)
    assert da == pytest.approx(-B * rho * math.sqrt(MU * a), rel=1e-12)
    assert de == pytest.approx(0.0, abs=1e-25)


def test_drag_decay_rates_against_integrated_equations_of_motion():
    """Two-body + drag (a = -1/2 rho B |v| v, Eq. 2 density) integrated by scipy over 5 orbits: the change of
    the osculating a and e matches the orbit-averaged rates within 1%."""
    B, k, H = 0.014, 5.293e-9, 62.0
    el = replace(EL, j2=0.0, M0_rad=0.0)
    r0, v0 = orb.propagate(el, np.array([0.0]), j2=False)

    def rhs(_t, y):
        r = y[:3]
        v = y[3:]
        rn = math.sqrt(r @ r)
        rho = k * math.exp(-(rn - RE) / 1e3 / H)
        vn = math.sqrt(v @ v)
        acc = -MU * r / rn ** 3 - 0.5 * rho * B * vn * v
        return np.concatenate([v, acc])
    Tp = orb.period_s(el.a_m, MU)
    sol = solve_ivp(rhs, (0, 5 * Tp), np.concatenate([r0[0], v0[0]]), method="DOP853", rtol=1e-12,
                    atol=1e-6, dense_output=True)
    y1 = sol.sol(5 * Tp)
    osc = orb.rv_to_elements(y1[:3], y1[3:], MU)
    da, de = orb.drag_decay_rates(el.a_m, el.e, B, MU, RE, k, H)
    assert osc["a_m"][0] - el.a_m == pytest.approx(da * 5 * Tp, rel=0.01)
    assert osc["e"][0] - el.e == pytest.approx(de * 5 * Tp, rel=0.01)


def test_mission_replay_decays_monotonically_and_circularises():
    rep = orb.mission_replay(P)
    h = rep.history
    assert np.all(np.diff(h.a_m) < 0) and np.all(np.diff(h.apogee_altitude_km) < 0)
    assert h.e[-1] < h.e[0] / 3
    # the stop altitude is reached at the end of the replay
    assert (h.a_m[-1] - RE) / 1e3 == pytest.approx(P["orbit_reentry_altitude_km"], abs=0.5)
    # a larger ballistic coefficient shortens the life roughly in proportion (life ~ 1/B for fixed density)
    rep2 = orb.mission_replay(P.replace(orbit_cd_area_over_mass_m2_kg=0.028))
    assert rep2.lifetime_days == pytest.approx(rep.lifetime_days / 2, rel=0.03)


def test_gmst_vallado_example_3_5():
    # Vallado (4th ed.) Example 3-5: 1992 Aug 20, 12:14 UT1 -> GMST = 152.578 787 810 deg
    g = orb.gmst_rad(datetime(1992, 8, 20, 12, 14, tzinfo=timezone.utc), 0.0)
    assert math.degrees(float(g)) == pytest.approx(152.578787810, abs=1e-6)


def test_gmst_advances_at_earth_rotation_rate():
    g = orb.gmst_rad(P.epoch, np.array([0.0, 3600.0]))
    assert float(np.mod(g[1] - g[0], 2 * np.pi)) / 3600.0 == pytest.approx(P["earth_rate_rad_s"], rel=1e-6)


@pytest.mark.parametrize("when, dec_deg", [
    (datetime(2000, 3, 20, 7, 35, tzinfo=timezone.utc), 0.0),       # March equinox 2000 (USNO)
    (datetime(2000, 6, 21, 1, 48, tzinfo=timezone.utc), 23.4393),   # June solstice 2000: dec = obliquity
    (datetime(1979, 12, 22, 5, 10, tzinfo=timezone.utc), -23.4419),  # December solstice 1979
])
def test_sun_declination_at_equinox_and_solstices(when, dec_deg):
    s = orb.sun_unit_N(when, 0.0)
    # tolerance: the low-precision formula's ~0.01 deg plus the declination's motion within the minute
    assert math.degrees(math.asin(s[2])) == pytest.approx(dec_deg, abs=0.02)


def test_cylindrical_eclipse():
    s = np.array([1.0, 0.0, 0.0])
    r = np.array([[-7e6, 0, 0], [7e6, 0, 0], [-7e6, 0, 6.3e6], [-7e6, 0, 6.4e6], [0, 7e6, 0]])
    np.testing.assert_array_equal(orb.in_eclipse_cylindrical(r, s, RE), [True, False, True, False, False])


def test_njit_kernel_equals_vectorised_propagation():
    t = np.array([0.0, 1234.5, 86400.0 * 3.3])
    r, v = orb.propagate(EL, t)
    n = math.sqrt(MU / EL.a_m ** 3)
    wd, pd, md = orb.j2_secular_rates(EL.a_m, EL.e, EL.i_rad, MU, EL.j2, RE)
    for k in range(t.size):
        rk, vk = orb.propagate_kernel(t[k], EL.a_m, EL.e, EL.i_rad, EL.raan_rad, EL.argp_rad, EL.M0_rad,
                                      float(wd), float(pd), n + float(md), MU)
        np.testing.assert_allclose(rk, r[k], rtol=1e-13, atol=1e-6)
        np.testing.assert_allclose(vk, v[k], rtol=1e-13, atol=1e-9)


# A circular orbit decaying in the seed's Eq. 2 atmosphere: da/dt = -B rho(a - R_e) sqrt(mu a) exactly (tangential
# drag, v = sqrt(mu / a)), so the time to the reentry altitude is a quadrature, independent of the integrator.
FAST_DECAY = dict(orbit_perigee_altitude_km=350.0, orbit_apogee_altitude_km=350.0, orbit_drag_decay_enabled=True,
                  orbit_cd_area_over_mass_m2_kg=1.0, magnetic_model="dipole", atmosphere_density_model="exponential")


def circular_lifetime_s(p) -> float:
    from scipy.integrate import quad
    el = orb.elements_from_params(p)
    k, H = p["atmosphere_density_k_kg_m3"], p["atmosphere_scale_height_km"]
    B = p["orbit_cd_area_over_mass_m2_kg"]
    a_stop = el.earth_radius_m + p["orbit_reentry_altitude_km"] * 1e3

    def dt_da(a: float) -> float:
        rho = k * math.exp(-(a - el.earth_radius_m) * 1e-3 / H)
        return 1.0 / (B * rho * math.sqrt(el.mu_m3_s2 * a))
    return quad(dt_da, a_stop, el.a_m, epsrel=1e-12, limit=200)[0]


def test_reentry_of_a_circular_orbit_matches_the_lifetime_quadrature():
    p = P.replace(**FAST_DECAY)
    ev = orb.reentry(p, 30 * 86400.0)
    assert ev is not None and ev.altitude_km == p["orbit_reentry_altitude_km"]
    assert ev.t_s == pytest.approx(circular_lifetime_s(p), rel=1e-7)
    assert ev.utc.isoformat()[:10] in ev.line()
    assert orb.reentry(p, 0.5 * ev.t_s) is None                      # not within a shorter horizon
    assert orb.reentry(P, 400 * 86400.0) is None                      # no decay, no reentry


def test_mean_elements_after_the_reentry_name_its_date_instead_of_failing_in_the_integrator():
    p = P.replace(**FAST_DECAY)
    ev = orb.reentry(p, 30 * 86400.0)
    h = orb.mean_elements_history(p, np.array([0.0, ev.t_s - 0.01]))
    assert (h.a_m[-1] - RE) / 1e3 == pytest.approx(p["orbit_reentry_altitude_km"], abs=1e-3)
    with pytest.raises(orb.ReentryError, match=f"reentry.*{ev.utc:%Y-%m-%d}"):
        orb.mean_elements_history(p, np.array([0.0, ev.t_s + 60.0]))
