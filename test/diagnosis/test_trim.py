"""Zero-bias trim length against the closed form of seed Eqs. 8-9."""
from __future__ import annotations

import math

import pytest

from magsat_ros.diagnosis.effects import nominal_params
from magsat_ros.diagnosis.trim import zero_bias_boom_length_m


def test_nominal_trim_length_is_the_printed_equations_root():
    p = nominal_params()
    n03, nl3 = p["aero_N0_m3"][2], p["aero_NL_m"][2]
    # N0_3 + N_L3 L^2 = 0 (seed Eqs. 8-9): 6.98 m, the reference sheet's third trim length
    assert zero_bias_boom_length_m(p) == pytest.approx(math.sqrt(-n03 / nl3), abs=1e-6)
    assert zero_bias_boom_length_m(p) == pytest.approx(6.98, abs=0.01)


def test_root_offset_and_linear_term_move_the_root_as_the_quadratic_says():
    p = nominal_params()
    n03, nl3 = p["aero_N0_m3"][2], p["aero_NL_m"][2]
    L0 = math.sqrt(-n03 / nl3)
    assert zero_bias_boom_length_m(p.replace(aero_boom_root_offset_m=1.0)) == pytest.approx(L0 - 1.0, abs=1e-6)
    a = -0.05
    # n03 + a L + nl3 L^2 = 0, positive root
    L = (-a - math.sqrt(a * a - 4 * nl3 * n03)) / (2 * nl3)
    assert zero_bias_boom_length_m(p.replace(aero_boom_linear_m2=a)) == pytest.approx(L, abs=1e-6)
