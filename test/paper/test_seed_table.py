"""The seed-number table (test/reference/seed_numbers.yaml), the verdict rule, the mission-life scenarios
and the closed form vs the engine's nonlinear simulator."""
from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np
import pytest

from magsat_ros.paper import equations as P
from magsat_ros.paper import rollyaw_sim, scenarios, seed_table
from magsat_ros.core.params import load_params, parse_utc


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_seed_numbers_file_loads_and_every_row_has_a_computation():
    rows = seed_table.load_seed_numbers()
    keys = [r["key"] for r in rows]
    assert len(keys) == len(set(keys))
    assert set(keys) == set(seed_table._ROWS)             # no row without a computation, no orphan computation
    for r in rows:
        assert r["tolerance"]["why"].strip()                # every tolerance says why
    # the reference sheet's "Numbers the seed states" table, one row each (ref statements -> keys)
    for k in ("rollyaw_orbit_period_min", "eq26_nutation_period_s", "eq26_long_period_min", "psi_star_ratio_percent",
              "superrotation_peak_km", "superrotation_top_km", "long_motion_period_days", "trim_point_deg",
              "trim_boom_flight_m", "trim_boom_parabolic_m", "trim_boom_eq8_9_m", "short_motion_sense", "trim_minimizes_drift",
              "singularity_date", "theta_e_before_singularity", "sensitivity_density_vs_bias"):
        assert k in keys


def test_verdict_rule_kinds():
    v = seed_table.verdict
    assert v(153.9, 154.0, {"kind": "rel", "value": 0.001})
    assert not v(153.9, 154.2, {"kind": "rel", "value": 0.001})
    assert v(6.98, 6.9766, {"kind": "abs", "value": 0.005}) and not v(4.7, 6.98, {"kind": "abs", "value": 0.1})
    assert v(5.0, 2.6, {"kind": "factor", "value": 2.0}) and not v(5.0, 2.4, {"kind": "factor", "value": 2.0})
    assert v([4.0, 6.0], 3.2, {"kind": "range", "value": 1.0}) and not v([4.0, 6.0], 7.2, {"kind": "range", "value": 1.0})
    window = ["1980-05-07", "1980-05-21"]
    assert v(window, datetime(1980, 5, 30, tzinfo=timezone.utc), {"kind": "range", "value": 14.0})
    assert not v(window, datetime(1980, 4, 20, tzinfo=timezone.utc), {"kind": "range", "value": 14.0})


def test_decay_calibration_hits_the_reentry_date(params):
    p, miss_h = scenarios.calibrated_decay_params(params)
    hist = scenarios.mission_history(p)
    assert miss_h < 1.0
    assert abs((hist.reentry_utc - parse_utc(params["paper_reentry_utc"])).total_seconds()) < 3 * 3600  # daily grid
    assert np.all(np.diff(hist.a_m) < 0)                    # drag only lowers the orbit


def test_orbit_averaged_dynamic_pressure_matches_quadrature(params):
    a, e = 6378.137e3 + 420e3, 0.012
    rho0, K0 = P._rho0_K0(a, e, params)
    mu = params["earth_mu_km3_s2"] * 1e9
    f = np.linspace(0, 2 * np.pi, 20001)[:-1]               # trapezoid on a periodic integrand: spectral
    pd = 0.5 * rho0 * np.exp(K0 * np.cos(f)) * mu * (1 + 2 * e * np.cos(f) + e * e) / (a * (1 - e * e))
    assert scenarios.orbit_averaged_dynamic_pressure_Pa(a, e, params) == pytest.approx(pd.mean(), rel=1e-12)


def test_psi_star_at_node_is_eq14_amplitude_to_first_order(params):
    exact = scenarios.psi_star_at_ascending_node_rad(350.0, params)
    eq14 = P.psi_star_circular_rad(350.0, params)
    # first order in the wind/velocity ratio (~0.08): the exact angle differs at second order, < 3%
    assert exact > 0 and exact == pytest.approx(eq14, rel=0.03)


def test_singularity_falls_in_the_seeds_window(params):
    ctx = seed_table.Context(params)
    when, a, e = ctx.singularity
    row = next(r for r in seed_table.load_seed_numbers() if r["key"] == "singularity_date")
    assert seed_table.verdict(row["seed"], when, row["tolerance"])
    # at the zero the orbit-averaged aero pitch stiffness balances the gravity-gradient one (Eq. 23)
    assert P.eq23_denominator(a, e, ctx.mission_params) == pytest.approx(0.0, abs=1e-3 * 6 * 280 / a ** 2)


def test_closed_form_follows_the_nonlinear_simulation_over_the_first_orbit(params):
    r = rollyaw_sim.compare_closed_form(params, days=0.15)
    row = next(x for x in seed_table.load_seed_numbers() if x["key"] == "closed_form_vs_nonlinear_deg")
    for key, rms in r["rms_first_orbit_deg"].items():
        assert rms <= row["tolerance"]["value"], key
    # and the trace really moves: the pitch axis leaves NON by more than the tolerance
    tr = next(iter(r["traces"].values()))
    assert np.degrees(np.hypot(tr["alpha_sim"], tr["delta_sim"])).max() > 2 * row["tolerance"]["value"]
