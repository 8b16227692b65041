"""The reconciliation against independent truths: observations made from a known parameter truth with the same
observable functions are recovered within the stated intervals; two observations that need different values of
the only free parameter are named as the conflicting pair; the mission replay depends on the density scale only
through density scale x Cd A/m (the scaling of the drag equations, checked on the integrator)."""
from __future__ import annotations

import time
from datetime import timedelta

import numpy as np
import pytest
import yaml

from magsat_ros.core import orbit
from magsat_ros.core.params import load_params
from magsat_ros.reconcile import analysis
from magsat_ros.reconcile.model import ReconcileModel
from magsat_ros.reconcile.observations import load_observations
from magsat_ros.reconcile.parameters import apply, library_parameters, select_parameters

TRUTH = {"atmosphere_density_scale": 1.3, "inertia_Ixz_kg_m2": -1.2, "aero_boom_root_offset_m": 1.0}


@pytest.fixture(scope="module")
def base():
    # the fit's own settings kept small (run time); none of them touches the orbit decay
    return load_params().replace(reconcile_profile_points=5, reconcile_starts=0, reconcile_profile_max_nfev=40)


@pytest.fixture(scope="module")
def shared(base, tmp_path_factory):
    p = tmp_path_factory.mktemp("obs") / "seed.yaml"
    p.write_text(yaml.safe_dump({"observations": [
        {"name": "x", "observable": "trim_boom_length_m", "value": 4.7, "unit": "m",
         "uncertainty": {"kind": "about"}, "epoch": "1980-01-22"}]}), encoding="utf-8")
    m = ReconcileModel(base, [], load_observations(p, base))
    assert m.history.lifetime_days > 0          # the calibrated replay, computed once for the module
    return m


def _truth_observations(shared, base, tmp_path):
    """Observations at the truth's model values (the same observable functions), with small stated sigmas."""
    chosen = select_parameters(library_parameters(base), list(TRUTH))
    x = [TRUTH[q.name] for q in chosen]
    specs = [("trim", "trim_boom_length_m", "m", "1980-01-22"), ("period", "long_motion_period_days", "d", "1980-01-22"),
             ("theta_jan", "theta_e_deg", "deg", "1980-01-22"), ("theta_apr", "theta_e_deg", "deg", "1980-04-20"),
             ("theta_dec", "theta_e_deg", "deg", "1979-12-16")]
    m = shared.restricted(chosen)
    p = m.mission_params(apply(base, chosen, x))
    obs = []
    for name, observable, unit, date in specs:
        v = m.observable(observable, p, m.obs.mission_start.replace(year=int(date[:4]), month=int(date[5:7]),
                                                                     day=int(date[8:])), {})
        obs.append({"name": name, "observable": observable, "unit": unit, "value": float(v),
                    "uncertainty": {"kind": "about", "sigma": max(0.01 * abs(v), 0.01)}, "epoch": date})
    sday = m.observable("singularity_date", p, m.obs.mission_start, {})
    when = m.obs.mission_start + timedelta(days=sday)
    obs.append({"name": "singularity", "observable": "singularity_date", "unit": "date",
                "value": [f"{when - timedelta(days=1):%Y-%m-%d}", f"{when + timedelta(days=1):%Y-%m-%d}"],
                "uncertainty": {"kind": "interval", "edge": 0.5}, "epoch": f"{when:%Y-%m-%d}"})
    f = tmp_path / "truth.yaml"
    f.write_text(yaml.safe_dump({"observations": obs}), encoding="utf-8")
    return load_observations(f, base), chosen


def test_synthetic_truth_is_recovered_within_its_intervals(shared, base, tmp_path):
    obs, chosen = _truth_observations(shared, base, tmp_path)
    rep = analysis._run(base, obs, chosen, True, False, lambda _m: None, time.perf_counter(), shared)
    assert rep["explained"] and rep["chi2_best"] < 0.1
    best = {p["name"]: p for p in rep["parameters"]}
    prof = {p["name"]: p for p in rep["profiles"]}
    for k, truth in TRUTH.items():
        lo, hi = best[k]["prior"]
        assert best[k]["best"] == pytest.approx(truth, abs=0.02 * (hi - lo)), k
        iv = prof[k]["interval"]
        assert iv is not None and iv[0] - 0.01 * (hi - lo) <= truth <= iv[1] + 0.01 * (hi - lo), (k, iv)
    # the trim length moves by -1 m per metre of root offset (L_eff = L + offset), so across the prior's width the
    # residual moves by -width / sigma; the density scale and Ixz do not move it (P_d cancels in Eqs. 8-9)
    s = rep["sensitivity"]
    J = np.array(s["d_residual_per_prior_width"])
    row = s["rows"].index("trim")
    o = next(o for o in obs.observations if o.name == "trim")
    lo, hi = best["aero_boom_root_offset_m"]["prior"]
    assert J[row, s["columns"].index("aero_boom_root_offset_m")] == pytest.approx(-(hi - lo) / o.sigma, rel=1e-4)
    assert abs(J[row, s["columns"].index("atmosphere_density_scale")]) < 1e-6


def test_two_observations_needing_different_density_are_the_conflicting_pair(shared, base, tmp_path):
    chosen = select_parameters(library_parameters(base), ["density_scale"])
    m = shared.restricted(chosen)
    lowd = m.mission_params(apply(base, chosen, [0.6]))
    highd = m.mission_params(apply(base, chosen, [1.8]))
    period = m.observable("long_motion_period_days", lowd, m.obs.mission_start.replace(year=1980, month=1, day=22), {})
    sday = m.observable("singularity_date", highd, m.obs.mission_start, {})
    when = m.obs.mission_start + timedelta(days=sday)
    f = tmp_path / "conflict.yaml"
    f.write_text(yaml.safe_dump({"observations": [
        {"name": "period", "observable": "long_motion_period_days", "unit": "d", "value": float(period),
         "uncertainty": {"kind": "about", "sigma": 0.02}, "epoch": "1980-01-22"},
        {"name": "singularity", "observable": "singularity_date", "unit": "date",
         "value": [f"{when - timedelta(days=1):%Y-%m-%d}", f"{when + timedelta(days=1):%Y-%m-%d}"],
         "uncertainty": {"kind": "interval", "edge": 0.5}, "epoch": f"{when:%Y-%m-%d}"}]}), encoding="utf-8")
    rep = analysis._run(base, load_observations(f, base), chosen, False, True, lambda _m: None, time.perf_counter(),
                        shared)
    assert not rep["explained"]
    c = rep["conflicts"]
    assert c["alone"]["period"]["explained"] and c["alone"]["singularity"]["explained"]
    assert c["conflicting_pairs"] == [["period", "singularity"]]
    v = {d["observation"]: d for d in rep["verdicts"]}
    assert any(d["verdict"] == "not explained by the library" for d in v.values())
    bad = [d for d in v.values() if d["verdict"] != "explained"]
    assert bad and all("conflicts with" in d["why"] for d in bad)


def test_replay_depends_on_density_only_through_its_product_with_cd_a_over_m():
    p = load_params()
    b = 0.0125
    r1 = orbit.mission_replay(p.replace(orbit_cd_area_over_mass_m2_kg=b), sample_step_days=10.0)
    r2 = orbit.mission_replay(p.replace(orbit_cd_area_over_mass_m2_kg=b / 0.7, atmosphere_density_scale=0.7),
                              sample_step_days=10.0)
    assert r2.lifetime_days == pytest.approx(r1.lifetime_days, abs=1e-6)
    assert np.allclose(r1.history.a_m, r2.history.a_m, rtol=1e-9, atol=1e-3)


def test_decay_calibration_at_a_low_density_scale_keeps_the_product():
    from magsat_ros.paper.scenarios import calibrated_decay_params

    p = load_params()
    one, _ = calibrated_decay_params(p)
    low, miss_h = calibrated_decay_params(p.replace(atmosphere_density_scale=0.435))
    assert low["orbit_cd_area_over_mass_m2_kg"] * 0.435 == pytest.approx(one["orbit_cd_area_over_mass_m2_kg"], rel=1e-12)
    assert miss_h < 1.0
