"""The experiment that separates two rival effects (diagnosis/experiment.py, `magsat diagnose --propose-experiment`).

Truths: the ground console's own script parser (nodes/ground.py) and the flight logic's command limits
(config/schema.yaml); the simulator's shared-command path (a member flying its own commands must equal a run
with those commands for everybody); and, for the prediction, flights generated with each hypothesis as the
truth under the proposed plan (sensor noise in the loop, definitive-attitude noise, data gaps), diagnosed
through the diagnoser's own arcs: the realized separation must agree with the predicted one.
"""
from __future__ import annotations


import numpy as np
import pytest

from magsat_ros.cli.main import main
from magsat_ros.core.params import validate_value
from magsat_ros.diagnosis.baseline import COMMAND_KEYS
from magsat_ros.diagnosis.effects import load_effects, load_settings, nominal_params
from magsat_ros.diagnosis.experiment import (Hypothesis, Plan, candidate_plans, design_experiment, format_script,
                                             load_experiment_settings, realized_separation, script_commands)
from magsat_ros.core.ground_commands import parse_script

ROOT = Hypothesis("aero_boom_root_offset", {"aero_boom_root_offset_m": 2.28})
LINEAR = Hypothesis("aero_boom_linear", {"aero_boom_linear_m2": -0.088})


def test_every_candidate_plan_parses_with_the_console_parser_and_is_within_limits():
    m = nominal_params()
    start = {"boom_length_m": 4.7, "rollyaw_error_bound_deg": 10.0}
    plans = candidate_plans(start, [0.0, 17000.0, 34000.0], m, load_experiment_settings())
    assert len(plans) >= 10
    for p in plans:
        text = format_script(p, ["header line"])
        entries = parse_script(text, m)                      # the console's own parser: raises on any bad line
        got = [(t, c.name, c.value) for t, c in entries]
        want = sorted(p.commands, key=lambda c: c[0])
        assert [(t, n) for t, n, _ in got] == [(t, n) for t, n, _ in want]
        for (_, n, v), (_, _, w) in zip(got, want):
            assert v == pytest.approx(w) if not isinstance(w, (bool, str)) else v == w
            validate_value(COMMAND_KEYS[n], v)               # the flight logic's range
            if n == "boom_length_m":
                assert 0.0 <= v <= float(m["trim_boom_length_max_m"])
        assert script_commands(text, m) == [(float(t), n, v) for t, n, v in got]


def test_member_commands_equal_the_shared_command_path():
    from magsat_ros.sim import simulate
    m = nominal_params()
    own = [[(0.0, "boom_length_m", 4.7), (200.0, "pitch_bias_deg", 2.0)], [(0.0, "boom_length_m", 6.0)]]
    both = simulate(m, 0.005, seeds=[3, 3], record_every=10, member_commands=own)
    for b in range(2):
        one = simulate(m, 0.005, seeds=[3], record_every=10, commands=own[b])
        assert np.array_equal(both.q_BN[b], one.q_BN[0])
        assert np.array_equal(both.boom_length_m[b], one.boom_length_m[0])


@pytest.fixture(scope="module")
def trim_case(tmp_path_factory):
    """Flight-like data at one boom length (4.7 m) with a root offset of 2.28 m in the truth: root offset and a
    linear boom term both give a constant yaw torque there (the trim-length ambiguity)."""
    from magsat_ros.diagnosis.flight import flight_settings, generate_flight
    from magsat_ros.diagnosis.pipeline import DiagnosisConfig
    st = {**flight_settings(), "dynamics_substeps": 1}      # the truth at the model's resolution: a lean test
    m = nominal_params()
    fd, _ = generate_flight(dict(ROOT.values), 0.4, None, 2, m, commands=[(0.0, "boom_length_m", 4.7),
                                                                      (0.0, "rollyaw_error_bound_deg", 10.0)],
                            settings=st)
    cfg = DiagnosisConfig.from_mapping(load_settings())
    return m, fd, cfg, st


def test_predicted_separation_agrees_with_the_realized_one(trim_case):
    """Design between a hold and a boom step, then fly the step with each hypothesis as the truth (noisy) and
    measure the separation through the diagnoser's arcs: realized within 25% + 2 noise units of predicted, and the
    step separates far more than doing nothing (at one boom length the pair is collinear)."""
    from magsat_ros.diagnosis.flight import generate_flight
    m, fd, cfg, st = trim_case
    lib = load_effects()
    start = [(0.0, "boom_length_m", 4.7), (0.0, "rollyaw_error_bound_deg", 10.0)]
    step = Plan("boom 4.7 -> 5.2 m", start + [(3 * 3600.0, "boom_length_m", 5.2)])
    des = design_experiment(fd, m, lib, cfg, ROOT, LINEAR, 0.4, dict((n, v) for _, n, v in start),
                            plans=[Plan("hold", list(start)), step])
    best = des["plans"][0]
    assert best.name == step.name
    hold = des["hold"].separation["min"]
    assert best.separation["min"] > 5.0 * max(hold, 1.0) and best.separation["min"] > des["resolves_above"]
    for truth in (ROOT, LINEAR):
        fd2, _ = generate_flight(dict(truth.values), 0.4, des["epoch_utc"], 11, m, commands=best.commands,
                                 settings=st)
        real = realized_separation(fd2, m, lib, cfg, ROOT, LINEAR)
        pred = best.separation["truth_" + truth.name]
        assert real["favours"] == truth.name
        assert abs(abs(real["separation"]) - pred) <= 0.25 * pred + 2.0, (truth.name, real, pred)


@pytest.mark.parametrize("script, needle", [
    ("at 0 boom\n", "script line 1"),
    ("at 0 boom 4.7\nat 600 boom 99\n", "out of range"),
    ("at 0 pitch_bias 45\n", "out of range"),
    ("at ten boom 4.7\n", "not a time"),
    ("at 0 pause\n", "run control"),
])
def test_bad_commands_script_is_one_line_exit_2(script, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plan.txt").write_text(script)
    assert main(["flight", "--days", "0.1", "--commands-script", "plan.txt", "-o", "out_bag"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "out_bag").exists()


@pytest.mark.parametrize("argv, needle", [
    (["diagnose", "no_such_bag", "--propose-experiment"], "no such bag"),
    (["flight", "--commands-script", "missing.txt", "-o", "x"], "cannot read"),
    (["diagnose", "no_such_bag", "--propose-experiment", "--experiment-out", "nodir/plan.txt"], "does not exist"),
    (["diagnose", "no_such_bag", "--propose-experiment", "--experiment-days", "50"], "--experiment-days"),
    (["diagnose", "no_such_bag", "--experiment-check", "missing.txt"], "cannot read"),
])
def test_unreadable_inputs_are_one_line_exit_2(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_no_experiment_when_the_verdict_is_not_ambiguous():
    from types import SimpleNamespace

    from magsat_ros.diagnosis.api import _propose
    from magsat_ros.diagnosis.result import Verdict
    rep = SimpleNamespace(verdict=Verdict("effect superrotation", "single", ["superrotation"]))
    js, text = _propose(rep, None, nominal_params(), load_effects(), None, None, None, None)
    assert js["needed"] is False
    assert text.strip().splitlines() == ["no experiment needed: the verdict (effect superrotation) is not ambiguous"]
