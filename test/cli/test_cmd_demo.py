"""`magsat demo` with a tiny span: every step runs and leaves what the README says it leaves.

Truths: the step count the asked span gives (the graph bag holds one truth message per step, step 0 included),
the manifest of the flight data (what was flown: super-rotation), PNG signatures of the figures.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from magsat_ros.bag.digest import bag_digest
from magsat_ros.bag.info import bag_info
from magsat_ros.core.params import load_params

pytest.importorskip("rclpy")

DAYS = 0.001            # 86 lockstep steps of 1 s
FLIGHT_DAYS = 0.35       # the diagnoser's shortest flight with the default 40 % held out: 2 training arcs + 1
PNG = b"\x89PNG\r\n\x1a\n"


def test_demo_with_a_tiny_span_leaves_the_bag_the_paper_figures_and_the_diagnosis(tmp_path: Path,
                                                                                  ros_domains) -> None:
    d = ros_domains.new()
    r = subprocess.run([sys.executable, "-m", "magsat_ros.cli.main", "demo", "--days", str(DAYS), "--flight-days",
                        str(FLIGHT_DAYS), "--quick", "--out", str(tmp_path)], env=ros_domains.env(d),
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-3000:])
    (run,) = tmp_path.glob("run_*")
    n = int(round(DAYS * 86400 / float(load_params()["control_period_s"])))
    assert not bag_info(run / "graph_bag")["truncated"]
    # distinct truth states (lockstep re-sends collapsed): steps 0..n
    assert bag_digest(run / "graph_bag")["topics"]["/magsat/truth/odom"]["count"] == n + 1
    man = json.loads((run / "flight_manifest.json").read_text())
    assert "superrotation" in json.dumps(man)
    for sub in ("paper", "diagnosis"):
        pngs = list((run / sub).glob("*.png"))
        assert pngs and all(p.read_bytes()[:8] == PNG for p in pngs), sub
    assert "magsat demo: done" in r.stdout
