"""Plant + FlightLogic stepped from Python == the fused batch kernel, bit for bit; batch member == single run."""
from __future__ import annotations

import numpy as np

from magsat_ros.core.flight_logic import FlightLogic
from magsat_ros.core.params import load_params
from magsat_ros.sim import Plant, simulate

from magsat_ros.sim.plant import CHUNK_STEPS

# >= 1000 control steps (the ROS lockstep equivalence test relies on this), across an environment/noise chunk
# boundary and several of simulate's noise blocks
N_STEPS = CHUNK_STEPS + 300


def test_plant_loop_is_bit_identical_to_simulate() -> None:
    p = load_params()
    commands = [(300.0, "pitch_bias_deg", 2.0), (600.0, "dump_band_rpm", 5000.0), (700.0, "boom_length_m", 4.9)]
    res = simulate(p, N_STEPS / 86400.0, seeds=[11], record_every=1, commands=commands + [(CHUNK_STEPS - 2.0, "coils_enabled", False)])
    plant = Plant(p, seed=11)
    fl = FlightLogic(p)
    sched = list(commands) + [(CHUNK_STEPS - 2.0, "coils_enabled", False)]
    q = np.empty((N_STEPS + 1, 4))
    w = np.empty((N_STEPS + 1, 3))
    h = np.empty(N_STEPS + 1)
    meas = np.empty((N_STEPS, 4))
    verdicts = []
    for k in range(N_STEPS):
        tr = plant.truth()
        q[k], w[k], h[k] = tr["q_BN"], tr["omega_BN_B_rad_s"], tr["h_wheel_Nms"]
        while sched and sched[0][0] <= plant.time_s:
            _, name, value = sched.pop(0)
            verdicts.append(fl.apply_command(name, value))
        meas[k] = plant.measure()
        act = fl.step(plant.time_s, meas[k][None], plant.ephemeris()[None])[0]
        plant.step(act)
    tr = plant.truth()
    q[N_STEPS], w[N_STEPS], h[N_STEPS] = tr["q_BN"], tr["omega_BN_B_rad_s"], tr["h_wheel_Nms"]
    assert np.array_equal(res.q_BN[0], q)
    assert np.array_equal(res.omega_BN_B_rad_s[0], w)
    assert np.array_equal(res.h_wheel_Nms[0], h)
    assert np.array_equal(res.meas[0, :N_STEPS], meas)
    assert [v["accepted"] for v in res.command_verdicts] == [v[0] for v in verdicts] == [True, False, True, True]
    assert np.array_equal(res.final_x[0, 8], plant.x[8])        # boom moved toward 4.9 m identically


def test_batch_member_equals_single_run() -> None:
    """Members with their own seeds and parameters equal single runs with those seeds and parameters."""
    p = load_params()
    days = 600 / 86400.0
    ov = {"inertia_Ixz_kg_m2": np.array([0.0, -1.5, 1.0]), "atmosphere_density_scale": np.array([1.0, 2.0, 0.5]),
          "ir_pitch_bias_deg": np.array([0.0, 0.1, -0.2]), "boom_length_cmd_m": np.array([4.7, 5.5, 4.0])}
    batch = simulate(p, days, seeds=[1, 2, 3], member_overrides=ov, record_every=7)
    for i in range(3):
        one = simulate(p, days, seeds=[[1, 2, 3][i]], record_every=7,
                       member_overrides={k: v[i:i + 1] for k, v in ov.items()})
        assert np.array_equal(batch.q_BN[i], one.q_BN[0])
        assert np.array_equal(batch.meas[i], one.meas[0], equal_nan=True)
        assert np.array_equal(batch.final_x[i], one.final_x[0])
    assert not np.array_equal(batch.meas[0], batch.meas[1], equal_nan=True)


def test_plant_loop_with_faults_is_bit_identical_to_simulate() -> None:
    """The same fault schedule (every kind that acts on the vectors or the state) in Plant and simulate."""
    p = load_params()
    n = 1500
    faults = [{"at": 50.0, "for": 200.0, "fault": "gyro_drift", "rate_deg_s_per_s": 1e-5},
              {"at": 100.0, "for": 100.0, "fault": "coil_stuck_on", "axis": "y", "dipole_A_m2": 30.0},
              {"at": 150.0, "for": 60.0, "fault": "ir_interference", "pitch_deg": 2.0, "shape": "triangle"},
              {"at": 300.0, "for": 40.0, "fault": "dropout", "sensor": "ir"},
              {"at": 320.0, "for": 30.0, "fault": "dropout", "sensor": "tach"},
              {"at": 400.0, "for": 300.0, "fault": "wheel_friction_rise", "viscous_Nm_s": 0.002},
              {"at": 500.0, "for": 200.0, "fault": "boom_jam"},
              {"at": 800.0, "for": 300.0, "fault": "wheel_stuck"},
              {"at": 1200.0, "fault": "ir_bias", "pitch_deg": 0.5},
              {"at": 1300.0, "for": 50.0, "fault": "gyro_bias_step", "step_deg_s": 0.01}]
    commands = [(450.0, "boom_length_m", 4.9)]
    res = simulate(p, n / 86400.0, seeds=[4], commands=commands, faults=faults)
    plant = Plant(p, seed=4, faults=faults)
    fl = FlightLogic(p)
    sched = list(commands)
    q = np.empty((n + 1, 4))
    meas = np.empty((n, 4))
    for k in range(n):
        q[k] = plant.x[0:4]
        while sched and sched[0][0] <= plant.time_s:
            _, name, value = sched.pop(0)
            fl.apply_command(name, value)
        meas[k] = plant.measure()
        plant.step(fl.step(plant.time_s, meas[k][None], plant.ephemeris()[None])[0])
    q[n] = plant.x[0:4]
    assert np.array_equal(res.q_BN[0], q)
    assert np.array_equal(res.meas[0, :n], meas, equal_nan=True)
    assert np.isnan(meas[300:340, 1]).all() and np.isnan(meas[320:350, 3]).all()
    assert np.array_equal(res.final_x[0], plant.x)
    assert res.meta["fault_events"] == plant.fault_events
    assert len(plant.fault_events) == 2 * len(faults) - 1
