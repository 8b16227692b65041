"""The zero-bias trim-boom length of a model: where the attitude-independent aerodynamic yaw torque vanishes.

Seed Eqs. 4-12 (coefficient model, ``core.aerodynamics.coefficient_torque_B``) at zero attitude and zero wind
angles leave the bias torque P_d [N0 + N~_L L_eff + N_L L_eff^2]; a centre-of-mass offset adds the drag's lever
arm (``core.aerodynamics.com_offset_torque_B``) with the wind along -x_B. The computation lives in
``core.aerodynamics`` (``bias_torque_per_pa_m3``, ``zero_bias_boom_length_m``), shared with the seed's analyses
(`magsat paper`, `magsat reconcile`). Used by the trim-length demonstration: fit a library effect to flight-like
data, then see how far it moves this length (the seed: 4.7 m in flight, 5.7 m in theory, 6.98 m from Eqs. 8-9).
"""
from __future__ import annotations

from ..core.aerodynamics import bias_torque_per_pa_m3, zero_bias_boom_length_m
from ..core.params import Params

__all__ = ["bias_yaw_torque_per_pa", "zero_bias_boom_length_m"]


def bias_yaw_torque_per_pa(params: Params, boom_length_m: float) -> float:
    """Yaw bias torque over dynamic pressure (m^3) at zero attitude and wind angles, boom length L."""
    return float(bias_torque_per_pa_m3(params, boom_length_m)[2])
