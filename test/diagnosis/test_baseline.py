"""Per-arc restart: the moved epoch elements reproduce the orbit; the state estimate recovers a known motion."""
from __future__ import annotations

import math
from datetime import timedelta

import numpy as np
from scipy.spatial.transform import Rotation

from magsat_ros.core import orbit
from magsat_ros.core.dynamics import IH, IQ, IW, RPM_PER_RAD_S
from magsat_ros.core.frames import dcm_from_quat
from magsat_ros.diagnosis.baseline import arc_params, estimate_state
from magsat_ros.diagnosis.effects import nominal_params
from magsat_ros.diagnosis.flightdata import FlightData


def test_restarted_elements_give_the_same_orbit():
    p = nominal_params()
    t_k = 3 * 86400.0 + 1234.0
    pk = arc_params(p, t_k)
    r0, v0 = orbit.propagate(orbit.elements_from_params(p), np.array([t_k, t_k + 600.0]))
    r1, v1 = orbit.propagate(orbit.elements_from_params(pk), np.array([0.0, 600.0]))
    # same mean elements moved by the same secular rates: agreement to rounding of the angles (< 1 mm)
    np.testing.assert_allclose(r1, r0, atol=1e-3)
    np.testing.assert_allclose(v1, v0, atol=1e-6)
    assert pk.epoch == p.epoch + timedelta(seconds=t_k)


def test_state_estimate_is_exact_without_noise():
    w_B = np.array([2e-4, -1.1e-3, -1.5e-4])
    t = np.arange(0.0, 600.0, 10.0)
    R0 = Rotation.from_rotvec([0.1, -0.2, 0.3])
    R = R0 * Rotation.from_rotvec(np.outer(t, w_B))
    fd = FlightData(nominal_params().epoch, t, R.as_quat(), t, np.full(t.size, 1500.0), t, np.zeros((t.size, 3)), t,
                    np.full(t.size, 6.9), [])
    x = estimate_state(fd, 250.0, nominal_params(), 6.9)
    truth = R0 * Rotation.from_rotvec(250.0 * w_B)
    assert (truth.inv() * Rotation.from_matrix(dcm_from_quat(x[IQ:IQ + 4]).T)).magnitude() < 1e-10
    np.testing.assert_allclose(x[IW:IW + 3], w_B, atol=1e-12)


def test_state_estimate_recovers_attitude_rate_and_wheel_momentum():
    rng = np.random.default_rng(12)
    w_B = np.array([2e-4, -1.1e-3, -1.5e-4])             # rad/s, constant body rate
    t = np.arange(0.0, 600.0, 10.0)
    R0 = Rotation.from_rotvec([0.1, -0.2, 0.3])          # active B -> N at t = 0
    sig = math.radians(20 / 3600)
    R = R0 * Rotation.from_rotvec(np.outer(t, w_B)) * Rotation.from_rotvec(rng.normal(0, sig, (t.size, 3)))
    q = R.as_quat()
    rpm = np.full(t.size, 1510.0)
    fd = FlightData(nominal_params().epoch, t, q, t, rpm, t, np.zeros((t.size, 3)), t, np.full(t.size, 6.9), [])
    p = nominal_params()
    x = estimate_state(fd, 300.0, p, 6.9)
    truth = R0 * Rotation.from_rotvec(300.0 * w_B)
    err = (truth.inv() * Rotation.from_matrix(dcm_from_quat(x[IQ:IQ + 4]).T)).magnitude()
    # quadratic fit on the 13 samples within +-60 s: intercept sd ~0.4 sigma per axis, |3-D error| ~0.65 sigma on
    # average (0.80 measured over 20 seeds); 2 sigma is beyond 4 sd of that
    assert err < 2.0 * sig
    np.testing.assert_allclose(x[IW:IW + 3], w_B, atol=3e-6)
    assert x[IH] == p["wheel_inertia_kg_m2"] * (1510.0 / RPM_PER_RAD_S - x[IW + 1])


def test_an_arc_starting_inside_a_telemetry_gap_is_left_out():
    """Definitive attitude every 10 s over 12,000 s with a gap of +-1,500 s around t = 3,000 s: of the arcs of
    3,000 s the one starting in the gap has no state to start from (no sample within +-60 s of it) and is left
    out; the others keep their starts and are numbered 0, 1, 2."""
    from magsat_ros.diagnosis.baseline import plan_arcs
    t = np.arange(0.0, 12000.0, 10.0)
    t = t[np.abs(t - 3000.0) > 1500.0]
    q = np.tile([0.0, 0.0, 0.0, 1.0], (t.size, 1))
    fd = FlightData(nominal_params().epoch, t, q, t, np.full(t.size, 1500.0), t, np.zeros((t.size, 3)), t,
                    np.full(t.size, 6.9), [])
    tb = np.arange(0.0, 12000.0, 60.0)
    ch = {c: np.zeros(tb.size) for c in ("roll_deg", "pitch_deg", "yaw_deg")}
    arcs = plan_arcs(fd, ch, tb, nominal_params(), 3000.0, 60.0, 0.0, 12000.0)
    assert [a.t0_s for a in arcs] == [0.0, 6000.0, 9000.0]
    assert [a.index for a in arcs] == [0, 1, 2]
    assert all(a.x0 is not None for a in arcs)


def test_no_state_is_extrapolated_across_a_gap_but_a_sparse_cadence_gives_one():
    """A start 300 s inside a gap (samples every 10 s, none in [2,700, 4,000) s): the nearest samples are all
    on one side, minutes away, and a state extrapolated from them would start the arc degrees off: None. With a
    sparse cadence instead (every 150 s, no gap), the 8 nearest samples give the state exactly (noise-free
    rotation at a constant rate)."""
    w_B = np.array([2e-4, -1.1e-3, -1.5e-4])
    R0 = Rotation.from_rotvec([0.1, -0.2, 0.3])

    def flight(t):
        R = R0 * Rotation.from_rotvec(np.outer(t, w_B))
        return FlightData(nominal_params().epoch, t, R.as_quat(), t, np.full(t.size, 1500.0), t,
                          np.zeros((t.size, 3)), t, np.full(t.size, 6.9), [])
    t = np.arange(0.0, 8000.0, 10.0)
    gap = flight(t[(t < 2700.0) | (t >= 4000.0)])
    assert estimate_state(gap, 3000.0, nominal_params(), 6.9) is None
    assert estimate_state(gap, 2690.0 + 50.0, nominal_params(), 6.9) is not None   # 50 s past the last sample
    sparse = flight(np.arange(0.0, 8000.0, 150.0))
    x = estimate_state(sparse, 3000.0 + 40.0, nominal_params(), 6.9)
    truth = R0 * Rotation.from_rotvec(3040.0 * w_B)
    assert (truth.inv() * Rotation.from_matrix(dcm_from_quat(x[IQ:IQ + 4]).T)).magnitude() < 1e-9
    np.testing.assert_allclose(x[IW:IW + 3], w_B, atol=1e-10)
