"""The diagnoser's signatures: the gyro-bias / IR-pitch-bias degeneracy and the sensor channels that break it.

Truth: superposition in the linear pitch loop (core/flight_logic.py: torque = Iyy (-wn^2 (pitch_IR - bias_cmd)
- 2 zeta wn (gyro + w0 cos roll))): an IR pitch bias b and a gyro bias b wn / (2 zeta) give the same true pitch at
every instant, so on attitude, wheel and coil data alone their signatures are collinear (canonical correlation
~1). The IR-minus-definitive channel holds the IR bias and nothing of the gyro bias (the attitude both sensor and
definitive attitude see cancels), the gyro channel the reverse: with them the two are far from collinear.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from magsat_ros.diagnosis.attribution import canonical_correlation
from magsat_ros.diagnosis.effects import load_effects, load_settings, nominal_params
from magsat_ros.diagnosis.flight import generate_flight
from magsat_ros.diagnosis.linear import build_system, fit_noise_models, general_residuals
from magsat_ros.diagnosis.pipeline import DiagnosisConfig, Diagnoser, Theta

LIB = load_effects()


@pytest.fixture(scope="module")
def flight():
    fd, _ = generate_flight({}, 0.45, seed=21)
    return fd


def _rho(fd):
    cfg = DiagnosisConfig.from_mapping(load_settings(), effects=("gyro_bias", "ir_pitch_bias"), train_days=0.45,
                                       max_fit_arcs=3)
    d = Diagnoser(fd, nominal_params(), LIB, cfg)
    pids = [p for _, p in d.param_ids()]
    runs = d.run_all(d.train, Theta(), pids, "signatures")
    arcs, labels, groups, _ = d.make_arcs(d.train, runs, d.fit_idx, pids, struct=False)
    sysA = build_system(arcs, fit_noise_models(general_residuals(arcs)), labels)
    return canonical_correlation(sysA, groups["gyro_bias"], groups["ir_pitch_bias"]), d.fit_names


def test_sensor_channels_separate_gyro_bias_from_ir_pitch_bias(flight):
    no_sensors = dataclasses.replace(flight, ir_t_s=np.zeros(0), ir_roll_pitch_rad=np.zeros((0, 2)),
                                     gyro_t_s=np.zeros(0), gyro_rate_rad_s=np.zeros(0))
    rho0, names0 = _rho(no_sensors)
    rho1, names1 = _rho(flight)
    assert "ir_pitch_minus_def_deg" not in names0 and "gyro_minus_def_deg_s" in names1
    assert rho0 > 0.99                                  # degenerate on attitude + wheel data (superposition)
    assert rho1 < 0.9                                   # separated by the sensors' own telemetry
