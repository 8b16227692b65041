"""Closed-loop facts of the headless simulator (plant + sensors + flight logic)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core.params import load_params
from magsat_ros.sim import simulate

D = 180.0 / math.pi


def _settled(res, t_from: float) -> np.ndarray:
    m = (res.t_s >= t_from) & np.isfinite(res.meas[0, :, 0])
    return (res.euler_BO_rad[0, m, 2] - res.pitch_bias_cmd_rad[0, m]) * D


def test_pitch_loop_holds_commanded_bias() -> None:
    """A 5 deg pitch-bias command is acquired and held.

    Closed-loop poles (PD, w_n = 0.02 rad/s, zeta = 1.5): slowest time constant 1/(w_n (zeta - sqrt(zeta^2-1)))
    = 131 s, so 5 time constants after the command the error must be small. Bounds:
    - aero off (gravity gradient + coils only, roll/yaw stay < 1 deg): the 5 deg bias makes the wheel absorb
      the GG pitch torque, so dumps run; a dump torque <= 20 A m^2 x 30 uT = 6e-4 N m against the loop
      stiffness I_yy w_n^2 = 0.121 N m/rad gives <= 0.28 deg: |theta - bias| < 0.3 deg;
    - nominal (seed aero at 4.7 m drives yaw to ~15 deg and roll to ~22 deg in half a day; yaw is not
      sensed, so the pitch-rate estimate gyro + w0 cos(phi) misses w0 cos(phi) (1 - cos psi) (~3 % of w0,
      ~0.3 deg) and the nutation term sin(phi) psi'; dump torques add ~0.3 deg): |theta - bias| < 2.5 deg
      and the mean within 0.6 deg (measured 1.8 deg and -0.24 deg).
    """
    p = load_params()
    cmd = [(1000.0, "pitch_bias_deg", 5.0)]
    quiet = simulate(p.replace(aero_enabled=False), 0.1, seeds=[3], record_every=5, commands=cmd)
    assert quiet.command_verdicts[0]["accepted"]
    assert np.max(np.abs(_settled(quiet, 1000.0 + 8 * 131.0))) < 0.3
    nominal = simulate(p, 0.5, seeds=[3], record_every=10, commands=cmd)
    e = _settled(nominal, 1000.0 + 5 * 131.0)
    assert np.max(np.abs(e)) < 2.5
    assert abs(np.mean(e)) < 0.6


def test_dump_starts_out_of_band_and_ends_inside_stop_band() -> None:
    """Wheel started at 1700 rpm (band 1500 +- 150): a dump is active from the first step and ends with the
    wheel inside dump_stop_fraction * band of nominal; it does not restart while the wheel is in band."""
    p = load_params()
    res = simulate(p, 0.05, seeds=[4], record_every=1, member_overrides={"wheel_speed_initial_rpm": [1700.0]})
    da = res.dump_active[0]
    assert da[0]
    ends = np.flatnonzero(da[:-2] & ~da[1:-1])
    assert ends.size >= 1
    k_end = ends[0] + 1
    tach = res.meas[0, k_end, 3]
    assert abs(tach - 1500.0) < p["dump_stop_fraction"] * p["dump_band_rpm"]
    assert res.counts["dump_starts"][0] == 1
    # the wheel speed really came down (the dump torque is external, not a relabelling)
    assert res.wheel_speed_rpm[0, k_end] < 1700.0 - 100.0


def test_refused_ground_command_changes_nothing() -> None:
    """An out-of-range pitch bias (limits [-20, 20] deg) is refused and the run equals one without it."""
    p = load_params()
    a = simulate(p, 0.01, seeds=[5], record_every=1, commands=[(100.0, "pitch_bias_deg", 45.0),
                                                                (200.0, "fsw_mode", "safe"),
                                                                (300.0, "boom_length_m", 12.5)])
    b = simulate(p, 0.01, seeds=[5], record_every=1)
    assert [v["accepted"] for v in a.command_verdicts] == [False, False, False]
    assert "pitch_bias_deg" in a.command_verdicts[0]["reason"] and "[-20.0, 20.0]" in a.command_verdicts[0]["reason"]
    assert np.array_equal(a.q_BN, b.q_BN)
    assert np.array_equal(a.fsw_state, b.fsw_state)


def test_boom_command_moves_boom_at_configured_rate() -> None:
    p = load_params()
    res = simulate(p, 0.01, seeds=[6], record_every=10, commands=[(0.0, "boom_length_m", 5.5)])
    rate = p["trim_boom_rate_m_s"]
    expected = np.minimum(5.5, 4.7 + rate * res.t_s)
    np.testing.assert_allclose(res.boom_length_m[0], expected, atol=1e-12)


def test_standby_leaves_wheel_and_coils_idle() -> None:
    p = load_params().replace(fsw_mode="standby")
    res = simulate(p, 0.01, seeds=[7], record_every=1, member_overrides={"wheel_speed_initial_rpm": [1800.0]})
    ok = np.isfinite(res.act[0, :, 0])
    assert np.all(res.act[0, ok, 0:4] == 0.0)
    assert not res.dump_active.any()


def test_bad_simulate_arguments_name_the_problem() -> None:
    from magsat_ros.core.errors import ParameterError

    p = load_params()
    with pytest.raises(ParameterError, match="days"):
        simulate(p, -1.0)
    with pytest.raises(ParameterError, match="inertia_Ixx_kg_m2"):
        simulate(p, 0.01, seeds=[1, 2], member_overrides={"inertia_Ixx_kg_m2": [20.0, 1e6]})
    with pytest.raises(ParameterError, match="unknown parameter"):
        simulate(p, 0.01, member_overrides={"no_such_key": [1.0]})
