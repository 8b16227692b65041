"""``magsat launch --composed``: every node in one process, the same DDS graph.

Each graph on its own ROS domain from the test suite's allocator (test/conftest.py), localhost discovery. The truth: the separate-process graph's bag, its digest and its
truth samples (what another process receives on the truth topic). The separate-process bag is the session's
recorded lockstep run ``a`` (``recorded_lockstep_runs``, test/conftest.py; also checked by test/bag/), so that
graph is started once for both.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from magsat_ros.core.params import load_params

HERE = Path(__file__).resolve().parent
PROBE = HERE.parent / "nodes" / "probe.py"
PY = sys.executable
DAYS = 0.001                          # 86 lockstep steps, the span of the session's recorded runs


def _launch(ros_domains, domain: int, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([PY, "-m", "magsat_ros.cli.main", "launch", "--days", str(DAYS), "--domain", str(domain),
                           *extra], env=ros_domains.env(domain), capture_output=True, text=True, timeout=300)


def test_composed_bag_digest_equals_separate_processes_and_another_process_receives_the_truth(
        tmp_path, ros_domains, recorded_lockstep_runs):
    from magsat_ros.bag import bag_digest

    n = int(round(DAYS * 86400 / load_params()["control_period_s"]))
    dom = ros_domains.new()
    probe = subprocess.Popen([PY, str(PROBE), str(tmp_path / "probe.json"), "--until-step", str(n),
                              "--only", "^/magsat/truth/odom$"], env=ros_domains.env(dom), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)                   # the probe subscribes before the plant's first step
    composed = _launch(ros_domains, dom, "--composed", "--record", str(tmp_path / "composed"))
    _pout, perr = probe.communicate(timeout=90)
    assert composed.returncode == 0, composed.stderr[-3000:]
    assert probe.returncode == 0, perr[-3000:]
    sep_dir, sep_runs = recorded_lockstep_runs
    separate = sep_dir / "a"
    assert sep_runs["a"].code == 0 and sep_runs["a"].steps == n, (sep_runs["a"].message, sep_runs["a"].steps)
    a, b = bag_digest(separate), bag_digest(tmp_path / "composed")
    assert a["topics"]["/magsat/truth/odom"]["count"] == n + 1
    assert a["sha256"] == b["sha256"], {t: (a["topics"].get(t), b["topics"].get(t)) for t in a["topics"]
                                         if a["topics"].get(t) != b["topics"].get(t)}
    # the truth topic as another process saw it equals the separate-process run's recorded truth, step by step
    # (test/ros/nodes/test_graph.py ties that to the headless simulator)
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message

    from magsat_ros.bag.reader import BagReader
    from magsat_ros.ros.runtime import conversions as cv

    ref = {}
    for m in BagReader(separate).messages(["/magsat/truth/odom"]):
        o = deserialize_message(m.data, Odometry)
        p, t = o.pose.pose, o.twist.twist
        ref[cv.step_of(o.header.stamp, 1.0)] = [p.orientation.x, p.orientation.y, p.orientation.z,
                                                p.orientation.w, t.angular.x, t.angular.y, t.angular.z]
    seen = json.loads((tmp_path / "probe.json").read_text())["data"]["odom"]
    ks = sorted(int(k) for k in seen)
    assert len(ks) > 0.9 * n      # best-effort telemetry: a cross-process reader may miss a sample
    np.testing.assert_array_equal(np.array([seen[str(k)] for k in ks]), np.array([ref[k] for k in ks]))


def test_composed_refuses_restart_and_node_restart_faults_in_one_line(tmp_path, ros_domains):
    bag = tmp_path / "bag"
    dom = ros_domains.new()
    r = _launch(ros_domains, dom, "--composed", "--restart", "--record", str(bag))
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--restart" in lines[0] and "refused" in lines[0], r.stderr
    faults = tmp_path / "faults.yaml"
    faults.write_text(yaml.safe_dump({"faults": [{"fault": "node_restart", "at": 10.0, "node": "fsw"}]}))
    r = _launch(ros_domains, dom, "--composed", "--faults", str(faults), "--record", str(bag))
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "node_restart" in lines[0], r.stderr
    assert not bag.exists()
