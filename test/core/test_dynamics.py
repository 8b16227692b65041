"""Gyrostat dynamics against independent truths: conservation laws, scipy DOP853, the roll-yaw periods."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from magsat_ros.core import dynamics as dy
from magsat_ros.core.frames import dcm_312, dcm_from_quat, dcm_ON, euler312_from_dcm, quat_from_dcm
from magsat_ros.core.params import load_params

MU = 398600.4418e9


def circular_rows(t: np.ndarray, period_s: float, incl: float = math.radians(97.0), raan: float = 0.4,
                  rho: float = 0.0, b_N: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Packed environment rows (dynamics.ENV layout) for an analytic circular orbit: the independent env."""
    n = 2 * math.pi / period_s
    a = (MU / n ** 2) ** (1.0 / 3.0)
    u = n * t
    cO, sO, ci, si = math.cos(raan), math.sin(raan), math.cos(incl), math.sin(incl)
    cu, su = np.cos(u), np.sin(u)
    rows = np.zeros((t.size, dy.NE))
    rows[:, 0] = a * (cO * cu - sO * su * ci)
    rows[:, 1] = a * (sO * cu + cO * su * ci)
    rows[:, 2] = a * su * si
    vs = a * n
    rows[:, 3] = vs * (-cO * su - sO * cu * ci)
    rows[:, 4] = vs * (-sO * su + cO * cu * ci)
    rows[:, 5] = vs * cu * si
    rows[:, 6] = rho
    rows[:, 7] = 1.2
    w_e = 7.292115e-5
    rows[:, 8] = -w_e * rows[:, 1]
    rows[:, 9] = w_e * rows[:, 0]
    rows[:, 11:14] = b_N
    rows[:, 14:17] = (1.0, 0.0, 0.0)
    rows[:, 18] = np.mod(u, 2 * math.pi)
    rows[:, 19] = n
    return rows


def _pv(**overrides: object) -> tuple[np.ndarray, tuple]:
    p = load_params().replace(**overrides)
    return dy.physics_vector(p), dy.panel_geometry(p)


def _aligned_state(row: np.ndarray, h_wheel: float, boom: float = 4.7) -> np.ndarray:
    r, v = row[0:3], row[3:6]
    c_on = dcm_ON(r, v)
    x = np.zeros(dy.NX)
    x[0:4] = quat_from_dcm(c_on)
    x[4:7] = c_on @ (np.cross(r, v) / (r @ r))
    x[dy.IH] = h_wheel
    x[dy.IL] = boom
    return x


def test_torque_free_conserves_energy_and_inertial_momentum() -> None:
    """No external torque, no motor: 1/2 w.I w + h^2/2J and H_N = C_NB (I w + a h) are constants of motion."""
    pv, geom = _pv(gravity_gradient_enabled=False, aero_enabled=False, magnetic_torque_enabled=False,
                   inertia_Ixz_kg_m2=1.5, inertia_Ixy_kg_m2=-0.7, inertia_Iyz_kg_m2=0.4)
    inertia = pv[0:9].reshape(3, 3)
    rows = np.zeros((3, dy.NE))
    rows[:, 0] = 7.0e6
    rows[:, 4] = 7.5e3
    x = np.zeros(dy.NX)
    x[0:4] = [0.1, -0.2, 0.3, 0.927]
    x[0:4] /= np.linalg.norm(x[0:4])
    x[4:7] = [0.03, -0.05, 0.02]
    x[dy.IH] = 3.0
    act = np.zeros(dy.NA)
    e0, h0 = dy.kinetic_energy(x, inertia, pv[dy.P_JW]), dy.angular_momentum_N(x, inertia)
    for _ in range(2000):                       # 200 s at 0.1 s
        x = dy.rk4_step(x, rows, act, pv, geom, 0.1, 1)
    e1, h1 = dy.kinetic_energy(x, inertia, pv[dy.P_JW]), dy.angular_momentum_N(x, inertia)
    # RK4 truncation: local error ~ (|w| h)^5 / 120 per step with |w| h ~ 6e-3 -> < 1e-9 over 2000 steps
    # (measured ~6e-11); exact conservation of the continuous equations is what this checks.
    assert abs(e1 - e0) / e0 < 1e-9
    np.testing.assert_allclose(h1, h0, rtol=0, atol=1e-9 * np.linalg.norm(h0))


def test_motor_torque_is_internal() -> None:
    """A wheel motor torque changes h at exactly that rate and leaves the inertial momentum unchanged."""
    pv, geom = _pv(gravity_gradient_enabled=False, aero_enabled=False, magnetic_torque_enabled=False,
                   inertia_Ixz_kg_m2=1.0)
    inertia = pv[0:9].reshape(3, 3)
    rows = np.zeros((3, dy.NE))
    rows[:, 0] = 7.0e6
    rows[:, 4] = 7.5e3
    x = np.zeros(dy.NX)
    x[3] = 1.0
    x[4:7] = [0.001, -0.0011, 0.0005]
    x[dy.IH] = 3.0
    act = np.array([0.01, 0.0, 0.0, 0.0, 0.0])
    h0 = dy.angular_momentum_N(x, inertia)
    for _ in range(100):
        x = dy.rk4_step(x, rows, act, pv, geom, 1.0, 1)
    assert x[dy.IH] == pytest.approx(3.0 + 0.01 * 100, rel=1e-12)
    np.testing.assert_allclose(dy.angular_momentum_N(x, inertia), h0, atol=1e-10)


def test_rk4_matches_dop853_over_one_day() -> None:
    """All torques on (GG with products of inertia, coefficient aero with com offset, coil m x B, wheel
    friction balanced by the motor), with a pitch-stable inertia (Ixx = 400 > Izz) so that the uncontrolled
    motion stays a small libration (a tumbling case would measure its own sensitivity, not the integrator):
    1 s RK4 vs DOP853 rtol 1e-12 over 86400 s.

    Measured: attitude difference 6e-11 rad, rate 1e-13 rad/s -- at the level of DOP853's own error (rtol
    1e-12 vs 1e-13 differ by 6e-11 rad); the bounds (1e-9 rad, 1e-11 rad/s) leave a factor >= 15.
    """
    pv, geom = _pv(inertia_Ixx_kg_m2=400.0, inertia_Ixz_kg_m2=1.5, inertia_Ixy_kg_m2=-0.5,
                   wheel_friction_viscous_Nm_s=1e-6, com_offset_z_m=0.05, residual_dipole_x_A_m2=1.0)
    period = 92.26 * 60.0
    b_n = (1.5e-5, -0.5e-5, 2.0e-5)
    rho = 2.0e-12
    dt, n_steps = 1.0, 86400
    t_grid = np.arange(2 * n_steps + 1) * (dt / 2)
    rows = circular_rows(t_grid, period, rho=rho, b_N=b_n)
    x0 = _aligned_state(rows[0], 3.0)
    c_bo = dcm_312(0.01, -0.02, 0.015)
    x0[0:4] = quat_from_dcm(c_bo @ dcm_from_quat(x0[0:4]))
    act = np.array([1.58e-4, 0.2, -0.1, 0.3, 4.7])     # motor ~ balances the friction at 1500 rpm
    x = x0.copy()
    for k in range(n_steps):
        x = dy.rk4_step(x, rows[2 * k:2 * k + 3], act, pv, geom, dt, 1)

    def f(t: float, y: np.ndarray) -> np.ndarray:
        row = circular_rows(np.array([t]), period, rho=rho, b_N=b_n)[0]
        return dy.dynamics_rhs(y, row, act, pv, geom)

    sol = solve_ivp(f, (0.0, n_steps * dt), x0, method="DOP853", rtol=1e-12, atol=1e-13)
    y = sol.y[:, -1]
    y[0:4] /= np.linalg.norm(y[0:4])
    dq = dcm_from_quat(x[0:4]) @ dcm_from_quat(y[0:4]).T
    angle = 0.5 * float(np.linalg.norm([dq[1, 2] - dq[2, 1], dq[2, 0] - dq[0, 2], dq[0, 1] - dq[1, 0]]))
    print(f"RK4 (1 s) vs DOP853 after one day: attitude {angle:.3e} rad, rate {np.abs(x[4:7] - y[4:7]).max():.3e} rad/s")
    assert angle < 1e-9
    np.testing.assert_allclose(x[4:7], y[4:7], rtol=0, atol=1e-11)
    assert x[dy.IH] == pytest.approx(y[dy.IH], abs=1e-10)


def _transition_matrix(pv: np.ndarray, geom: tuple, period: float, h_w: float, dt_lin: float) -> np.ndarray:
    """Central-difference state-transition matrix of z = [psi, phi, theta, w_BO_B] over dt_lin s about
    the O-aligned equilibrium (circular orbit, gravity gradient only)."""
    sub = 20
    t = np.arange(2 * sub + 1) * (dt_lin / (2 * sub))
    rows = circular_rows(t, period)
    c_on0, c_on1 = dcm_ON(rows[0, 0:3], rows[0, 3:6]), dcm_ON(rows[-1, 0:3], rows[-1, 3:6])
    w_on_n0 = np.cross(rows[0, 0:3], rows[0, 3:6]) / (rows[0, 0:3] @ rows[0, 0:3])
    w_on_n1 = np.cross(rows[-1, 0:3], rows[-1, 3:6]) / (rows[-1, 0:3] @ rows[-1, 0:3])
    act = np.zeros(dy.NA)

    def to_x(z: np.ndarray) -> np.ndarray:
        c_bo = dcm_312(z[0], z[1], z[2])
        x = np.zeros(dy.NX)
        x[0:4] = quat_from_dcm(c_bo @ c_on0)
        x[4:7] = z[3:6] + c_bo @ c_on0 @ w_on_n0
        x[dy.IH] = h_w
        return x

    def to_z(x: np.ndarray) -> np.ndarray:
        c_bn = dcm_from_quat(x[0:4])
        c_bo = c_bn @ c_on1.T
        psi, phi, th = euler312_from_dcm(c_bo)
        return np.array([psi, phi, th, *(x[4:7] - c_bn @ w_on_n1)])

    phi_m = np.zeros((6, 6))
    eps = 1e-7
    for j in range(6):
        dz = np.zeros(6)
        dz[j] = eps
        xp = dy.rk4_step(to_x(dz), rows, act, pv, geom, dt_lin, sub)
        xm = dy.rk4_step(to_x(-dz), rows, act, pv, geom, dt_lin, sub)
        phi_m[:, j] = (to_z(xp) - to_z(xm)) / (2 * eps)
    return phi_m


def test_linearized_rollyaw_periods() -> None:
    """Numerical linearization of the full nonlinear model (GG, circular 92.26-min orbit, h_w = 3.0 N m s):
    roll-yaw periods 154.05 s and 92.10 min (reference sheet, "Checks already made"); the seed's Eq. 26 gives
    153.9 s. Tolerance 0.1 s / 0.02 min: the sheet's rounding. Pitch alone: real growth rate ~1.9e-3 1/s."""
    pv, geom = _pv(aero_enabled=False, magnetic_torque_enabled=False)
    period = 92.26 * 60.0
    dt_lin = 2.0
    phi_m = _transition_matrix(pv, geom, period, 3.0, dt_lin)
    lam = np.linalg.eigvals(phi_m)
    s = np.log(lam.astype(complex)) / dt_lin
    osc = sorted({round(abs(v.imag), 12) for v in s if abs(v.imag) > 1e-6})
    periods = sorted(2 * math.pi / w for w in osc)
    assert periods[0] == pytest.approx(154.05, abs=0.1)
    assert periods[1] / 60.0 == pytest.approx(92.10, abs=0.02)
    assert abs(periods[0] - 153.9) / 153.9 < 2e-3          # the seed's Eq. 26 value, within 0.2 %
    growth = max(v.real for v in s if abs(v.imag) < 1e-6)
    assert growth == pytest.approx(1.9e-3, rel=0.05)


def test_boom_ramps_at_rate_and_stops_at_command() -> None:
    pv, geom = _pv(gravity_gradient_enabled=False, aero_enabled=False, magnetic_torque_enabled=False)
    rows = np.zeros((3, dy.NE))
    rows[:, 0] = 7.0e6
    rows[:, 4] = 7.5e3
    x = np.zeros(dy.NX)
    x[3] = 1.0
    x[dy.IL] = 4.7
    act = np.array([0.0, 0.0, 0.0, 0.0, 5.0])
    rate = pv[dy.P_BOOMRATE]
    for k in range(10):
        x = dy.rk4_step(x, rows, act, pv, geom, 1.0, 1)
        assert x[dy.IL] == pytest.approx(min(5.0, 4.7 + rate * (k + 1)), abs=1e-12)
    for _ in range(40):
        x = dy.rk4_step(x, rows, act, pv, geom, 1.0, 1)
    assert x[dy.IL] == pytest.approx(5.0, abs=1e-12)


def test_coil_dipole_limit_gain_error_residual() -> None:
    pv, _ = _pv(coil_gain_error_fraction=0.1, residual_dipole_z_A_m2=0.5)
    m = dy.delivered_dipole_B(np.array([100.0, -5.0, 0.0]), pv)
    np.testing.assert_allclose(m, [20.0 * 1.1, -5.0 * 1.1, 0.5], rtol=1e-14)


def test_rigid_body_with_gravity_gradient_matches_basilisk() -> None:
    """Trusted outside library: Basilisk (spacecraft hub + GravityGradientEffector, point-mass Earth, RK4 1 s)
    against our plant (two-body orbit table, GG only, wheel momentum exactly zero) from a tumbling start with
    products of inertia, 3000 s. Both are RK4 at 1 s on different state forms (MRP vs quaternion), so they
    agree to truncation level; measured 6e-11 rad and 3e-13 rad/s, bounds 1e-6 rad and 1e-9 rad/s. Skipped
    when Basilisk (the bsk wheel) is not installed."""
    pytest.importorskip("Basilisk.simulation.spacecraft")
    from magsat_ros.sim import Plant, basilisk

    p = load_params().replace(orbit_j2_enabled=False, aero_enabled=False, magnetic_torque_enabled=False,
                              inertia_Ixz_kg_m2=2.0, inertia_Ixy_kg_m2=-1.0, initial_roll_deg=10.0,
                              initial_pitch_deg=20.0, initial_yaw_deg=-15.0)
    plant = Plant(p, seed=0)
    plant.x[dy.IW:dy.IW + 3] += [0.004, -0.003, 0.006]          # tumbling start
    plant.x[dy.IH] = 0.0                                          # no stored wheel momentum: a rigid body
    x0 = plant.x.copy()
    row0 = plant.environment()
    n_steps = 3000
    for _ in range(n_steps):
        plant.step(np.zeros(4))

    q = x0[0:4]
    scene = basilisk.gravity_gradient_scene(
        p["earth_mu_km3_s2"] * 1e9, p["earth_radius_km"] * 1e3, p["mass_kg"], plant.mats[0], row0["r_N_m"],
        row0["v_N_m_s"], q[0:3] / (1.0 + q[3]), x0[dy.IW:dy.IW + 3])          # MRP of the same dcm_BN
    rec = scene.spacecraft.scStateOutMsg.recorder()
    scene.sim.AddModelToTask("task", rec)
    scene.run(float(n_steps))
    sigma = np.asarray(rec.sigma_BN)[-1]
    omega = np.asarray(rec.omega_BN_B)[-1]
    s2 = sigma @ sigma
    q_b = np.array([*(2.0 * sigma / (1.0 + s2)), (1.0 - s2) / (1.0 + s2)])   # MRP -> quaternion
    dq = dcm_from_quat(plant.x[0:4]) @ dcm_from_quat(q_b).T
    angle = 0.5 * float(np.linalg.norm([dq[1, 2] - dq[2, 1], dq[2, 0] - dq[0, 2], dq[0, 1] - dq[1, 0]]))
    print(f"ours vs Basilisk after {n_steps} s: attitude {angle:.2e} rad, rate {np.abs(plant.x[4:7] - omega).max():.2e}")
    assert angle < 1e-6
    np.testing.assert_allclose(plant.x[dy.IW:dy.IW + 3], omega, atol=1e-9)


def test_srp_torque_is_offset_cross_force_and_zero_in_eclipse() -> None:
    """Cannonball SRP: F = -P A (1 + refl) s_hat_B at the cp offset d: T = d x F; nothing in the shadow."""
    pv, geom = _pv(gravity_gradient_enabled=False, aero_enabled=False, magnetic_torque_enabled=False,
                   srp_enabled=True, srp_cp_offset_x_m=0.2, srp_cp_offset_y_m=-0.1, srp_cp_offset_z_m=0.3)
    p = load_params()
    row = np.zeros(dy.NE)
    row[0] = 7.0e6
    row[4] = 7.5e3
    sun = np.array([0.6, -0.64, 0.48])
    row[14:17] = sun
    x = np.zeros(dy.NX)
    x[0:4] = quat_from_dcm(dcm_312(0.3, -0.2, 0.5))
    f = -p["solar_pressure_N_m2"] * p["srp_area_m2"] * (1 + p["srp_reflectivity"]) * (dcm_from_quat(x[0:4]) @ sun)
    expected = np.cross([0.2, -0.1, 0.3], f)
    np.testing.assert_allclose(dy.external_torque_B(x, row, np.zeros(3), pv, geom), expected, rtol=1e-13)
    row[17] = 1.0
    assert np.all(dy.external_torque_B(x, row, np.zeros(3), pv, geom) == 0.0)
