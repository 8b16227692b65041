"""`magsat sim`: the saved arrays are the simulator's arrays; bad arguments give one line and exit 2."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from magsat_ros.cli.main import main
from magsat_ros.core.params import load_params
from magsat_ros.sim import simulate


def test_sim_out_equals_direct_simulation(tmp_path, capsys) -> None:
    out = tmp_path / "run.npz"
    assert main(["sim", "--days", "0.005", "--seed", "3", "--batch", "2", "--record-every", "5",
                 "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    direct = simulate(load_params(), 0.005, seeds=[3, 4], record_every=5)
    with np.load(out) as z:
        assert np.array_equal(z["q_BN"], direct.q_BN)
        assert np.array_equal(z["wheel_speed_rpm"], direct.wheel_speed_rpm)
        assert list(z["seeds"]) == [3, 4]
    assert [m["seed"] for m in rep["members"]] == [3, 4]
    assert rep["members"][1]["dump_count"] == int(direct.counts["dump_starts"][1])
    assert rep["steps"] == 432


def test_sim_bad_arguments_one_line_exit_2() -> None:
    for argv, key in ((["--days", "500"], "--days"), (["--batch", "0"], "--batch"),
                      (["--out", "x.txt"], "--out"), (["--config", "no/such.yaml"], "no/such.yaml")):
        r = subprocess.run([sys.executable, "-m", "magsat_ros.cli.main", "sim", *argv], capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and key in lines[0], r.stderr


def test_sim_faults_option(tmp_path, capsys) -> None:
    """--faults FILE: the same arrays as simulate(faults=...); a bad entry: one line naming it, exit 2."""
    good = tmp_path / "f.yaml"
    good.write_text("faults:\n  - {at: 100.0, for: 50.0, fault: boom_jam}\n"
                    "  - {at: 120.0, fault: coil_stuck_off, axis: x}\n")
    out = tmp_path / "run.npz"
    assert main(["sim", "--days", "0.003", "--seed", "1", "--record-every", "1", "--faults", str(good),
                 "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert [(e["t_s"], e["fault"], e["phase"]) for e in rep["fault_events"]] == [
        (100.0, "boom_jam", "start"), (120.0, "coil_stuck_off", "start"), (150.0, "boom_jam", "end")]
    from magsat_ros.core.faults import load_faults
    direct = simulate(load_params(), 0.003, seeds=[1], record_every=1, faults=load_faults(good))
    with np.load(out) as z:
        assert np.array_equal(z["q_BN"], direct.q_BN)
    bad = tmp_path / "bad.yaml"
    bad.write_text("faults:\n  - {at: 10.0, for: -3.0, fault: wheel_stuck}\n")
    r = subprocess.run([sys.executable, "-m", "magsat_ros.cli.main", "sim", "--faults", str(bad)],
                       capture_output=True, text=True, timeout=300)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "entry 1 (wheel_stuck): negative duration" in lines[0], r.stderr


FAST_DECAY = dict(orbit_perigee_altitude_km=350.0, orbit_apogee_altitude_km=380.0, orbit_drag_decay_enabled=True,
                  orbit_cd_area_over_mass_m2_kg=1.0, magnetic_model="dipole", atmosphere_density_model="exponential")


def test_sim_ends_at_the_reentry_with_one_line_naming_the_date(tmp_path, capsys) -> None:
    """A fast-decaying orbit: the run asked for 2 days ends at the reentry (``orbit.reentry``, checked against the
    lifetime quadrature in test/core/test_orbit.py), at the last step whose environment tables lie before it, with
    finite states to the end, and says so in one line."""
    import math

    from magsat_ros.core.environment import tabulation_reach_s
    from magsat_ros.core.orbit import reentry

    cfg = tmp_path / "decay.yaml"
    cfg.write_text("/**:\n  ros__parameters:\n" + "".join(f"    {k}: {json.dumps(v)}\n" for k, v in FAST_DECAY.items()))
    p = load_params(cfg)
    t_life = reentry(p, 2 * 86400.0).t_s
    assert t_life < 2 * 86400.0
    out = tmp_path / "run.npz"
    assert main(["sim", "--days", "2", "--config", str(cfg), "--record-every", "600", "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["reentry"]["t_s"] == t_life
    with np.load(out) as z:
        assert np.all(np.isfinite(z["q_BN"])) and np.all(np.isfinite(z["wheel_speed_rpm"]))
    dt = p["control_period_s"]
    assert rep["steps"] == math.floor((t_life - tabulation_reach_s(p)) / dt)
    assert main(["sim", "--days", "2", "--config", str(cfg), "--record-every", "600"]) == 0
    text = capsys.readouterr().out
    assert "reentry: the mean altitude fell to 150 km" in text and rep["reentry"]["utc"][:10] in text
