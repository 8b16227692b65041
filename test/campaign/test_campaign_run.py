"""Campaign execution: dispersions really reach the simulation, reruns and batching are bit-identical,
the Parquet file round-trips bit for bit, and a Dask LocalCluster gives the local results bit for bit."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from magsat_ros.campaign import (DispersionNotAppliedError, read_results, rerun_member, run_campaign,
                                 spec_from_dict, write_results)
from magsat_ros.campaign.report import compare_outputs
from magsat_ros.core.params import load_params
from magsat_ros.sim import simulate

DAYS = 1200.0 / 86400.0          # 1200 control steps: long enough for every dispersion to show, short to run
SPEC = {"campaign": {
    "name": "t", "seed": 4242, "members": 5, "batch_size": 2, "days": DAYS, "record_every": 30,
    "dispersions": {
        "inertia_Ixx_kg_m2": {"dist": "normal", "sigma": 1.0},
        "inertia_Ixz_kg_m2": {"dist": "uniform", "low": -2.0, "high": 2.0},
        "atmosphere_density_scale": {"dist": "lognormal", "sigma_ln": 0.3},
        "atmosphere_superrotation_scale": {"dist": "uniform", "low": 0.5, "high": 1.5},
        "trim_boom_length_initial_m": {"dist": "normal", "sigma": 0.05},
        "ir_noise_deg": {"dist": "uniform", "low": 0.03, "high": 0.08},
        "gyro_noise_deg_s": {"dist": "uniform", "low": 0.001, "high": 0.003},
        "initial_roll_deg": {"dist": "normal", "mean": 0.0, "sigma": 0.5},
        "initial_pitch_deg": {"dist": "normal", "mean": 0.0, "sigma": 0.5},
        "initial_yaw_deg": {"dist": "normal", "mean": 0.0, "sigma": 1.0},
    }}}


@pytest.fixture(scope="module")
def spec():
    return spec_from_dict(SPEC)


@pytest.fixture(scope="module")
def local_run(spec):
    return run_campaign(spec)


def test_every_dispersed_parameter_varies_across_the_members(spec, local_run) -> None:
    out = local_run.output
    assert sorted(out.inputs) == sorted(spec.keys)
    for key, v in out.inputs.items():
        assert np.unique(v).size == spec.members, key
        assert local_run.verification[key]["probe_changes_run"] is True


def test_drawn_inputs_reach_the_simulation(spec, local_run) -> None:
    out = local_run.output
    # closed truths at t = 0: the initial attitude (3-1-2 psi, phi, theta of B vs O) and trim boom length are
    # the drawn values themselves
    d2r = math.pi / 180.0
    tol_rad = 1e-12                                 # quaternion round trip of the initial attitude
    np.testing.assert_allclose(out.series["roll_rad"][:, 0], out.inputs["initial_roll_deg"] * d2r, atol=tol_rad)
    np.testing.assert_allclose(out.series["pitch_rad"][:, 0], out.inputs["initial_pitch_deg"] * d2r, atol=tol_rad)
    np.testing.assert_allclose(out.series["yaw_rad"][:, 0], out.inputs["initial_yaw_deg"] * d2r, atol=tol_rad)
    assert np.array_equal(out.series["boom_length_m"][:, 0], out.inputs["trim_boom_length_initial_m"])
    # every member equals an independent single run configured through Params.replace (not member_overrides)
    p = load_params()
    k = 3
    pk = p.replace(**{key: float(v[k]) for key, v in out.inputs.items()})
    ref = simulate(pk, spec.days, seeds=[int(out.sim_seed[k])], record_every=spec.record_every)
    assert np.array_equal(ref.ra_rel_non_rad[0], out.series["ra_rel_non_rad"][k])
    assert np.array_equal(ref.wheel_speed_rpm[0], out.series["wheel_speed_rpm"][k])


def test_dispersed_inertia_alone_changes_the_trajectory(spec) -> None:
    one = dataclasses.replace(spec, members=2, dispersions=tuple(d for d in spec.dispersions
                                                                 if d.key == "inertia_Ixx_kg_m2"))
    out = run_campaign(one).output
    assert out.inputs["inertia_Ixx_kg_m2"][0] != out.inputs["inertia_Ixx_kg_m2"][1]
    # the same noise seeds at the nominal inertia: only the inertia differs, and the trajectory changes
    p = load_params()
    nominal = simulate(p, one.days, seeds=[int(s) for s in out.sim_seed], record_every=one.record_every)
    for b in range(2):
        assert not np.array_equal(nominal.ra_rel_non_rad[b], out.series["ra_rel_non_rad"][b])


@pytest.mark.parametrize("key, d, words", [
    ("srp_area_m2", {"dist": "uniform", "low": 2.0, "high": 4.0}, "bit-identical"),       # SRP is off
    ("orbit_inclination_deg", {"dist": "normal", "sigma": 0.1}, "environment table"),     # shared env
    ("control_period_s", {"dist": "uniform", "low": 0.5, "high": 2.0}, "time step"),      # shared step
    ("mass_kg", {"dist": "normal", "sigma": 5.0}, "bit-identical"),                        # unused by the dynamics
])
def test_a_dispersion_the_simulator_ignores_is_an_error(spec, key, d, words) -> None:
    s = spec_from_dict({"campaign": {**SPEC["campaign"], "members": 3, "dispersions": {key: d}}})
    with pytest.raises(DispersionNotAppliedError) as exc:
        run_campaign(s)
    assert f"dispersions.{key}" in str(exc.value) and words in str(exc.value)


def test_rerun_of_any_member_is_bit_identical(spec, local_run) -> None:
    for k in (1, 4):                                   # inside a full batch, and alone in the last batch
        assert compare_outputs(rerun_member(spec, k), local_run.output.take([k])) == []


def test_batch_size_does_not_change_any_member(spec, local_run) -> None:
    other = run_campaign(dataclasses.replace(spec, batch_size=3))
    assert other.n_batches == 2 and local_run.n_batches == 3
    assert compare_outputs(other.output, local_run.output) == []


def test_parquet_round_trip_is_bit_identical(tmp_path: Path, spec, local_run) -> None:
    import pyarrow.parquet as pq

    path = write_results(local_run, tmp_path / "t.parquet")
    back = read_results(path)
    assert compare_outputs(back.output, local_run.output) == []
    assert back.spec.as_dict() == spec.as_dict()
    table = pq.read_table(path)
    assert table.num_rows == spec.members                       # one row per member, ONE file
    assert {"member", "sim_seed", "input.inertia_Ixx_kg_m2", "metric.dump_count", "series.t_s",
            "series.ra_rel_non_rad"} <= set(table.column_names)


def test_dask_local_cluster_equals_the_local_run(spec, local_run) -> None:
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        remote = run_campaign(spec, scheduler=client)
    assert remote.scheduler.startswith("inproc://")
    assert compare_outputs(remote.output, local_run.output) == []


def test_pitch_axis_excursion_is_the_closed_form_of_the_euler_angles(local_run) -> None:
    # +y_B . y_O = C_BO[1, 1] = cos(phi) cos(psi) for the 3-1-2 sequence (psi, phi, theta), and y_O = NON
    s = local_run.output.series
    closed = np.arccos(np.clip(np.cos(s["roll_rad"]) * np.cos(s["yaw_rad"]), -1.0, 1.0))
    arccos_resolution_rad = 1e-7          # arccos near 1 resolves sqrt(2 eps) ~ 2e-8 rad
    np.testing.assert_allclose(s["pitch_axis_excursion_rad"], closed, rtol=0, atol=arccos_resolution_rad)
    m = local_run.output.metrics
    assert np.array_equal(m["pitch_axis_excursion_max_deg"], np.max(s["pitch_axis_excursion_rad"] * 180 / np.pi, axis=1))
