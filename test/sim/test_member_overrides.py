"""Per-member overrides reach the member's physics, sensors and logic (and only that member)."""
from __future__ import annotations

import numpy as np
import pytest

from magsat_ros.core import dynamics as dy
from magsat_ros.core import sensors as se
from magsat_ros.core.params import load_params
from magsat_ros.sim import simulate
from magsat_ros.sim.batch import member_params_list

# (key, override value, where it must show up: (vector, index, expected) or None for run-level checks)
CASES = [
    ("inertia_Ixx_kg_m2", 25.0, ("pv", dy.P_I + 0, 25.0)),
    ("inertia_Iyy_kg_m2", 310.0, ("pv", dy.P_I + 4, 310.0)),
    ("inertia_Izz_kg_m2", 295.0, ("pv", dy.P_I + 8, 295.0)),
    ("inertia_Ixy_kg_m2", 0.7, ("pv", dy.P_I + 1, 0.7)),
    ("inertia_Ixz_kg_m2", -1.5, ("pv", dy.P_I + 2, -1.5)),
    ("inertia_Iyz_kg_m2", 0.4, ("pv", dy.P_I + 5, 0.4)),
    ("atmosphere_density_scale", 2.0, ("pv", dy.P_DENS, 2.0)),
    ("atmosphere_superrotation_scale", 0.5, ("pv", dy.P_SUPER, 0.5)),
    ("com_offset_z_m", 0.05, ("pv", dy.P_DCOM + 2, 0.05)),
    ("residual_dipole_x_A_m2", 1.5, ("pv", dy.P_MRES, 1.5)),
    ("coil_gain_error_fraction", 0.1, ("pv", dy.P_GERR, 0.1)),
    ("wheel_friction_viscous_Nm_s", 1e-6, ("pv", dy.P_FVISC, 1e-6)),
    ("wheel_friction_coulomb_Nm", 1e-4, ("pv", dy.P_FCOUL, 1e-4)),
    ("aero_boom_linear_m2", 0.01, ("pv", dy.P_NLLIN + 2, 0.01)),
    ("aero_boom_root_offset_m", 0.3, ("pv", dy.P_ROOT, 0.3)),
    ("ir_noise_deg", 0.5, ("sp", se.S_IRSIG, np.radians(0.5) / 5.0)),
    ("ir_pitch_bias_deg", 0.2, ("sp", se.S_PITCHB, np.radians(0.2))),
    ("gyro_bias_deg_s", 0.01, ("sp", se.S_GB, np.radians(0.01))),
]


@pytest.mark.parametrize("key,value,where", CASES)
def test_override_reaches_member_vector(key: str, value: float, where: tuple) -> None:
    p = load_params()
    plist, _ = member_params_list(p, 2, {key: np.array([p[key], value])})
    vec = dy.physics_vector if where[0] == "pv" else se.sensor_vector
    v0, v1 = vec(plist[0]), vec(plist[1])
    assert v1[where[1]] == pytest.approx(where[2], rel=1e-12)
    assert v0[where[1]] != v1[where[1]]


def test_run_level_overrides_change_only_their_member() -> None:
    """Initial attitude, initial/commanded boom, SRP scale, wheel speed: member 1 differs, member 0 is nominal."""
    p = load_params()
    days = 120 / 86400.0
    base = simulate(p, days, seeds=[1], record_every=10)
    ov = {"initial_roll_deg": [0.0, 2.0], "trim_boom_length_initial_m": [4.7, 5.0],
          "boom_length_cmd_m": [4.7, 5.5], "srp_scale": [0.0, 50.0], "wheel_speed_initial_rpm": [1500.0, 1520.0]}
    res = simulate(p, days, seeds=[1, 1], member_overrides=ov, record_every=10)
    assert np.array_equal(res.q_BN[0], base.q_BN[0])
    assert res.euler_BO_rad[1, 0, 1] == pytest.approx(np.radians(2.0), abs=1e-12)
    assert res.boom_length_m[1, 0] == 5.0
    assert res.boom_length_m[1, 3] == pytest.approx(min(5.5, 5.0 + p["trim_boom_rate_m_s"] * 30.0), abs=1e-12)
    assert res.boom_length_m[1, -1] == pytest.approx(min(5.5, 5.0 + p["trim_boom_rate_m_s"] * 120.0), abs=1e-12)
    assert abs(res.wheel_speed_rpm[1, 0] - 1520.0) < 1e-9
