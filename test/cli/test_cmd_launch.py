"""`magsat launch` as a user runs it: the free-running graph, the ground console's one-shot exit codes against
it, Ctrl-C on a recorded run, the plant dying, and bad input (a broken YAML file, an out-of-range `-p`).

Every graph runs on its own ROS domain (test/conftest.py) in its own process group, stopped at the test's end.
Truths: the asked real-time factor and simulated span, the documented exit codes (docs/ROS_INTERFACE.md: the
console's 0 accepted / 1 refused or unacknowledged / 2 malformed; the launcher's 130 on SIGINT, 1 naming a dead
node), the fsw's own refusal reason (its boom limit, set lower than the console's in the graph's config), and
the bag reader (a finalized bag opens without repair; `magsat bag info` reads it).
"""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from magsat_ros.bag.info import bag_info  # noqa: E402
from magsat_ros.core.params import default_config_path, load_params  # noqa: E402

PY = sys.executable
DT = float(load_params()["control_period_s"])
MAGSAT = [PY, "-m", "magsat_ros.cli.main"]


def _wait_for_line(proc: subprocess.Popen[str], needle: str, timeout: float) -> list[str]:
    """Read the process's stderr until a line contains ``needle``; the lines read."""
    assert proc.stderr is not None
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    for line in proc.stderr:
        lines.append(line)
        if needle in line:
            return lines
        if time.monotonic() > deadline:
            break
    pytest.fail(f"no {needle!r} within {timeout} s: {''.join(lines)[-3000:]}")


def _drain(proc: subprocess.Popen[str], timeout: float) -> tuple[str, str]:
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{proc.args} did not end within {timeout} s")


# ---------------------------------------------------------------------------------------------- bad input
def test_a_syntactically_broken_yaml_file_is_one_line_exit_2(tmp_path: Path, ros_domains) -> None:
    bad = tmp_path / "broken.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    days: [1, 2\n")
    d = ros_domains.new()
    r = subprocess.run([*MAGSAT, "launch", "--days", "0.001", "--config", str(bad), "--domain", str(d)],
                       env=ros_domains.env(d), capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.count("\n") == 1 and str(bad) in r.stderr and "not valid YAML" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("domain", [102, 214, 233])
def test_a_domain_id_outside_linux_valid_ranges_is_one_line_exit_2(domain: int, ros_domains) -> None:
    """Domain ids 102-214 and above 232 put DDS ports in the ephemeral range: refused before anything starts."""
    d = ros_domains.new()
    r = subprocess.run([*MAGSAT, "launch", "--days", "0.001", "--domain", str(domain)],
                       env=ros_domains.env(d), capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.count("\n") == 1 and f"--domain: {domain} is not a valid ROS domain id (0-101 or 215-232)" \
        in r.stderr, r.stderr


def test_an_out_of_range_ros_parameter_is_one_line_exit_2(ros_domains) -> None:
    """``-p control_period_s:=-1.0`` on a node (as ``ros2 run magsat_ros gyro --ros-args ...``): the valid range
    from config/schema.yaml is named."""
    d = ros_domains.new()
    r = subprocess.run([PY, "-m", "magsat_ros.ros.nodes.gyro", "--ros-args", "--params-file",
                        str(default_config_path()), "-p", "control_period_s:=-1.0"],
                       env=ros_domains.env(d), capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.count("\n") == 1 and "control_period_s: -1.0 s is out of range [0.01, 60.0] s" in r.stderr
    assert "Traceback" not in r.stderr


# ---------------------------------------------------------------------------------------------- free running
RTF = 10.0
SPAN_S = 400.0                 # simulated seconds: 40 s of wall time at RTF 10 (the console commands go in it)
FSW_BOOM_MAX_M = 5.0           # the graph's boom limit (the console's, from config/magsat.yaml, is 12 m)


@pytest.fixture(scope="module")
def free_run(tmp_path_factory, module_ros_domains, module_procs):
    """A free-running recorded graph at RTF 10 and, while it runs, three one-shot console commands."""
    tmp = tmp_path_factory.mktemp("free")
    cfg = tmp / "graph.yaml"
    cfg.write_text(f"/**:\n  ros__parameters:\n    trim_boom_length_max_m: {FSW_BOOM_MAX_M}\n")
    d = module_ros_domains.new()
    env = module_ros_domains.env(d)
    bag = tmp / "bag"
    p = module_procs.popen([*MAGSAT, "launch", "--rate", str(RTF), "--days", repr(SPAN_S / 86400.0), "--record",
                            str(bag), "--config", str(cfg), "--domain", str(d), "--json"],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_line(p, "graph ready", 300)
    ground = {}
    # one after the other: a console takes the next verdict the fsw reports as its own
    for label, cmd in (("accepted", ["boom", "4.8"]), ("refused", ["boom", "6"]), ("bad", ["boom", "four"])):
        c = module_procs.popen([PY, "-m", "magsat_ros.ros.nodes.ground", *cmd, "--timeout", "20"], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        c_out, c_err = _drain(c, 120)
        ground[label] = subprocess.CompletedProcess(c.args, c.returncode, c_out, c_err)
    out, err = _drain(p, 300)
    return {"code": p.returncode, "report": json.loads(out) if out.strip() else {}, "stderr": err, "bag": bag,
            "ground": ground}


def test_free_running_graph_runs_at_the_asked_real_time_factor_and_ends(free_run) -> None:
    rep = free_run["report"]
    assert free_run["code"] == 0, free_run["stderr"][-3000:]
    n = int(round(SPAN_S / DT))
    assert rep["steps"] == n and rep["sim_time_s"] == pytest.approx(SPAN_S)
    # sim time over the wall time from the first step to the last: the plant paces itself at RTF, never faster;
    # a loaded machine may make it slower (bound: 30 % below)
    rtf = rep["sim_time_s"] / rep["run_wall_s"]
    assert 0.7 * RTF <= rtf <= 1.05 * RTF, rtf
    info = bag_info(free_run["bag"])
    assert not info["truncated"]


def test_ground_one_shot_exit_codes_against_a_live_graph(free_run) -> None:
    g = free_run["ground"]
    assert g["accepted"].returncode == 0, g["accepted"].stdout + g["accepted"].stderr
    # the console's own check passes (its limit is 12 m), the fsw refuses with its limit
    assert g["refused"].returncode == 1, g["refused"].stdout + g["refused"].stderr
    assert f"[0.0, {FSW_BOOM_MAX_M}]" in g["refused"].stdout + g["refused"].stderr
    assert g["bad"].returncode == 2 and g["bad"].stderr.count("\n") == 1, g["bad"].stderr


# ---------------------------------------------------------------------------------------------- stopping
def _start_recorded(procs, ros_domains, bag: Path) -> subprocess.Popen[str]:
    d = ros_domains.new()
    p = procs.popen([*MAGSAT, "launch", "--days", "1.0", "--record", str(bag), "--domain", str(d), "--json"],
                    env=ros_domains.env(d), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_line(p, "graph ready", 300)
    time.sleep(1.0)
    return p


def test_sigint_on_a_recorded_launch_exits_130_with_the_bag_finalized(tmp_path: Path, procs, ros_domains) -> None:
    bag = tmp_path / "bag"
    p = _start_recorded(procs, ros_domains, bag)
    p.send_signal(signal.SIGINT)                   # the launcher only, as Ctrl-C in its terminal would
    out, err = _drain(p, 120)
    assert p.returncode == 130, err[-3000:]
    rep = json.loads(out)
    assert 0 < rep["steps"] < int(round(86400 / DT))
    r = subprocess.run([*MAGSAT, "bag", "info", str(bag), "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert not info["truncated"] and all(f["complete"] for f in info["files"])
    odom = next(t for t in info["topics"] if t["name"] == "/magsat/truth/odom")
    assert odom["count"] >= 1 and odom["lost"] == 0


def test_the_plant_dying_stops_the_run_naming_the_plant_and_the_bag_is_readable(tmp_path: Path, procs,
                                                                             ros_domains) -> None:
    from magsat_ros.ros.supervisor.soak import child_processes

    bag = tmp_path / "bag"
    p = _start_recorded(procs, ros_domains, bag)
    kids = {name: pid for pid, name in child_processes(p.pid).items()}
    assert "plant" in kids, kids
    import os

    os.kill(kids["plant"], signal.SIGKILL)
    out, err = _drain(p, 180)
    rep = json.loads(out)
    assert p.returncode == 1 and rep["failed_node"] == "plant", err[-3000:]
    assert rep["message"].startswith("plant stopped (killed by SIGKILL)"), rep["message"]
    info = bag_info(bag)
    if info["truncated"]:                          # not finalized: `magsat bag repair` must recover it
        r = subprocess.run([*MAGSAT, "bag", "repair", str(bag)], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        info = bag_info(bag)
    assert not info["truncated"] and info["message_count"] > 0
