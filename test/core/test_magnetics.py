"""Magnetics: dipole closed forms, dipole vs ppigrf degree 1, IGRF table interpolation, coil torque."""
from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np
import pytest

from magsat_ros.core import magnetics as mag
from magsat_ros.core import orbit as orb
from magsat_ros.core.params import load_params

P = load_params()
RE = P["magnetic_reference_radius_km"] * 1e3   # IGRF reference radius a
G = mag.dipole_gauss_T(P)
B0 = float(np.linalg.norm(G))


def test_dipole_magnitude_at_dipole_equator_and_pole():
    r = RE + 450e3
    pole = -G / B0                                  # the dipole axis (g points to the geomagnetic south)
    eq = np.cross(pole, [0.0, 0.0, 1.0])
    eq /= np.linalg.norm(eq)
    k = (RE / r) ** 3
    b_eq = mag.dipole_field_E_T(r * eq, G, RE)
    b_pole = mag.dipole_field_E_T(r * pole, G, RE)
    assert np.linalg.norm(b_eq) == pytest.approx(B0 * k, rel=1e-12)
    assert np.linalg.norm(b_pole) == pytest.approx(2 * B0 * k, rel=1e-12)
    # at the equator the field is horizontal, at the pole vertical
    assert abs(b_eq @ eq) < 1e-12 * B0 and np.linalg.norm(np.cross(b_pole, pole)) < 1e-12 * B0


def test_dipole_equals_ppigrf_degree_one():
    """ppigrf with max_degree=1 on 1980-01-01 (IGRF 1980 coefficients = the config's) is the same dipole."""
    epoch = datetime(1980, 1, 1, 0, 0, tzinfo=timezone.utc)
    rng = np.random.default_rng(5)
    u = rng.normal(size=(40, 3))
    r = u / np.linalg.norm(u, axis=1)[:, None] * (RE + rng.uniform(300e3, 600e3, 40))[:, None]
    t = rng.uniform(0, 40000, 40)
    b1 = mag.igrf_field_N_T(epoch, t, r, max_degree=1)
    b2 = mag.dipole_field_N_T(epoch, t, r, G, RE)
    # tolerance: half a day of secular variation of the degree-1 terms (~20 nT/yr) is < 0.05 nT
    np.testing.assert_allclose(b1, b2, atol=0.1e-9)


def test_igrf_magnitude_in_leo_is_earthlike():
    el = orb.elements_from_params(P)
    t = np.arange(0.0, 6000.0, 60.0)
    r, _ = orb.propagate(el, t)
    b = np.linalg.norm(mag.igrf_field_N_T(P.epoch, t, r), axis=1)
    # surface field 22-67 uT scaled by (R/r)^3 ~ 0.78-0.86 at 350-560 km
    assert b.min() > 16e-6 and b.max() < 58e-6


def test_igrf_table_interpolation_error_below_1_nT():
    el = orb.elements_from_params(P)
    t = np.arange(0.0, 3 * 5536.0, 1.0)

    def r_func(tt):
        return orb.propagate(el, tt)[0]
    b_tab = mag.field_table_N_T(P.epoch, t, r_func, P["magnetic_table_step_s"])
    idx = np.arange(7, t.size, 37)
    b_dir = mag.igrf_field_N_T(P.epoch, t[idx], r_func(t[idx]))
    err_nT = np.abs(b_tab[idx] - b_dir).max() * 1e9
    assert err_nT < 1.0


def test_coil_torque_orthogonality_and_magnitude():
    rng = np.random.default_rng(7)
    for _ in range(20):
        m = rng.normal(size=3) * 10
        b = rng.normal(size=3) * 3e-5
        T = mag.coil_torque_B(m, b)
        assert abs(T @ m) < 1e-12 * np.linalg.norm(T) * np.linalg.norm(m)
        assert abs(T @ b) < 1e-12 * np.linalg.norm(T) * np.linalg.norm(b)
        s = math.sqrt(max(0.0, 1 - (m @ b / np.linalg.norm(m) / np.linalg.norm(b)) ** 2))
        assert np.linalg.norm(T) == pytest.approx(np.linalg.norm(m) * np.linalg.norm(b) * s, rel=1e-9)


def test_N_E_rotation_round_trip_and_sense():
    g = np.array([0.3, 2.0])
    v = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]])
    np.testing.assert_allclose(mag.rotate_E_to_N(mag.rotate_N_to_E(v, g), g), v, atol=1e-15)
    # the Greenwich meridian (x_E) is at right ascension GMST
    np.testing.assert_allclose(mag.rotate_E_to_N(np.array([[1.0, 0, 0]]), np.array([0.3]))[0],
                               [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-15)
