"""`magsat sim`: the saved arrays are the simulator's arrays; bad arguments give one line and exit 2."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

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
