"""Flight logic: control laws against their closed forms, the dump dipole, roll-yaw sign, ground commands."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core import flight_logic as fl
from magsat_ros.core.params import load_params

P = load_params()
IYY, WN, ZETA = P["inertia_Iyy_kg_m2"], P["pitch_loop_natural_frequency_rad_s"], P["pitch_loop_damping"]
W0 = 1.13e-3


def _logic(**kw: object) -> fl.FlightLogic:
    return fl.FlightLogic(P.replace(**kw) if kw else P)


def test_pitch_law_is_pd_about_bias() -> None:
    """T = I_yy (-w_n^2 (theta - bias) - 2 zeta w_n theta'), theta' = gyro + w0 cos(roll)."""
    f = _logic(fsw_mode="pitch_only", coils_enabled=False)
    f.apply_command("pitch_bias_deg", 2.0)
    theta, rate_rel = math.radians(3.0), 1e-4
    meas = np.array([[0.0, theta, rate_rel - W0, 1500.0]])
    eph = np.array([[0.3, W0, 2e-5, 0.0, 1e-5]])
    act = f.step(0.0, meas, eph)
    expected = IYY * (-WN ** 2 * (theta - math.radians(2.0)) - 2 * ZETA * WN * rate_rel)
    assert act[0, 0] == pytest.approx(expected, rel=1e-12)
    assert act[0, 4] == P["trim_boom_length_initial_m"]


def test_closed_loop_poles_are_overdamped() -> None:
    """Linear pitch loop I theta'' = T(theta, theta'): characteristic s^2 + 2 zeta w_n s + w_n^2, both poles
    real and negative for zeta >= 1 (checked numerically from the law's gains)."""
    f = _logic(fsw_mode="pitch_only", coils_enabled=False)
    eph = np.array([[0.3, W0, 0.0, 0.0, 0.0]])
    kp = -f.step(0.0, np.array([[0.0, 1e-3, -W0, 1500.0]]), eph)[0, 0] / 1e-3 / IYY
    f2 = _logic(fsw_mode="pitch_only", coils_enabled=False)
    kd = -f2.step(0.0, np.array([[0.0, 0.0, 1e-4 - W0, 1500.0]]), eph)[0, 0] / 1e-4 / IYY
    poles = np.roots([1.0, kd, kp])
    assert np.all(np.isreal(poles)) and np.all(poles.real < 0)
    assert kp == pytest.approx(WN ** 2, rel=1e-6)


def test_dump_dipole_produces_the_desired_torque_component() -> None:
    """Wheel 200 rpm fast: m = B x T / |B|^2 with T = [0, gain dh, 0], scaled uniformly to the coil limits, so
    (m x B)_y = s T (B_x^2 + B_z^2) / |B|^2 > 0 (dh/dt = -T_y drains the wheel)."""
    f = _logic(fsw_mode="pitch_only")
    b_o = np.array([1.2e-5, 0.3e-5, 2.5e-5])
    act = f.step(0.0, np.array([[0.0, 0.0, -W0, 1700.0]]), np.array([[0.3, W0, *b_o]]))
    m = act[0, 1:4]
    assert m[1] == 0.0                                  # the Y coil is not used for dumping
    torque = np.cross(m, b_o)                           # roll = pitch = 0: body = orbit frame
    t_des = P["dump_gain_1_s"] * 200.0 * 2 * math.pi / 60.0 * P["wheel_inertia_kg_m2"]
    b2 = b_o @ b_o
    m_raw = np.cross(b_o, [0.0, t_des, 0.0]) / b2
    s = min(1.0, P["coil_dipole_max_x_A_m2"] / abs(m_raw[0]), P["coil_dipole_max_z_A_m2"] / abs(m_raw[2]))
    np.testing.assert_allclose(m, s * m_raw, rtol=1e-12)
    assert torque[1] == pytest.approx(s * t_des * (b_o[0] ** 2 + b_o[2] ** 2) / b2, rel=1e-12)
    assert torque[1] > 0.0
    assert f.status()["dump_active"] and f.status()["coil_x_firing"] and f.status()["coil_z_firing"]


def test_dump_hysteresis() -> None:
    f = _logic(fsw_mode="pitch_only")
    eph = np.array([[0.3, W0, 1e-5, 0.0, 2e-5]])
    seq = [1660.0, 1600.0, 1540.0, 1525.0, 1540.0]      # band 150, stop 0.2 * 150 = 30
    states = []
    for rpm in seq:
        f.step(0.0, np.array([[0.0, 0.0, -W0, rpm]]), eph)
        states.append(f.status()["dump_active"])
    assert states == [True, True, True, False, False]


def _fill_roll_average(f: fl.FlightLogic, roll: float, eph: np.ndarray) -> np.ndarray:
    act = None
    for _ in range(int(f.fp[0, fl.P_NAVG])):
        act = f.step(0.0, np.array([[roll, 0.0, -W0, 1500.0]]), eph)
    return act


@pytest.mark.parametrize("u_deg,kind", [(5.0, "right_ascension"), (183.0, "right_ascension"),
                                        (92.0, "declination"), (268.0, "declination")])
def test_rollyaw_coil_sign_reduces_the_measured_error(u_deg: float, kind: str) -> None:
    """In each window, with |error| > bound, the Y dipole's predicted error rate (small-angle precession of the
    pitch axis, d(alpha sin i) ~ m (B_x cos u - B_z sin u), d(delta) ~ -m (B_x sin u + B_z cos u)) opposes the
    error. Field chosen so the coil has authority on the measured error."""
    u = math.radians(u_deg)
    b_o = np.array([2.0e-5, 0.0, 0.4e-5]) if kind == "right_ascension" else np.array([2.0e-5, 0.0, 0.1e-5])
    for roll_deg in (4.0, -4.0):
        f = _logic()
        eph = np.array([[u, W0, *b_o]])
        act = _fill_roll_average(f, math.radians(roll_deg), eph)
        st = f.status()
        assert st["rollyaw_window"] == kind and st["coil_y_firing"]
        m = act[0, 2]
        if kind == "right_ascension":
            err = math.radians(roll_deg) / (math.sin(math.radians(P["orbit_inclination_deg"])) * math.cos(u))
            rate = m * (b_o[0] * math.cos(u) - b_o[2] * math.sin(u))
        else:
            err = -math.radians(roll_deg) / math.sin(u)
            rate = -m * (b_o[0] * math.sin(u) + b_o[2] * math.cos(u))
        assert err * rate < 0.0
        assert abs(m) == P["coil_dipole_max_y_A_m2"]


def test_rollyaw_quiet_below_bound_outside_windows_and_in_pitch_only() -> None:
    b_o = np.array([2.0e-5, 0.0, 0.4e-5])
    for kw, u_deg, roll_deg in ((dict(), 5.0, 1.0), (dict(), 45.0, 6.0), (dict(fsw_mode="pitch_only"), 5.0, 6.0),
                                (dict(coils_enabled=False), 5.0, 6.0)):
        f = _logic(**kw)
        act = _fill_roll_average(f, math.radians(roll_deg), np.array([[math.radians(u_deg), W0, *b_o]]))
        assert act[0, 2] == 0.0 and not f.status()["coil_y_firing"]


def test_standby_outputs_nothing() -> None:
    f = _logic(fsw_mode="standby")
    act = f.step(0.0, np.array([[0.1, 0.1, 0.0, 1800.0]]), np.array([[0.0, W0, 2e-5, 0.0, 1e-5]]))
    assert np.all(act[0, 0:4] == 0.0)


@pytest.mark.parametrize("name,good,bad", [
    ("boom_length_m", 6.0, 12.5), ("pitch_bias_deg", -3.0, 21.0), ("rollyaw_error_bound_deg", 1.0, 0.0),
    ("dump_band_rpm", 200.0, 5.0), ("coils_enabled", False, "yes"), ("fsw_mode", "pitch_only", "safe"),
])
def test_ground_commands_range_checked_refusal_changes_nothing(name: str, good: object, bad: object) -> None:
    f = _logic()
    before = f.state.copy()
    ok, reason = f.apply_command(name, bad)
    assert not ok and name in reason
    assert np.array_equal(f.state, before)
    assert f.status()["last_verdict"] == {"accepted": False, "reason": reason}
    ok, _ = f.apply_command(name, good)
    assert ok and not np.array_equal(f.state, before)
    assert f.status()["last_command"] == {"name": name, "value": good}


def test_unknown_command_refused() -> None:
    f = _logic()
    ok, reason = f.apply_command("thrusters", 1.0)
    assert not ok and "unknown command" in reason


def test_power_up_inside_an_ir_dropout_holds_the_initial_values_and_does_not_raise() -> None:
    """An fsw that powers up (or restarts) while the IR scanner gives no valid sample: the documented hold rule
    (docs/FAULTS.md: an invalid measurement is replaced by the last valid one, initially 0) means the action
    equals that of a valid IR reading of exactly 0 (the roll-yaw logic needs a full averaging window either
    way); the roll estimate is undefined (NaN) until the first valid sample, not a division by zero."""
    import math

    import numpy as np

    from magsat_ros.core.flight_logic import FlightLogic
    from magsat_ros.core.params import load_params

    p = load_params()
    eph = np.array([[0.3, 1.1e-3, 2.0e-5, -1.0e-6, 3.0e-5]])
    a = FlightLogic(p, batch=1)
    b = FlightLogic(p, batch=1)
    for k in range(5):
        act_a = a.step(float(k), np.array([[math.nan, math.nan, 1.0e-4, 1900.0]]), eph)
        act_b = b.step(float(k), np.array([[0.0, 0.0, 1.0e-4, 1900.0]]), eph)
        np.testing.assert_array_equal(act_a, act_b)
