"""The closed-loop observables against independent truths: the slow-motion measurement recovers the period, centre
and sense of constructed traces and of the seed's closed-form roll/yaw solution (Eqs. 29-30); the engine's closed
loop agrees with the linearized closed forms (Eqs. 36-37) to first order; a batch member equals the same set flown
alone; and a truth whose trim point and period are measured in the closed loop is recovered by the closed-loop fit."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
import yaml

from magsat_ros.core.params import load_params
from magsat_ros.paper import equations as paper
from magsat_ros.paper import scenarios as S
from magsat_ros.reconcile import analysis
from magsat_ros.reconcile.closed_loop import closed_loop_observables, closed_loop_values, slow_motion
from magsat_ros.reconcile.model import ReconcileModel
from magsat_ros.reconcile.observations import load_observations
from magsat_ros.reconcile.parameters import apply, library_parameters, select_parameters

DATE = "1980-01-22"
TRUTH = {"atmosphere_density_scale": 1.3, "inertia_Ixz_kg_m2": -1.2, "aero_boom_root_offset_m": 1.0}


@pytest.fixture(scope="module")
def base():
    return load_params().replace(reconcile_profile_points=5, reconcile_starts=0, reconcile_profile_max_nfev=40,
                                 reconcile_closed_loop_days=5.0)   # three slow cycles of the truth below (run time)


@pytest.fixture(scope="module")
def shared(base, tmp_path_factory):
    p = tmp_path_factory.mktemp("obs") / "seed.yaml"
    p.write_text(yaml.safe_dump({"observations": [
        {"name": "x", "observable": "trim_point_deg", "value": 5, "unit": "deg",
         "uncertainty": {"kind": "about"}, "epoch": DATE}]}), encoding="utf-8")
    return ReconcileModel(base, library_parameters(base), load_observations(p, base))


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_slow_motion_recovers_a_constructed_ellipse(sense):
    # an ellipse about (0.4, 4.2) deg with a 2.7-day period, orbital loops of 0.3 deg at 94.6 min and noise
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 9.0 * 86400.0, 30.0)
    P, Po = 2.7 * 86400.0, 94.6 * 60.0
    w = sense * 2 * math.pi * t / P
    ra = 0.4 + 1.5 * np.cos(w) + 0.3 * np.cos(2 * math.pi * t / Po) + 0.01 * rng.standard_normal(t.size)
    de = 4.2 + 0.9 * np.sin(w) + 0.3 * np.sin(2 * math.pi * t / Po) + 0.01 * rng.standard_normal(t.size)
    m = slow_motion(t, np.radians(ra), np.radians(de), Po)
    assert m["long_period_days"] == pytest.approx(2.7, rel=0.01)
    assert m["trim_point_deg"] == pytest.approx(4.2, abs=0.03)
    assert m["centre_ra_deg"] == pytest.approx(0.4, abs=0.05)
    assert m["cycles"] == 3
    assert m["sense"] == ("counterclockwise" if sense > 0 else "clockwise")


def test_slow_motion_of_the_seed_closed_form_gives_its_period_and_centre(base):
    # the seed's closed-form solution of the linear roll/yaw equations (Eqs. 29-30) about its own trim point
    c = S.rollyaw_conditions(base, 6.8e6, 0.0, 6.0)
    t = np.arange(0.0, 3.5 * c.long_period_s, 60.0)
    al, de = paper.rollyaw_closed_form_seed(t, c, 0.0, 0.0)
    m = slow_motion(t, al, de, 2 * math.pi / c.w0)
    assert m["long_period_days"] == pytest.approx(c.long_period_s / 86400.0, rel=0.01)
    assert m["trim_point_deg"] == pytest.approx(math.degrees(c.delta_f), abs=0.02 * abs(math.degrees(c.delta_f)))


def test_slow_motion_refuses_a_trace_shorter_than_an_orbit():
    t = np.arange(0.0, 3000.0, 10.0)
    with pytest.raises(Exception, match="shorter than one orbit"):
        slow_motion(t, np.zeros(t.size), np.zeros(t.size), 5600.0)


def test_closed_loop_agrees_with_the_closed_forms_to_first_order_and_a_member_equals_its_run_alone(shared, base):
    when = S.utc(DATE)
    nominal = shared.mission_params(base)
    thin = shared.mission_params(base.replace(atmosphere_density_scale=0.6))
    both = closed_loop_observables([nominal, thin], shared.history, when, 6.0)
    alone = closed_loop_observables([thin], shared.history, when, 6.0)[0]
    for k in ("trim_point_deg", "long_period_days"):
        assert both[1][k] == alone[k]                     # members do not interact
    for r, p in zip(both, (nominal, thin)):
        # Eqs. 36-37 linearize the motion on a circular orbit at the orbit-averaged dynamic pressure: the engine's
        # elliptic closed loop agrees to first order (within 5 % in period, half a degree in the trim point)
        assert r["long_period_days"] == pytest.approx(shared.observable("long_motion_period_days", p, when, {}),
                                                      rel=0.05)
        assert r["trim_point_deg"] == pytest.approx(shared.observable("trim_point_deg", p, when, {}), abs=0.5)
        assert r["sense"] == "counterclockwise"           # the seed: the slow motion is counterclockwise
    # thinner air, slower motion (the period scales as 1 / P_d to first order)
    assert both[1]["long_period_days"] > 1.4 * both[0]["long_period_days"]


def test_a_truth_measured_in_the_closed_loop_is_recovered_by_the_closed_loop_fit(shared, base, tmp_path):
    chosen = select_parameters(library_parameters(base), list(TRUTH))
    m = shared.restricted(chosen)
    x = np.array([TRUTH[q.name] for q in chosen])
    p = m.mission_params(apply(base, chosen, x))
    when = S.utc(DATE)
    specs = [("trim", "trim_boom_length_m", "m", DATE), ("theta_jan", "theta_e_deg", "deg", DATE),
             ("theta_apr", "theta_e_deg", "deg", "1980-04-20"), ("theta_dec", "theta_e_deg", "deg", "1979-12-16")]
    obs = []
    for name, observable, unit, date in specs:
        v = m.observable(observable, p, S.utc(date), {})
        obs.append({"name": name, "observable": observable, "unit": unit, "value": float(v),
                    "uncertainty": {"kind": "about", "sigma": max(0.01 * abs(v), 0.01)}, "epoch": date})
    flown = closed_loop_observables([p], m.history, when, float(base["reconcile_closed_loop_days"]))[0]
    obs.append({"name": "period", "observable": "long_motion_period_days", "unit": "d",
                "value": float(flown["long_period_days"]), "uncertainty": {"kind": "about", "sigma": 0.02},
                "epoch": DATE})
    obs.append({"name": "trim_point", "observable": "trim_point_deg", "unit": "deg",
                "value": float(flown["trim_point_deg"]), "uncertainty": {"kind": "about", "sigma": 0.02},
                "epoch": DATE})
    f = tmp_path / "closed_loop_truth.yaml"
    f.write_text(yaml.safe_dump({"observations": obs}), encoding="utf-8")
    o = load_observations(f, base)
    rep = analysis._run(base, o, chosen, False, False, lambda _m: None, time.perf_counter(), shared, closed_loop=True)
    cl = rep["closed_loop"]
    assert cl["converged"]
    best = {q["name"]: q for q in rep["parameters"]}
    for k, truth in TRUTH.items():
        lo, hi = best[k]["prior"]
        assert best[k]["best"] == pytest.approx(truth, abs=0.03 * (hi - lo)), k
    # at the reconciled point the closed loop itself meets the closed-loop observations within their sigma
    got = cl["sets"][0]["observations"]
    for name in ("period", "trim_point"):
        assert abs(got[name]["closed_loop_residual"]) < 1.0, (name, got[name])
    # the closed forms alone would miss the trim point measured in the loop by the closed-loop correction
    assert abs(cl["corrections"]["trim_point"]) > 0.05
    again = closed_loop_values(shared.restricted(chosen, o), [np.array([best[q.name]["best"] for q in chosen])],
                               float(base["reconcile_closed_loop_days"]))[0]
    assert again["trim_point"]["value"] == pytest.approx(got["trim_point"]["closed_loop"], abs=1e-9)
