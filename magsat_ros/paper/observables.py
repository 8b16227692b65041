"""The model's side of the seed's flight statements, one function each: what `magsat paper`'s rows print and what
`magsat reconcile` fits to the flight observations (both call these, so the two can never disagree).

- the trim boom length: the zero of the attitude-independent yaw torque (Eqs. 8-9 for the printed law, plus the
  boom-law and centre-of-mass terms of the effect library; ``core.aerodynamics.zero_bias_boom_length_m``);
- the long-term (slow) motion: 2 pi / |omega_3 - w0| (Eq. 37), counterclockwise when omega_3 > w0;
- the trim point: delta_f (Eq. 36), the declination of the slow motion's centre above NON;
- the integral equilibrium pitch theta_e (Eq. 23 with the series of Eqs. 24-25);
- the singularity: the zero of Eq. 23's denominator on the mission replay;
- the radius of the orbital-frequency loop sqrt(G^2 + A^2) / omega_3 (Eqs. 33-34), which a boom off trim drives.

Orbit conditions: the mean elements (a, e) of a date on the mission replay (``scenarios.elements_on``), P_d
orbit-averaged (``scenarios.rollyaw_conditions``). ROS-free.
"""
from __future__ import annotations

import math
from datetime import datetime, timedelta
from typing import Any, Mapping

import numpy as np

from . import equations as paper
from . import scenarios as S

__all__ = ["model_trim_length_m", "long_motion_period_days", "long_motion_sense", "trim_point_deg",
           "theta_e_deg", "singularity", "orbital_loop_radius_deg"]


def model_trim_length_m(params: Mapping[str, Any]) -> float:
    """The boom length (m) at which the model's yaw bias torque vanishes (NaN: none in the boom's range)."""
    from ..core.aerodynamics import zero_bias_boom_length_m

    return zero_bias_boom_length_m(params)


def long_motion_period_days(params: Mapping[str, Any], a_m: float, e: float, L_m: float) -> float:
    """Period of the slow motion 2 pi / |omega_3 - w0| (Eq. 37) on the mean orbit (a, e), days."""
    return S.rollyaw_conditions(params, a_m, e, L_m).long_period_s / 86400.0


def long_motion_sense(params: Mapping[str, Any], a_m: float, e: float, L_m: float) -> str:
    """'counterclockwise' when omega_3 > w0 (Eqs. 33-34, seen from outside the sphere along +y), else 'clockwise'."""
    c = S.rollyaw_conditions(params, a_m, e, L_m)
    return "counterclockwise" if c.omega3 > c.w0 else "clockwise"


def trim_point_deg(params: Mapping[str, Any], a_m: float, e: float, L_m: float, psi_at_perigee: bool = False
                   ) -> float:
    """delta_f (Eq. 36): the trim point's declination above NON on the mean orbit (a, e), deg; psi* taken at the
    mean altitude (the paper's row) or at perigee."""
    return math.degrees(S.rollyaw_conditions(params, a_m, e, L_m, psi_at_perigee).delta_f)


def orbital_loop_radius_deg(params: Mapping[str, Any], a_m: float, e: float, L_m: float) -> float:
    """Declination radius sqrt(G^2 + A^2) / omega_3 of the clockwise orbital-frequency loop (Eqs. 33-34) with the
    boom at L: zero at trim without products of inertia, growing with the yaw bias off trim, deg."""
    c = S.rollyaw_conditions(params, a_m, e, L_m)
    return math.degrees(math.hypot(c.G, c.A) / c.omega3)


def theta_e_deg(params: Mapping[str, Any], a_m: float, e: float, L_m: float | None = None) -> float:
    """The integral equilibrium pitch angle (Eq. 23, the seed's printed series), deg."""
    return math.degrees(paper.equilibrium_pitch_integral_series_rad(a_m, e, params, L_m=L_m))


def singularity(h: S.MissionHistory, params: Mapping[str, Any], stride: int = 24
                ) -> tuple[datetime, float, float] | None:
    """(date, a_m, e) of the first zero of Eq. 23's denominator on the mission replay ``h``, linearly
    interpolated between the replay's samples; None if it does not cross before reentry. The sign change is
    bracketed on every ``stride``-th sample first, then located among the samples of that bracket (the same
    answer as scanning every sample when the denominator crosses at most once per bracket)."""
    n = len(h.t_s)
    coarse = np.unique(np.r_[np.arange(0, n, max(int(stride), 1)), n - 1])
    d = np.array([paper.eq23_denominator(h.a_m[k], h.e[k], params) for k in coarse])
    idx = np.nonzero(np.diff(np.sign(d)))[0]
    if not idx.size:
        return None
    lo, hi = int(coarse[idx[0]]), int(coarse[idx[0] + 1])
    ks = np.arange(lo, hi + 1)
    d = np.array([paper.eq23_denominator(h.a_m[k], h.e[k], params) for k in ks])
    j = int(np.nonzero(np.diff(np.sign(d)))[0][0])
    k = int(ks[j])
    tz = h.t_s[k] - d[j] * (h.t_s[k + 1] - h.t_s[k]) / (d[j + 1] - d[j])
    return (h.epoch + timedelta(seconds=float(tz)), float(np.interp(tz, h.t_s, h.a_m)),
            float(np.interp(tz, h.t_s, h.e)))
