"""The reported intervals' noise bootstrap against a Monte Carlo of the estimator over independent flights.

Truth: the sampling distribution of the diagnoser's estimate of a gyro bias, from flights of the same truth that
differ only in their noise realizations (``generate_flight`` with other seeds, at the model's own numerical
resolution and without gaps, as the replicates are made). Each flight is fitted as the bootstrap fits its
replicates: the arcs restarted from the flight's own estimated states, one Gauss-Newton step from the truth. The
bootstrap, run on one of those flights at the truth, must give that distribution's mean (the estimator's bias)
and spread within their sampling errors.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from magsat_ros.diagnosis.effects import load_effects, load_settings, nominal_params
from magsat_ros.diagnosis.flight import flight_settings, generate_flight
from magsat_ros.diagnosis.linear import build_system, fit_noise_models, general_residuals
from magsat_ros.diagnosis.model import DiagnosisConfig, Diagnoser, Theta
from magsat_ros.diagnosis.refit import noise_bootstrap

LIB = load_effects()
TRUTH = {"gyro_bias_deg_s": 0.002}          # deg/s; 1/3 of the prior's upper edge
DAYS = 0.45


def _diagnoser(seed: int, n_rep: int) -> Diagnoser:
    model = nominal_params()
    st = {**flight_settings(), "gaps_per_day": 0.0, "dynamics_substeps": int(model["dynamics_substeps"]),
          "magnetic_table_step_s": float(model["magnetic_table_step_s"])}
    fd, _ = generate_flight(TRUTH, DAYS, seed=seed, settings=st)
    cfg = DiagnosisConfig.from_mapping({**load_settings(), "interval_noise_replicates": n_rep},
                                       effects=("gyro_bias",), train_days=DAYS, max_fit_arcs=3)
    return Diagnoser(fd, model, LIB, cfg)


def _one_step(d: Diagnoser, theta: Theta) -> tuple[float, list]:
    """The estimate's deviation from theta (one Gauss-Newton step) and the flight's noise models."""
    runs = d.run_all(d.train, theta, ["gyro_bias_deg_s"], "fit")
    arcs, labels, _, _ = d.make_arcs(d.train, runs, d.fit_idx, ["gyro_bias_deg_s"], struct=False)
    ar = fit_noise_models(general_residuals(arcs))
    return float(build_system(arcs, ar, labels).fit([0]).beta[0]), ar


def test_noise_bootstrap_matches_a_monte_carlo_over_flights():
    theta = Theta(values=dict(TRUTH))
    mc = [_one_step(_diagnoser(100 + k, 2), theta)[0] for k in range(10)]
    d = _diagnoser(100, 12)
    _, ar = _one_step(d, theta)
    boot = noise_bootstrap(d, theta, ["gyro_bias"], ar)["gyro_bias"]
    b_mean, b_sd, n_b = float(boot["bias"][0]), float(boot["sd"][0]), int(boot["n"][0])
    m_mean, m_sd = float(np.mean(mc)), float(np.std(mc, ddof=1))
    # means: two independent samples, 99.9% two-sided on their difference
    se = math.hypot(b_sd / math.sqrt(n_b), m_sd / math.sqrt(len(mc)))
    assert abs(b_mean - m_mean) < 3.3 * se, (b_mean, m_mean, se)
    # spreads: F test of the variance ratio at 99.9% two-sided
    f = (b_sd / m_sd) ** 2
    lo, hi = stats.f.ppf([0.0005, 0.9995], n_b - 1, len(mc) - 1)
    assert lo < f < hi, (b_sd, m_sd)


def test_run_nominal_from_the_arcs_own_state_is_the_expected_value_run():
    """One arc from several initial states in one batch: each member equals the arc's own nominal run."""
    d = _diagnoser(7, 2)
    theta = Theta(values=dict(TRUTH))
    plan = d.train[1]
    one = d.run_arc(plan, theta, [], nuisance=False).nominal
    both = d.run_nominal([plan, plan], theta)
    np.testing.assert_array_equal(both[0], one)
    np.testing.assert_array_equal(both[1], one)
