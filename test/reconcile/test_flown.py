"""The flown comparison against independent paths: the model file and command it writes make `magsat flight`
reproduce its flight bit for bit (the user's path), and the slow motion measured from the flown telemetry (the
definitive attitude with its noise and gaps, RA/Dec from the model's ephemeris) agrees with the batched closed loop's
own pitch-axis output for the same model (the flight logic's coil bound of 10 deg is not reached)."""
from __future__ import annotations

import shlex

import numpy as np
import pytest
import yaml

from magsat_ros.cli.main import main
from magsat_ros.core.params import load_params
from magsat_ros.diagnosis.bagio import read_flight_bag
from magsat_ros.paper import scenarios as S
from magsat_ros.reconcile.closed_loop import closed_loop_observables
from magsat_ros.reconcile.flown import flown_comparison
from magsat_ros.reconcile.model import ReconcileModel
from magsat_ros.reconcile.observations import load_observations

DATE = "1980-01-22"


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    base = load_params()
    p = tmp_path_factory.mktemp("obs") / "seed.yaml"
    p.write_text(yaml.safe_dump({"observations": [
        {"name": "x", "observable": "trim_point_deg", "value": 5, "unit": "deg",
         "uncertainty": {"kind": "about"}, "epoch": DATE}]}), encoding="utf-8")
    return ReconcileModel(base, [], load_observations(p, base))


def test_the_written_model_file_and_command_reproduce_the_flight(model, tmp_path, monkeypatch):
    out = flown_comparison({"nominal": model.mission_params(model.base)}, model.history, DATE, 0.3, 5, tmp_path)
    f = out["flights"]["nominal"]
    argv = shlex.split(f["command"])
    assert argv[:2] == ["magsat", "flight"]
    again = tmp_path / "again_flight"
    argv[argv.index("-o") + 1] = str(again)
    monkeypatch.chdir(tmp_path)
    assert main(argv[1:]) == 0
    a, b = read_flight_bag(f["bag"]), read_flight_bag(again)
    assert np.array_equal(a.t_s, b.t_s) and np.array_equal(a.q_BN, b.q_BN)
    assert np.array_equal(a.wheel_speed_rpm, b.wheel_speed_rpm)


def test_the_flown_slow_motion_agrees_with_the_batched_closed_loop(model):
    days = 4.0
    p = model.mission_params(model.base)
    flown = flown_comparison({"nominal": p}, model.history, DATE, days, 3, None)["flights"]["nominal"]
    loop = closed_loop_observables([p], model.history, S.utc(DATE), days)[0]
    # the same spacecraft and orbit; the flight adds the full flight logic (coils bounded at 10 deg), a finer
    # numerical resolution, telemetry noise and gaps
    assert flown["cycles"] >= 2 and flown["sense"] == loop["sense"] == "counterclockwise"
    assert flown["long_period_days"] == pytest.approx(loop["long_period_days"], rel=0.03)
    assert flown["trim_point_deg"] == pytest.approx(loop["trim_point_deg"], abs=0.15)
    assert flown["boom_length_m"] == pytest.approx(loop["boom_length_m"], abs=1e-3)


def test_observations_made_with_magsat_flight_recover_their_truth_in_the_closed_loop_fit(model, tmp_path):
    """The synthetic check: a known truth flown with `magsat flight`; its trim point and slow period measured
    from the flown telemetry, the trim length and the equilibrium pitch from the truth's model (the quantities the
    flight's boom survey and pitch-bias history give); `magsat reconcile --closed-loop` recovers the truth inside its
    profile intervals. The flown values' sigmas are the flown-vs-closed-loop agreement (0.15 deg, 3%)."""
    import time

    from magsat_ros.reconcile import analysis
    from magsat_ros.reconcile.parameters import apply, library_parameters, select_parameters

    truth = {"atmosphere_density_scale": 1.3, "inertia_Ixz_kg_m2": -1.2, "aero_boom_root_offset_m": 1.0}
    base = model.base.replace(reconcile_profile_points=5, reconcile_starts=0, reconcile_profile_max_nfev=40,
                              reconcile_closed_loop_days=5.0)   # three slow cycles of this truth (run time)
    chosen = select_parameters(library_parameters(base), list(truth))
    m = model.restricted(chosen, base=base)
    p = m.mission_params(apply(base, chosen, [truth[q.name] for q in chosen]))
    flown = flown_comparison({"truth": p}, m.history, DATE, 5.0, 11, None)["flights"]["truth"]
    obs = [{"name": "period", "observable": "long_motion_period_days", "unit": "d",
            "value": float(flown["long_period_days"]),
            "uncertainty": {"kind": "about", "sigma": 0.03 * float(flown["long_period_days"])}, "epoch": DATE},
           {"name": "trim_point", "observable": "trim_point_deg", "unit": "deg", "value": float(flown["trim_point_deg"]),
            "uncertainty": {"kind": "about", "sigma": 0.15}, "epoch": DATE}]
    for name, observable, unit, date in (("trim", "trim_boom_length_m", "m", DATE),
                                         ("theta_jan", "theta_e_deg", "deg", DATE),
                                         ("theta_apr", "theta_e_deg", "deg", "1980-04-20"),
                                         ("theta_dec", "theta_e_deg", "deg", "1979-12-16")):
        v = m.observable(observable, p, S.utc(date), {})
        obs.append({"name": name, "observable": observable, "unit": unit, "value": float(v),
                    "uncertainty": {"kind": "about", "sigma": max(0.01 * abs(v), 0.01)}, "epoch": date})
    f = tmp_path / "flown_truth.yaml"
    f.write_text(yaml.safe_dump({"observations": obs}), encoding="utf-8")
    o = load_observations(f, base)
    rep = analysis._run(base, o, chosen, True, False, lambda _m: None, time.perf_counter(), model, closed_loop=True)
    assert rep["closed_loop"]["converged"] and rep["explained"]
    best = {q["name"]: q for q in rep["parameters"]}
    prof = {q["name"]: q for q in rep["profiles"]}
    for k, v in truth.items():
        lo, hi = best[k]["prior"]
        iv = prof[k]["interval"]
        assert iv is not None and iv[0] - 0.01 * (hi - lo) <= v <= iv[1] + 0.01 * (hi - lo), (k, iv, best[k]["best"])
