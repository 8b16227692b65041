"""The structure-of-arrays batch kernel (sim/soa.py) against the scalar kernel it replaces (batch._run_segment,
member after member through plant.member_step, the code the ROS plant node runs).

Truth: the scalar kernel. Both evaluate the same IEEE operations in the same order (no fast-math, so no fused
multiply-add or reassociation), so the tolerance is zero: every recorded array is bit-identical.
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from magsat_ros.core.errors import ParameterError
from magsat_ros.core.params import load_params
from magsat_ros.sim.batch import simulate, use_kernel

FIELDS = ("q_BN", "omega_BN_B_rad_s", "h_wheel_Nms", "boom_length_m", "meas", "act", "fsw_state", "final_x")

# every effect and flight-logic branch, member by member: torques on/off and both aero models, super-rotation
# scales (the per-lane wind path), SRP, a centre-of-mass offset, all three fsw modes, coils off, tight dump band
# and roll-yaw bound, a wheel far from nominal (dumps), large initial attitude errors (roll-yaw windows)
N = 12
OVERRIDES = {
    "inertia_Ixz_kg_m2": np.linspace(-2.0, 2.0, N),
    "atmosphere_superrotation_scale": [1.0, 0.0, 1.5, 1.0, 1.0, 0.7, 1.0, 1.0, 1.2, 1.0, 1.0, 1.0],
    "aero_model": ["coefficient"] * 9 + ["panel", "coefficient", "panel"],
    "gravity_gradient_enabled": [True] * 10 + [False, True],
    "magnetic_torque_enabled": [True] * 7 + [False] + [True] * 4,
    "aero_enabled": [True] * 6 + [False] + [True] * 5,
    "com_offset_x_m": [0.0, 0.05, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "fsw_mode": ["mission"] * 8 + ["pitch_only", "standby", "mission", "mission"],
    "coils_enabled": [True] * 5 + [False] + [True] * 6,
    "dump_band_rpm": [150.0, 10.0, 20.0, 150.0, 15.0, 10.0, 150.0, 30.0, 10.0, 150.0, 10.0, 150.0],
    "rollyaw_error_bound_deg": [2.0, 0.1, 0.1, 0.2, 2.0, 0.1, 0.3, 0.1, 2.0, 2.0, 0.1, 0.5],
    "initial_roll_deg": [0.0, 5.0, -8.0, 3.0, 0.0, 10.0, -4.0, 6.0, 0.0, 2.0, 7.0, -3.0],
    "initial_yaw_deg": [0.0, 4.0, 6.0, -5.0, 0.0, 3.0, 2.0, -6.0, 1.0, 0.0, 5.0, 2.0],
    "srp_scale": [0.0, 1.0, 0.0, 5.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0],
    "wheel_speed_initial_rpm": [1500.0, 1700.0, 1300.0, 1500.0, 1650.0, 1400.0, 1500.0, 1800.0, 1200.0, 1500.0,
                                1600.0, 1500.0],
}
FAULTS = [
    {"at": 300.0, "for": 400.0, "fault": "ir_interference", "roll_deg": 3.0, "pitch_deg": -2.0, "shape": "half_sine"},
    {"at": 900.0, "for": 200.0, "fault": "dropout", "sensor": "ir"},
    {"at": 1000.0, "for": 50.0, "fault": "dropout", "sensor": "tach"},
    {"at": 1200.0, "for": 300.0, "fault": "dropout", "sensor": "gyro"},
    {"at": 1500.0, "for": 900.0, "fault": "gyro_drift", "rate_deg_s_per_s": 0.0005},
    {"at": 1600.0, "for": 500.0, "fault": "coil_stuck_on", "axis": "z", "dipole_A_m2": 30.0},
    {"at": 2000.0, "for": 600.0, "fault": "coil_stuck_off", "axis": "y"},
    {"at": 2500.0, "for": 400.0, "fault": "wheel_stuck"},
    {"at": 3000.0, "for": 700.0, "fault": "wheel_friction_rise", "viscous_Nm_s": 0.002, "coulomb_Nm": 0.001},
    {"at": 3200.0, "for": 800.0, "fault": "boom_jam"},
    {"at": 3500.0, "fault": "ir_bias", "roll_deg": 0.5, "pitch_deg": -0.3},
    {"at": 4000.0, "for": 300.0, "fault": "gyro_bias_step", "step_deg_s": 0.01},
]
COMMANDS = [(100.0, "boom_length_m", 5.5), (3100.0, "boom_length_m", 4.2), (2000.0, "pitch_bias_deg", 1.5),
            (4500.0, "fsw_mode", "pitch_only"), (5000.0, "fsw_mode", "mission"), (2200.0, "dump_band_rpm", 12.0)]
DAYS = 6000.0 / 86400.0


def _run(kernel: str, seeds, overrides, faults=FAULTS, commands=COMMANDS):
    with use_kernel(kernel):
        return simulate(load_params(), DAYS, seeds=seeds, member_overrides=overrides, record_every=1,
                        faults=faults, commands=commands)


@pytest.fixture(scope="module")
def pair():
    seeds = list(range(100, 100 + N))
    return _run("soa", seeds, OVERRIDES), _run("scalar", seeds, OVERRIDES)


def test_soa_bit_identical_to_scalar_kernel_every_branch(pair) -> None:
    new, old = pair
    assert new.meta["kernel"] == "soa" and old.meta["kernel"] == "scalar"
    for f in FIELDS:
        a, b = getattr(new, f), getattr(old, f)
        assert np.array_equal(a, b, equal_nan=True), f
    for key in old.counts:
        assert np.array_equal(new.counts[key], old.counts[key], equal_nan=True), key
    # the branches were taken: dumps, X/Z and Y coil firing, NaN measurements held, the standby member idle,
    # roll-yaw windows of both kinds
    assert (old.counts["dump_starts"] > 0).sum() >= 3
    act = old.act
    assert np.any(act[:, :, 2] != 0.0) and np.any(act[:, :, 1] != 0.0)
    assert np.isnan(old.meas[:, :, 0]).any() and np.isnan(old.meas[:, :, 2]).any() and np.isnan(old.meas[:, :, 3]).any()
    assert np.all(act[9, :4500, :4] == 0.0)         # standby until the mode command at 4500 s: idle


def test_member_alone_equals_member_in_mixed_batch(pair) -> None:
    """Members taking different branches at the same step (modes, dumps, coils, aero models) give, each alone,
    the numbers they give side by side in a block."""
    new, _ = pair
    for m in (1, 5, 9, 11):
        ov = {k: [v[m]] for k, v in OVERRIDES.items()}
        for kernel in ("soa", "scalar"):
            alone = _run(kernel, [100 + m], ov)
            for f in FIELDS:
                assert np.array_equal(getattr(alone, f)[0], getattr(new, f)[m], equal_nan=True), (m, kernel, f)


@pytest.mark.parametrize("batch", [0, -3, 10 ** 9])
def test_bad_batch_size_names_the_limit(batch) -> None:
    with pytest.raises(ParameterError) as e:
        simulate(load_params(), 1.0, seeds=[0], batch=batch)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("batch:") and "[1, " in msg


@pytest.mark.parametrize("argv,limit", [(["--batch", "0"], "[1, "), (["--batch", "-2"], "[1, "),
                                        (["--batch", "4096", "--days", "100", "--record-every", "1"], "GB")])
def test_cli_bad_batch_one_line_exit_2_nothing_written(tmp_path, argv, limit) -> None:
    out = tmp_path / "x.npz"
    r = subprocess.run([sys.executable, "-m", "magsat_ros.cli.main", "sim", *argv, "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "--batch" in lines[0] and limit in lines[0], r.stderr
    assert not out.exists() and r.stdout == ""
