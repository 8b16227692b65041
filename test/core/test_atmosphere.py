"""Atmosphere: seed Eqs. 1-2, the space-weather file against the reference sheet, NRLMSIS vs Eq. 2."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core import atmosphere as atm
from magsat_ros.core.params import load_params

P = load_params()
KH = atm.king_hele_tuple(P)
WE = P["earth_rate_rad_s"]


def test_eq2_density_values():
    k, H = P["atmosphere_density_k_kg_m3"], P["atmosphere_scale_height_km"]
    assert atm.density_exponential(0.0, k, H) == pytest.approx(5.293e-9, rel=1e-12)
    # one scale height down multiplies by e
    r = atm.density_exponential(np.array([300.0, 362.0]), k, H)
    assert r[0] / r[1] == pytest.approx(math.e, rel=1e-12)
    # reference sheet: orbit-averaged density ~3.9e-11 kg/m^3 near 300 km mean altitude on Eq. 2
    assert atm.density_exponential(300.0, k, H) == pytest.approx(3.9e-11, rel=0.1)


def test_eq1_piecewise_continuity_and_peak_at_367_km():
    b = KH[0]
    for h in b[:2]:
        lo = atm.king_hele_rev_day(h - 1e-9, *KH)
        hi = atm.king_hele_rev_day(h + 1e-9, *KH)
        # the seed's 4-digit coefficients leave a jump of 0.0032 rev/day at each break
        assert abs(hi - lo) < 0.004
    h = np.linspace(0.0, 560.0, 56001)
    w = atm.king_hele_rev_day(h, *KH)
    assert h[np.argmax(w)] == pytest.approx(367.0, abs=0.02)
    # "super-rotation below 413 km": Lambda > 1 just below 413 km (from ~120 km up), < 1 above
    lam = atm.king_hele_lambda(h, *KH, WE)
    assert np.all(lam[(h > 130) & (h < 410)] > 1.0) and np.all(lam[h > 415] < 1.0)


def test_eq1_outside_its_range_is_held_at_end_values():
    assert atm.king_hele_rev_day(700.0, *KH) == atm.king_hele_rev_day(560.0, *KH)
    assert atm.king_hele_rev_day(-5.0, *KH) == atm.king_hele_rev_day(0.0, *KH)


def test_lambda_conversion_and_king_hele_review_values():
    # Lambda = omega_a / omega_E with omega_a [rev/day] * 2 pi / 86400: 1 rev/day of a corotating atmosphere
    # would be Lambda = 2 pi / 86400 / omega_E = 0.99727 (a solar day is 1.0027 sidereal turns)
    assert atm.king_hele_lambda(np.array([0.0]), KH[0], np.array([1.0, 1.0, 1.0]), np.zeros(3), WE)[0] == \
        pytest.approx(2 * math.pi / 86400.0 / WE, rel=1e-12)
    # King-Hele's review (reference sheet): 1.22 near 325 km, evening values up to ~1.4 near 300 km
    lam325 = float(atm.king_hele_lambda(325.0, *KH, WE))
    assert 1.2 < lam325 < 1.4
    # and 1.0 near 430 km (Eq. 1 gives 0.93 there: within 0.1)
    assert float(atm.king_hele_lambda(430.0, *KH, WE)) == pytest.approx(1.0, abs=0.1)


def test_superrotation_scale_and_corotating_option():
    h = np.array([300.0, 367.0, 500.0])
    lam = atm.king_hele_lambda(h, *KH, WE)
    np.testing.assert_allclose(atm.rotation_lambda(h, P.replace(atmosphere_superrotation_scale=0.5)),
                               1 + 0.5 * (lam - 1))
    np.testing.assert_allclose(atm.rotation_lambda(h, P.replace(atmosphere_rotation_model="corotating")), 1.0)


def test_relative_wind_is_zonal_with_local_speed():
    r = np.array([[4e6, 3e6, 5e6]])
    v = np.zeros((1, 3))
    lam = np.array([1.3])
    w = -atm.relative_wind_N(v, r, lam, WE)[0]        # the air's own velocity
    assert w @ r[0] == pytest.approx(0.0, abs=1e-12 * np.linalg.norm(w) * np.linalg.norm(r[0]))  # horizontal
    assert w[2] == 0.0                                 # zonal
    assert np.linalg.norm(w) == pytest.approx(1.3 * WE * 5e6, rel=1e-12)   # Lambda omega_E r cos(lat)


def test_space_weather_against_reference_sheet():
    # peak daily F10.7 374.5 on 1979-11-10: NRLMSIS's "previous day" index on 11 November
    f107_prev, _, _ = atm.space_weather_indices(np.array(["1979-11-11T06:00"], dtype="datetime64[s]"))
    assert f107_prev[0] == pytest.approx(374.5, abs=0.05)
    monthly = {"1979-11": 232, "1979-12": 204, "1980-01": 206, "1980-02": 200, "1980-03": 168, "1980-04": 208,
               "1980-05": 224}
    for month, ref in monthly.items():
        start = np.datetime64(month + "-01", "D")
        days = np.arange(start, start + np.timedelta64(40, "D"))
        days = days[days.astype("datetime64[M]") == np.datetime64(month, "M")]
        f107_prev, _, _ = atm.space_weather_indices((days + 1).astype("datetime64[s]"))  # the day's own value
        assert f107_prev.mean() == pytest.approx(ref, abs=1.0), month
    _, _, ap = atm.space_weather_indices(np.array(["1980-02-16", "1980-06-11"], dtype="datetime64[s]"))
    np.testing.assert_allclose(ap, [40, 59])


def test_space_weather_outside_file_raises():
    with pytest.raises(ValueError, match="outside"):
        atm.space_weather_indices(np.array(["1900-01-01"], dtype="datetime64[s]"))


def test_nrlmsis_density_near_eq2_at_350_km_november_1979():
    lat = np.repeat(np.linspace(-80, 80, 9), 8)
    lon = np.tile(np.linspace(0, 315, 8), 9)
    t = np.full(lat.size, np.datetime64("1979-11-15T12:00", "s"))
    rho = atm.nrlmsis_density(t, lat, lon, np.full(lat.size, 350.0))
    eq2 = atm.density_exponential(350.0, P["atmosphere_density_k_kg_m3"], P["atmosphere_scale_height_km"])
    mean = float(np.mean(rho))
    # brief: within a factor ~3. Measured: the global mean is 1.003 x Eq. 2 (local 0.74-1.50), as the seed's k
    # was chosen for a 1200-1300 K exosphere, i.e. this high-activity month; hold it to a factor 1.5
    assert eq2 / 1.5 < mean < eq2 * 1.5
    assert np.all(rho > 0)


def test_geodetic_conversion_round_trip():
    a = P["earth_radius_km"] * 1e3
    f = P["earth_flattening"]
    e2 = f * (2 - f)
    lat = np.radians(np.array([-89.0, -45.0, 0.0, 30.0, 80.0]))
    lon = np.radians(np.array([10.0, -120.0, 0.0, 179.0, 45.0]))
    h = np.array([350e3, 420e3, 560e3, 300e3, 500e3])
    N = a / np.sqrt(1 - e2 * np.sin(lat) ** 2)
    r = np.stack([(N + h) * np.cos(lat) * np.cos(lon), (N + h) * np.cos(lat) * np.sin(lon),
                  (N * (1 - e2) + h) * np.sin(lat)], axis=1)
    la, lo, hh = atm.geodetic_from_ecef(r, a, f)
    np.testing.assert_allclose(la, lat, atol=1e-10)
    np.testing.assert_allclose(lo, lon, atol=1e-12)
    np.testing.assert_allclose(hh, h, atol=1e-3)
