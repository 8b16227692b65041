"""simulate(initial_x=...): an explicit per-member initial state.

Independent truth: the state the simulator builds from Params (``plant.initial_state``) handed back through
``initial_x`` must give a bit-identical run (same arithmetic, same order), and a state that differs shows up at
t = 0 of the record exactly as given.
"""
from __future__ import annotations

import numpy as np
import pytest

from magsat_ros.core.errors import ParameterError
from magsat_ros.core.params import load_params
from magsat_ros.sim import simulate
from magsat_ros.sim.plant import EnvironmentChunks, initial_state

DAYS = 0.02


def _params_states(p, overrides):
    row0 = EnvironmentChunks(p).chunk(0)[0].copy()
    out = []
    for i in range(2):
        pi = p.replace(**{k: float(v[i]) for k, v in overrides.items()})
        out.append(initial_state(pi, None, row0))
    return np.stack(out)


def test_initial_x_from_params_is_bit_identical() -> None:
    p = load_params()
    ov = {"initial_roll_deg": np.array([0.5, -1.0]), "atmosphere_density_scale": np.array([1.0, 1.5])}
    ref = simulate(p, DAYS, seeds=[3, 4], member_overrides=ov, record_every=5)
    x0 = _params_states(p, ov)
    got = simulate(p, DAYS, seeds=[3, 4], member_overrides=ov, record_every=5, initial_x=x0)
    for name in ("q_BN", "omega_BN_B_rad_s", "h_wheel_Nms", "euler_BO_rad", "meas", "act", "final_x"):
        assert np.array_equal(getattr(ref, name), getattr(got, name)), name
    assert np.array_equal(ref.wheel_speed_rpm, got.wheel_speed_rpm)


def test_initial_x_is_the_recorded_state_at_t0() -> None:
    p = load_params()
    x0 = _params_states(p, {"initial_roll_deg": np.array([0.0, 0.0])})
    x0[1, 4] += 1e-4                      # a body-rate error the params cannot express
    res = simulate(p, DAYS, seeds=[0, 0], record_every=5, initial_x=x0)
    assert np.array_equal(res.q_BN[:, 0], x0[:, 0:4])
    assert np.array_equal(res.omega_BN_B_rad_s[:, 0], x0[:, 4:7])
    assert np.array_equal(res.h_wheel_Nms[:, 0], x0[:, 7])
    assert not np.array_equal(res.final_x[0], res.final_x[1])


def test_initial_x_shape_checked() -> None:
    p = load_params()
    with pytest.raises(ParameterError, match="initial_x"):
        simulate(p, DAYS, seeds=[0, 0], initial_x=np.zeros((3, 9)))


def test_reused_environment_is_bit_identical() -> None:
    """simulate(environment=EnvironmentChunks(params)) reused over two calls equals building it per call."""
    p = load_params()
    ov = {"atmosphere_density_scale": np.array([1.0, 1.3])}
    ref = simulate(p, DAYS, seeds=[5, 6], member_overrides=ov, record_every=5)
    env = EnvironmentChunks(p)
    for _ in range(2):
        got = simulate(p, DAYS, seeds=[5, 6], member_overrides=ov, record_every=5, environment=env)
        for name in ("q_BN", "omega_BN_B_rad_s", "h_wheel_Nms", "meas", "act", "final_x"):
            assert np.array_equal(getattr(ref, name), getattr(got, name)), name
        for k in ref.env:
            assert np.array_equal(ref.env[k], got.env[k]), k
    with pytest.raises(ParameterError, match="environment"):
        simulate(p, DAYS, environment=EnvironmentChunks(p.replace(epoch_utc="1979-11-01T00:00:00")))
