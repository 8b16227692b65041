"""Environment tables: kinematic identities, eclipse geometry closed form, chunking, model switches."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core import atmosphere as atm
from magsat_ros.core import magnetics as mag
from magsat_ros.core import orbit as orb
from magsat_ros.core.environment import build_environment
from magsat_ros.core.params import load_params

P = load_params()
RE = P["earth_radius_km"] * 1e3
WE = P["earth_rate_rad_s"]


def test_corotating_relative_wind_is_the_earth_fixed_velocity():
    """With Lambda = 1 the air is at rest in E, so v_N - omega x r must equal d(r_E)/dt rotated into N
    (computed here by central differences of the Earth-fixed track)."""
    t = np.arange(0.0, 200.0, 1.0)
    env = build_environment(P.replace(atmosphere_rotation_model="corotating"), t)
    assert np.all(env.lambda_kh == 1.0)
    v_rel = env.v_N_m_s - env.lambda_kh[:, None] * env.omega_cross_r_N_m_s
    rE = mag.rotate_N_to_E(env.r_N_m, env.gmst_rad)
    vE_fd = (rE[2:] - rE[:-2]) / 2.0
    vE = mag.rotate_N_to_E(v_rel, env.gmst_rad)[1:-1]
    # GMST advances at 1.00273791 x the solar rate, earth_rate_rad_s is the IERS value: agree to 1e-7 rel.
    np.testing.assert_allclose(vE, vE_fd, atol=0.02)


def test_altitude_density_and_lambda_columns():
    t = np.arange(0.0, 86400.0, 5.0)
    env = build_environment(P, t)
    assert env.altitude_km.min() == pytest.approx(350.0, abs=0.05)
    assert env.altitude_km.max() == pytest.approx(560.0, abs=0.05)
    np.testing.assert_allclose(env.altitude_km, (np.linalg.norm(env.r_N_m, axis=1) - RE) * 1e-3)
    np.testing.assert_allclose(env.density_kg_m3, 5.293e-9 * np.exp(-env.altitude_km / 62.0), rtol=1e-12)
    np.testing.assert_allclose(env.lambda_kh, atm.king_hele_lambda(env.altitude_km, *atm.king_hele_tuple(P), WE))
    # the density column carries no density scale and lambda_kh no superrotation scale (the engine applies them)
    env2 = build_environment(P.replace(atmosphere_density_scale=2.0, atmosphere_superrotation_scale=0.3), t[:50])
    np.testing.assert_array_equal(env2.density_kg_m3, env.density_kg_m3[:50])
    np.testing.assert_array_equal(env2.lambda_kh, env.lambda_kh[:50])
    # argument of latitude: the sine of it is z / (r sin i)
    np.testing.assert_allclose(np.sin(env.arg_latitude_rad),
                               env.r_N_m[:, 2] / np.linalg.norm(env.r_N_m, axis=1) / math.sin(env.i_rad[0]),
                               atol=1e-9)


def test_eclipse_fraction_matches_cylindrical_closed_form():
    """Circular orbit: shadow fraction = acos(sqrt(1 - (R/r)^2) / cos beta) / pi, beta = Sun elevation above
    the orbit plane (Vallado Algorithm 34 geometry)."""
    sun0 = orb.sun_unit_N(P.epoch, 0.0)
    ra_sun = math.degrees(math.atan2(sun0[1], sun0[0]))
    p = P.replace(orbit_perigee_altitude_km=450.0, orbit_apogee_altitude_km=450.0,
                  orbit_raan_deg=float(np.mod(ra_sun + 50.0, 360.0)), orbit_j2_enabled=False)
    el = orb.elements_from_params(p)
    Tp = orb.period_s(el.a_m, el.mu_m3_s2)
    t = np.arange(0.0, Tp, 0.5)
    env = build_environment(p, t)
    h = np.cross(env.r_N_m[0], env.v_N_m_s[0])
    beta = math.asin(float(orb.sun_unit_N(P.epoch, Tp / 2) @ h / np.linalg.norm(h)))
    c = math.sqrt(1 - (RE / el.a_m) ** 2) / math.cos(beta)
    assert c < 1.0
    # tolerance: the Sun moves 0.06 deg in one orbit; sampling 0.5 s of 5600 s
    assert env.in_eclipse.mean() == pytest.approx(math.acos(c) / math.pi, abs=2e-3)


def test_chunks_aligned_to_zero_equal_one_table():
    t = np.arange(0.0, 7200.0, 1.0)
    whole = build_environment(P, t)
    a = build_environment(P, t[:3600])
    b = build_environment(P, t[3600:])
    for name in ("r_N_m", "b_N_T", "density_kg_m3", "sun_N_unit"):
        np.testing.assert_allclose(np.concatenate([getattr(a, name), getattr(b, name)]), getattr(whole, name),
                                   rtol=1e-12, atol=1e-18 if name == "b_N_T" else 1e-9)


def test_dipole_switch_matches_ppigrf_degree_one_along_the_orbit():
    t = np.arange(0.0, 1200.0, 10.0)
    env = build_environment(P.replace(magnetic_model="dipole"), t)
    b1 = mag.igrf_field_N_T(P.epoch, t, env.r_N_m, max_degree=1)
    # config dipole is IGRF 1980; the epoch is 1979-10-30: two months of secular variation (< 10 nT)
    np.testing.assert_allclose(env.b_N_T, b1, atol=10e-9)


def test_nrlmsis_column_matches_direct_calls():
    p = P.replace(atmosphere_density_model="nrlmsis")
    t = np.arange(0.0, 3000.0, 1.0)
    env = build_environment(p, t)
    idx = np.arange(3, t.size, 97)
    rE = mag.rotate_N_to_E(env.r_N_m[idx], env.gmst_rad[idx])
    lat, lon, h = atm.geodetic_from_ecef(rE, RE, P["earth_flattening"])
    direct = atm.nrlmsis_density(atm.utc_datetime64(P.epoch, t[idx]), np.degrees(lat), np.degrees(lon), h * 1e-3)
    np.testing.assert_allclose(env.density_kg_m3[idx], direct, rtol=2e-3)   # log-density spline, 10-s nodes


def test_drag_decay_switch_lowers_the_orbit():
    p = P.replace(orbit_drag_decay_enabled=True, magnetic_model="dipole")   # dipole: no 20-day IGRF table
    t = np.array([0.0, 10 * 86400.0, 20 * 86400.0])
    env = build_environment(p, t)
    assert env.a_m[0] == pytest.approx(orb.elements_from_params(P).a_m)
    assert env.a_m[2] < env.a_m[1] < env.a_m[0] and env.e[2] < env.e[0]
    hist = orb.mean_elements_history(p, t)
    np.testing.assert_allclose(env.a_m, hist.a_m)


def test_bad_time_grid_is_refused():
    with pytest.raises(ValueError, match="increasing"):
        build_environment(P, np.array([0.0, 2.0, 1.0]))


def test_environment_layer_is_ros_free():
    import subprocess
    import sys
    code = ("import sys; import magsat_ros.core.environment, magsat_ros.core.aerodynamics, "
            "magsat_ros.core.gravity_gradient; assert 'rclpy' not in sys.modules, 'rclpy imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
