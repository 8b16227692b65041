"""The zero-bias trim-boom length of a model: where the attitude-independent aerodynamic yaw torque vanishes.

Seed Eqs. 4-12 (coefficient model, ``core.aerodynamics.coefficient_torque_B``) at zero attitude and zero wind
angles leave the bias torque P_d [N0 + N~_L L_eff + N_L L_eff^2]; a centre-of-mass offset adds the drag's lever
arm (``core.aerodynamics.com_offset_torque_B``) with the wind along -x_B. The yaw component is solved for L by
bracketing (scipy brentq) on [0, trim_boom_length_max_m]. Used by the trim-length demonstration: fit a library
effect to flight-like data, then see how far it moves this length (the seed: 4.7 m in flight, 5.7 m in theory,
6.98 m from Eqs. 8-9 as printed).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..core.aerodynamics import aero_coefficients_from_params, coefficient_torque_B, com_offset_torque_B
from ..core.params import Params

__all__ = ["bias_yaw_torque_per_pa", "zero_bias_boom_length_m"]


def bias_yaw_torque_per_pa(params: Params, boom_length_m: float) -> float:
    """Yaw bias torque over dynamic pressure (m^3) at zero attitude and wind angles, boom length L."""
    n0, nl, nj, nl_lin, root, cda, d_b = aero_coefficients_from_params(params)
    t = coefficient_torque_B(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, float(boom_length_m), n0, nl, nj, nl_lin, float(root))
    v_rel_B = np.array([1.0, 0.0, 0.0])   # spacecraft velocity along +x_B: drag along -x_B
    t = t + com_offset_torque_B(1.0, v_rel_B, float(cda), np.asarray(d_b, dtype=float))
    return float(t[2])


def zero_bias_boom_length_m(params: Params) -> float:
    """Boom length (m) that zeroes the yaw bias torque; NaN if there is no root in [0, max length]."""
    hi = float(params["trim_boom_length_max_m"])
    grid = np.linspace(0.0, hi, 121)
    vals = np.array([bias_yaw_torque_per_pa(params, L) for L in grid])
    s = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)
    if s.size == 0:
        return math.nan
    i = int(s[0])
    if vals[i] == 0.0:
        return float(grid[i])
    return float(brentq(lambda L: bias_yaw_torque_per_pa(params, L), grid[i], grid[i + 1], xtol=1e-9))
