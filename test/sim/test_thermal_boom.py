"""The truth-only thermal bend of the trim boom (sim/thermal_boom.py).

Truths: scipy solve_ivp of the lag ODE; the core's own constant centre-of-mass-offset torque path (over the first
update interval the bend holds a constant offset, so the run must equal one with that offset as config keys);
and the switch is off by default (no bend object, nothing changes).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from magsat_ros.diagnosis.effects import nominal_params
from magsat_ros.sim import simulate
from magsat_ros.sim.thermal_boom import ThermalBoomBend, bend_series, thermal_lag


def test_thermal_lag_solves_the_first_order_ode():
    t = np.arange(0.0, 3000.0, 60.0)
    f = np.where((t // 600) % 2 == 0, 1.0, -0.5)[:, None] * np.array([[1.0, 0.3]])   # piecewise-constant forcing
    b = thermal_lag(t, f, 400.0)
    for j in range(2):
        def rhs(tt, y):
            k = min(int(np.searchsorted(t, tt, side="right") - 1), t.size - 1)
            return [(f[k, j] - y[0]) / 400.0]
        sol = solve_ivp(rhs, (t[0], t[-1]), [f[0, j]], t_eval=t, rtol=1e-10, atol=1e-12, max_step=10.0)
        np.testing.assert_allclose(b[:, j], sol.y[0], atol=1e-6)


def test_bend_acts_as_the_cores_com_offset_over_an_update_interval():
    p = nominal_params().replace(boom_thermal_bend_cp_shift_m=0.2, boom_thermal_update_s=60.0)
    c0 = bend_series(p, np.array([0.0]))[0]
    assert np.all(np.abs(c0) <= 0.2) and np.any(c0 != 0.0)
    days = 59.0 / 86400.0
    a = simulate(p, days, seeds=[0], record_every=1)
    q = nominal_params().replace(com_offset_x_m=-c0[0], com_offset_z_m=-c0[1])
    b = simulate(q, days, seeds=[0], record_every=1)
    np.testing.assert_allclose(a.q_BN, b.q_BN, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.omega_BN_B_rad_s, b.omega_BN_B_rad_s, rtol=0, atol=1e-15)
    assert not ThermalBoomBend.enabled(nominal_params())     # off by default
