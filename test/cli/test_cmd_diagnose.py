"""`magsat flight` / `diagnose` / `validate-diagnosis`: bad input gives one line and exit 2."""
from __future__ import annotations

import pytest

from magsat_ros.cli.main import main


@pytest.mark.parametrize("argv, needle", [
    (["flight", "--effects", "superrotation=9", "-o", "x"], "out of range"),
    (["flight", "--effects", "nonsense", "-o", "x"], "NAME=VALUE"),
    (["flight", "--days", "0", "-o", "x"], "--days"),
    (["diagnose", "no_such_bag"], "no such bag"),
    (["validate-diagnosis", "--cases", "0"], "--cases"),
])
def test_bad_arguments_give_one_line_and_exit_2(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_diagnose_with_figures_on_a_bag_recorded_from_the_graph(tmp_path, ros_domains):
    """docs/DIAGNOSIS.md 4b as a user runs it: `magsat launch --days 0.5 --config
    config/scenario_graph_superrotation.yaml --record BAG`, then `magsat diagnose BAG --figures DIR`. Truth:
    the physics the graph flies (King-Hele super-rotation) against the co-rotating prelaunch model, so the
    documented verdict is "effect superrotation"; the figures are PNG files (their signature)."""
    import json
    import subprocess
    import sys

    pytest.importorskip("rclpy")
    from magsat_ros.core.params import config_dir

    bag, figs = tmp_path / "bag", tmp_path / "figs"
    d = ros_domains.new()
    cmd = [sys.executable, "-m", "magsat_ros.cli.main"]
    scenario = config_dir() / "scenario_graph_superrotation.yaml"
    r = subprocess.run([*cmd, "launch", "--days", "0.5", "--config", str(scenario), "--record", str(bag),
                        "--domain", str(d)], env=ros_domains.env(d), capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-3000:]
    r = subprocess.run([*cmd, "diagnose", str(bag), "--figures", str(figs), "--json"], capture_output=True,
                       text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-3000:]
    rep = json.loads(r.stdout)
    assert rep["verdict"]["verdict"] == "effect superrotation", rep["verdict"]
    pngs = sorted(figs.glob("*.png"))
    assert "residual_vs_phase.png" in {p.name for p in pngs}
    assert sorted(str(p) for p in pngs) == sorted(str(f) for f in rep["figures"])
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
