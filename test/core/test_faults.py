"""Fault injection (core/faults.py) against independent truths: m x B with the stuck dipole, the exact bias
step, the flight logic's hold law on a dropout, a jammed boom, a locked wheel conserving H, lost/delayed
commands, and the validation messages."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core.dynamics import (IH, IL, IW, P_AERO, P_GG, P_MAG, P_SRP, angular_momentum_N,
                                      external_torque_B, mats_from_pv)
from magsat_ros.core.faults import FaultError, VectorFaults, load_faults, parse_fault_spec, parse_faults
from magsat_ros.core.flight_logic import FlightLogic, P_IYY, P_WN, P_ZETA
from magsat_ros.core.frames import dcm_from_quat
from magsat_ros.core.params import config_dir, load_params
from magsat_ros.sim import Plant, simulate


def test_validation_names_entry_and_range() -> None:
    with pytest.raises(FaultError, match=r"entry 2: unknown fault 'coil_melt'; valid: .*boom_jam"):
        parse_faults([{"at": 1, "fault": "boom_jam"}, {"at": 2, "fault": "coil_melt"}])
    with pytest.raises(FaultError, match=r"entry 1 \(coil_stuck_on\): dipole_A_m2 = 500 is out of range \[-200.0, 200.0\]"):
        parse_faults([{"at": 1, "fault": "coil_stuck_on", "axis": "x", "dipole_A_m2": 500}])
    with pytest.raises(FaultError, match=r"entry 1 \(boom_jam\): negative duration for = -5"):
        parse_faults([{"at": 1, "for": -5, "fault": "boom_jam"}])
    with pytest.raises(FaultError, match=r"axis = 'w' is not one of \['x', 'y', 'z'\]"):
        parse_fault_spec("coil_stuck_off axis=w")
    with pytest.raises(FaultError, match=r"unknown parameter 'gain'"):
        parse_fault_spec("boom_jam gain=2")
    with pytest.raises(FaultError, match=r"'for' \(duration, s\) is required"):
        parse_fault_spec("ir_interference pitch_deg=3")
    f = parse_fault_spec("gyro_bias_step step_deg_s=0.01 at=5 for=10")
    assert (f.name, f.at_s, f.for_s, f.params) == ("gyro_bias_step", 5.0, 10.0, {"step_deg_s": 0.01})
    assert parse_fault_spec(f.spec()) == f
    # the shipped example validates
    ex = load_faults(config_dir() / "faults_example.yaml")
    assert len(ex) >= 4


def _faulted_vectors(p, entries, k=0):
    plant = Plant(p, seed=0, faults=entries)
    plant.measure()          # applies the events due at step 0
    return plant


def test_coil_stuck_on_gives_m_cross_b_with_stuck_dipole() -> None:
    p = load_params()
    plant = _faulted_vectors(p, [{"at": 0, "fault": "coil_stuck_on", "axis": "z", "dipole_A_m2": 37.5}])
    pv = plant.pv.copy()
    pv[P_GG] = pv[P_AERO] = pv[P_SRP] = 0.0
    pv[P_MAG] = 1.0
    row = plant._rows()[0]
    b_b = dcm_from_quat(plant.x[0:4].copy()) @ row[11:14]
    cmd = np.array([10.0, -20.0, -80.0])          # whatever the logic commands on z is ignored
    m = np.array([10.0 * (1 + p["coil_gain_error_fraction"]) + p["residual_dipole_x_A_m2"],
                  -20.0 * (1 + p["coil_gain_error_fraction"]) + p["residual_dipole_y_A_m2"],
                  p["residual_dipole_z_A_m2"] + 37.5])
    t = external_torque_B(plant.x, row, _delivered(cmd, pv), pv, plant.geom)     # the kernel's torque
    assert np.allclose(_delivered(cmd, pv), m, rtol=0, atol=1e-12)
    # independent truth: m x B (numpy cross); tolerance: a few ulp of |m||B| ~ 1e-3 N m
    assert np.allclose(t, np.cross(m, b_b), rtol=0, atol=1e-17)
    # stuck off on x: the residual only
    plant = _faulted_vectors(p, [{"at": 0, "fault": "coil_stuck_off", "axis": "x"}])
    assert _delivered(cmd, plant.pv)[0] == p["residual_dipole_x_A_m2"]


def _delivered(cmd, pv):
    from magsat_ros.core.dynamics import delivered_dipole_B

    return delivered_dipole_B(np.asarray(cmd, dtype=float), pv)


def test_gyro_bias_step_shifts_rate_by_the_step() -> None:
    p = load_params()
    step_deg_s = 0.0125
    a = Plant(p, seed=3)
    b = Plant(p, seed=3, faults=[{"at": 5.0, "for": 10.0, "fault": "gyro_bias_step", "step_deg_s": step_deg_s}])
    act = np.zeros(5)
    act[4] = p["trim_boom_length_initial_m"]
    for k in range(20):
        ma, mb = a.measure(), b.measure()
        d = mb[2] - ma[2]
        expect = math.radians(step_deg_s) if 5 <= k < 15 else 0.0
        # same state and noise, so the difference is the step to the rounding of |rate| ~ 1e-3 rad/s (2 ulp)
        assert abs(d - expect) <= 4 * np.spacing(abs(ma[2]) + abs(expect)), (k, d, expect)
        a.step(act)          # same commands: the gyro is not in the dynamics, the states stay equal
        b.step(act)


def test_ir_dropout_holds_last_valid_measurement() -> None:
    p = load_params()
    plant = Plant(p, seed=5, faults=[{"at": 20.0, "for": 5.0, "fault": "dropout", "sensor": "ir"}])
    fl = FlightLogic(p)
    last = None
    for k in range(30):
        m = plant.measure()
        eph = plant.ephemeris()
        act = fl.step(plant.time_s, m[None], eph[None])[0]
        if 20 <= k < 25:
            assert np.isnan(m[0]) and np.isnan(m[1]) and np.isfinite(m[2])
            roll, pitch = last
            fp = fl.fp[0]
            wn, zeta = fp[P_WN], fp[P_ZETA]
            # the pitch law (flight_logic docstring) on the last valid IR roll/pitch and the live gyro
            t_w = fp[P_IYY] * (-wn * wn * (pitch - math.radians(p["pitch_bias_deg"]))
                               - 2 * zeta * wn * (m[2] + eph[1] * math.cos(roll)))
            assert act[0] == pytest.approx(t_w, rel=1e-12, abs=1e-18)
            assert act[2] == 0.0           # no roll-yaw coil on an IR gap
        else:
            assert np.all(np.isfinite(m))
            last = (m[0], m[1])
        plant.step(act)


def test_boom_jam_holds_length() -> None:
    p = load_params()
    L0, rate = p["trim_boom_length_initial_m"], p["trim_boom_rate_m_s"]
    res = simulate(p, 200 / 86400.0, seeds=[0], commands=[(0.0, "boom_length_m", L0 + 1.0)],
                   faults=[{"at": 30.0, "for": 60.0, "fault": "boom_jam"}])
    L = res.boom_length_m[0]
    t = res.t_s
    # exact ramp at the boom rate before and after the jam (60 s lost), constant during it
    expect = np.where(t <= 30, L0 + rate * t, np.where(t <= 90, L0 + rate * 30, L0 + rate * (t - 60)))
    assert np.allclose(L, np.minimum(expect, L0 + 1.0), rtol=0, atol=1e-12)
    ev = res.meta["fault_events"]
    assert [(e["fault"], e["phase"], e["t_s"]) for e in ev] == [("boom_jam", "start", 30.0), ("boom_jam", "end", 90.0)]


def test_wheel_stuck_zero_relative_speed_and_conserved_momentum() -> None:
    p = load_params(overrides={"gravity_gradient_enabled": False, "aero_enabled": False,
                               "magnetic_torque_enabled": False, "srp_enabled": False})
    plant = Plant(p, seed=0, faults=[{"at": 10.0, "fault": "wheel_stuck"}])
    inertia = mats_from_pv(plant.pv)[0].copy()
    fl = FlightLogic(p)
    h0 = angular_momentum_N(plant.x, inertia)
    for k in range(60):
        m = plant.measure()
        act = fl.step(plant.time_s, m[None], plant.ephemeris()[None])[0]
        plant.step(act)
        # torque-free: total H (N) conserved through the motor torques and the lock impulse (RK4 + quaternion
        # renormalization: ~1e-13 relative per step)
        assert np.allclose(angular_momentum_N(plant.x, inertia), h0, rtol=0, atol=1e-11 * np.linalg.norm(h0))
        if plant.k > 10:
            rel = plant.x[IH] / p["wheel_inertia_kg_m2"] + plant.x[IW + 1]
            assert abs(rel) < 1e-12
    assert abs(plant.truth()["wheel_speed_rpm"]) < 1e-9


def test_lost_and_delayed_commands() -> None:
    p = load_params()
    days = 120 / 86400.0
    base = simulate(p, days, seeds=[2])
    lost = simulate(p, days, seeds=[2], commands=[(40.0, "pitch_bias_deg", 3.0)],
                    faults=[{"at": 30.0, "for": 20.0, "fault": "command_loss"}])
    assert np.array_equal(lost.q_BN, base.q_BN) and np.array_equal(lost.meas, base.meas, equal_nan=True)
    assert lost.command_verdicts[0]["accepted"] is False and "lost" in lost.command_verdicts[0]["reason"]
    late = simulate(p, days, seeds=[2], commands=[(40.0, "pitch_bias_deg", 3.0)],
                    faults=[{"at": 30.0, "for": 20.0, "fault": "command_delay", "delay_s": 25.0}])
    ref = simulate(p, days, seeds=[2], commands=[(65.0, "pitch_bias_deg", 3.0)])
    assert np.array_equal(late.q_BN, ref.q_BN)
    assert not np.array_equal(late.q_BN, base.q_BN)


def test_spec_parser_never_crashes_on_junk() -> None:
    """Hypothesis fuzz of the one-line spec (the console's `fault` word): a FaultError or a valid Fault."""
    from hypothesis import given, settings, strategies as st

    words = st.sampled_from(["boom_jam", "coil_stuck_on", "dropout", "axis=", "x", "at=", "for=", "fault=",
                             "dipole_A_m2=", "[1]", "{a", "-1", "1e400", "nan", "=", "'", "sensor=ir", "shape="])

    @settings(max_examples=400, deadline=None)
    @given(st.lists(st.one_of(words, st.text(max_size=8)), max_size=6).map(lambda w: "".join(x + (" " if i % 2 else "") for i, x in enumerate(w))))
    def check(line: str) -> None:
        try:
            f = parse_fault_spec(line)
        except FaultError as exc:
            assert "\n" not in str(exc)
        else:
            assert parse_fault_spec(f.spec()) == f

    check()
