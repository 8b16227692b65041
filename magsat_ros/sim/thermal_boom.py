"""Thermal bend of the trim boom: a truth-only physical effect (off by default), honoured by ``sim.simulate``.

A thin-walled STEM boom lit from the side heats on its sunlit side, expands there and bows away from the Sun;
the bend follows the Sun's illumination across the boom through the boom's thermal lag. Its aerodynamic effect
is a shift of the boom's centre of pressure across the boom, i.e. a change of the aerodynamic moment arm of the
drag: this module models it as a time-varying centre-of-mass offset from the aerodynamic reference point (the
core's ``com_offset`` torque, -d x F_drag, ``core.aerodynamics.com_offset_torque_xyz``).

Model (config keys, all *assumed*; ``boom_thermal_bend_cp_shift_m`` = 0 switches it off):

* forcing f(t) = (1 - eclipse(t)) (s_x, 0, s_z): the Sun's unit vector in the orbit frame O (``core.frames.dcm_ON``)
  without its component along the boom (the trim boom lies along the body / orbit y axis; attitude within a few
  degrees of O, so O stands for B here); zero in the Earth's shadow (cylindrical shadow, ``core.orbit``);
* bend b(t): first-order thermal lag, db/dt = (f - b) / tau (``boom_thermal_time_constant_s``), advanced exactly
  for piecewise-constant forcing over each update interval (``boom_thermal_update_s``) and started one orbit
  before t = 0 from b = f (so t = 0 is already near the periodic regime);
* centre-of-pressure shift c(t) = -A b(t) (away from the Sun), A = ``boom_thermal_bend_cp_shift_m``; the
  simulator's centre-of-mass offset is d(t) = d_0 - c(t) (moving the reference point by c moves the centre of mass
  by -c relative to it), held constant over each update interval.

After each eclipse exit the forcing switches on and the bend builds up with the time constant tau: the transient
of the issue's "thermal boom bend at eclipse exit". In Magsat's dawn-dusk orbit without eclipses the Sun's
across-boom component turns once per orbit in O, and the bend with it: a once-per-orbit, lagged moment.

The graph's plant node does not model it (truth for `magsat flight`, i.e. the batched simulator, only).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..core.dynamics import P_DCOM

__all__ = ["ThermalBoomBend", "bend_series", "thermal_lag"]


def bend_series(params: Any, t_s: np.ndarray) -> np.ndarray:
    """Centre-of-pressure shift c(t) (m, body x and z, shape (T, 2)) on the update times t_s (increasing)."""
    from ..core import orbit as orb
    from ..core.environment import orbit_track
    from ..core.frames import dcm_ON

    A = float(params["boom_thermal_bend_cp_shift_m"])
    tau = float(params["boom_thermal_time_constant_s"])
    t = np.asarray(t_s, dtype=float)
    el = orb.elements_from_params(params)
    period = orb.period_s(el.a_m, el.mu_m3_s2)
    dt_u = float(params["boom_thermal_update_s"])
    n_pre = int(math.ceil(period / dt_u))
    tt = np.concatenate([t[0] - dt_u * np.arange(n_pre, 0, -1), t])
    if params["orbit_drag_decay_enabled"] and tt[0] < 0.0:
        tt = tt[n_pre:]
        n_pre = 0
    tr = orbit_track(params, tt)
    sun = orb.sun_unit_N(params.epoch, tt)
    ecl = np.asarray(orb.in_eclipse_cylindrical(tr["r"], sun, float(params["earth_radius_km"]) * 1e3), dtype=float)
    f = np.empty((tt.size, 2))
    for k in range(tt.size):
        s_O = dcm_ON(np.ascontiguousarray(tr["r"][k]), np.ascontiguousarray(tr["v"][k])) @ sun[k]
        f[k] = (1.0 - ecl[k]) * np.array([s_O[0], s_O[2]])
    return -A * thermal_lag(tt, f, tau)[n_pre:]


def thermal_lag(t_s: np.ndarray, f: np.ndarray, tau_s: float) -> np.ndarray:
    """First-order lag db/dt = (f - b) / tau with f held constant over [t_{k-1}, t_k) (exact step), b(t_0) = f_0."""
    b = np.empty_like(np.asarray(f, dtype=float))
    b[0] = f[0]
    for k in range(1, len(t_s)):
        a = math.exp(-(t_s[k] - t_s[k - 1]) / tau_s)
        b[k] = f[k - 1] + (b[k - 1] - f[k - 1]) * a     # exact for the forcing held over [t_{k-1}, t_k)
    return b


class ThermalBoomBend:
    """Applies the bend to a run's per-member physics vectors at its update steps (``simulate``'s loop).

    ``pv (B, NPV)`` gets ``pv[:, P_DCOM + {0, 2}] = d0 - c(t_k)``; ``next_step`` is the next update step.
    """

    def __init__(self, params: Any, pv: np.ndarray, dt: float, n_steps: int) -> None:
        self.every = max(int(round(float(params["boom_thermal_update_s"]) / float(dt))), 1)
        self.steps = np.arange(0, n_steps + 1, self.every)
        self.shift = bend_series(params, self.steps * float(dt))
        self.d0 = pv[:, P_DCOM:P_DCOM + 3].copy()
        self.i = 0

    @staticmethod
    def enabled(params: Any) -> bool:
        return float(params["boom_thermal_bend_cp_shift_m"]) != 0.0

    @property
    def next_step(self) -> float:
        return float(self.steps[self.i]) if self.i < self.steps.size else math.inf

    def apply(self, k: int, pv: np.ndarray, force: bool = False) -> None:
        """The bend in force at step k (the last update at or before k)."""
        moved = False
        while self.i < self.steps.size and self.steps[self.i] <= k:
            self.i += 1
            moved = True
        if not (moved or force) or self.i == 0:
            return
        c = self.shift[self.i - 1]
        pv[:, P_DCOM] = self.d0[:, 0] - c[0]
        pv[:, P_DCOM + 2] = self.d0[:, 2] - c[1]
