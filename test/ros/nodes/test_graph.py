"""Real node processes on private ROS domains (each test its own, from the conftest allocator), checked against the headless core.

Each test starts the launcher (every node its own process) and, where it must observe, a probe process on
the same domain; the launcher's own teardown stops every node, and the test kills anything left.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from magsat_ros.core.params import load_params

HERE = Path(__file__).resolve().parent
PY = sys.executable


def graph_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    return env


def start_launch(domain: int, days: float, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([PY, "-m", "magsat_ros.cli.main", "launch", "--days", str(days), "--domain",
                             str(domain), *extra], env=graph_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def start_probe(domain: int, out: Path, until_step: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([PY, str(HERE / "probe.py"), str(out), "--until-step", str(until_step), *extra],
                            env=graph_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc: subprocess.Popen, timeout: float) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
        pytest.fail(f"process did not finish within {timeout} s: {err[-2000:]}")
    return proc.returncode, out, err


def run_graph(tmp_path: Path, domain: int, days: float, probe_args: tuple[str, ...] = (),
              launch_args: tuple[str, ...] = ()) -> dict:
    params = load_params()
    n = int(round(days * 86400 / params["control_period_s"]))
    probe = start_probe(domain, tmp_path / "probe.json", n, *probe_args)
    time.sleep(1.0)                                    # the probe subscribes before the plant's first step
    code, out, err = finish(start_launch(domain, days, *launch_args), 240)
    pcode, _pout, perr = finish(probe, 60)
    assert code == 0, err[-3000:]
    assert pcode == 0, perr[-3000:]
    return json.loads((tmp_path / "probe.json").read_text())


def arrays(rec: dict, key: str) -> tuple[np.ndarray, np.ndarray]:
    d = rec["data"][key]
    ks = np.array(sorted(int(k) for k in d))
    return ks, np.array([d[str(k)] for k in ks])


# Equivalence tolerance: the graph runs the very core kernels on the very numbers; the only re-rounding is
# the wheel momentum rebuilt from the wheel speed on the wire and the tach's rpm -> rad/s -> rpm (an ulp each),
# which cannot grow past ~1e-12 rad in attitude over 1,300 steps of a damped loop. 1e-9 leaves room and is
# six orders below the IR quantization (1.7e-4 rad), the smallest physical difference that matters.
EQUIV_ATOL = 1e-9


def _bag_counts_and_arrays(bag: Path) -> tuple[dict[str, int], dict[str, tuple[np.ndarray, np.ndarray]], list]:
    """Per-topic message counts; truth odometry [q, omega] and joints [boom] per step; fsw status dicts."""
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from magsat_ros.bag.reader import BagReader
    from magsat_ros.ros.runtime import conversions as cv

    counts: dict[str, int] = {}
    odom: dict[int, list[float]] = {}
    joints: dict[int, list[float]] = {}
    status = []
    for m in BagReader(bag).messages():
        counts[m.topic] = counts.get(m.topic, 0) + 1
        if m.topic == "/magsat/truth/odom":
            o = deserialize_message(m.data, Odometry)
            p, t = o.pose.pose, o.twist.twist
            odom[cv.step_of(o.header.stamp, 1.0)] = [p.orientation.x, p.orientation.y, p.orientation.z,
                                                     p.orientation.w, t.angular.x, t.angular.y, t.angular.z]
        elif m.topic == "/magsat/truth/joints":
            j = deserialize_message(m.data, JointState)
            joints[cv.step_of(j.header.stamp, 1.0)] = [j.position[1]]
        elif m.topic == "/magsat/fsw/status":
            for st in deserialize_message(m.data, DiagnosticArray).status:
                status.append({kv.key: kv.value for kv in st.values})
    arr = {}
    for name, d in (("odom", odom), ("joints", joints)):
        ks = np.array(sorted(d))
        arr[name] = (ks, np.array([d[k] for k in ks]))
    return counts, arr, status


def test_lockstep_graph_equals_headless_simulator_and_every_topic_carries_messages(tmp_path, ros_domain):
    """>= 1,000 lockstep steps equal simulate() with the same config and seed; a raw out-of-range boom
    command published onto the command topic mid-run is rejected with a reason and changes nothing.

    Read from the run's own bag (``--record``: the plant starts once the recorder subscribes everywhere, so
    every step is there); the probe only injects the command once the fsw status reports step >= 200.
    """
    from magsat_ros.ros.runtime.interface import TOPIC_TABLE
    from magsat_ros.sim.batch import simulate

    days = 0.015                                       # 1,296 steps
    n = int(round(days * 86400 / load_params()["control_period_s"]))
    bag = tmp_path / "bag"
    probe = start_probe(ros_domain, tmp_path / "probe.json", n - 10, "--only", "^/magsat/fsw/status$",
                        "--inject", "boom_length_m=50.0@200")
    time.sleep(1.0)
    code, _out, err = finish(start_launch(ros_domain, days, "--record", str(bag)), 240)
    pcode, _pout, perr = finish(probe, 90)
    assert code == 0, err[-3000:]
    assert pcode == 0, perr[-3000:]
    rec = json.loads((tmp_path / "probe.json").read_text())
    counts, arr, status = _bag_counts_and_arrays(bag)
    # every documented periodic topic carried messages (event topics, "on ..."/"at ...", are for other tests:
    # ground commands, fault events)
    documented = [r["topic"] for r in TOPIC_TABLE if r["kind"] == "topic" and not r["rate"].startswith(("on ", "at "))]
    silent = [t for t in documented if counts.get(t, 0) == 0]
    assert not silent, f"documented topics without messages: {silent}"
    # the injected command: rejected, with the range in the reason, and nothing on board changed
    assert rec["max_k"] >= 200
    acks = [d for d in status if d.get("command_count", "0") != "0"]
    assert acks, "no acknowledgement of the injected command in /magsat/fsw/status"
    ack = acks[0]
    assert ack["last_verdict.accepted"] == "false"
    assert "out of range" in ack["last_verdict.reason"] and "50.0" in ack["last_verdict.reason"]
    assert float(ack["boom_length_cmd_m"]) == load_params()["trim_boom_length_initial_m"]
    # equivalence with the headless simulator (which never saw the refused command), at every step
    res = simulate(load_params(), days, seeds=[0])
    ks, odom = arr["odom"]
    assert len(ks) == n + 1 and ks[0] == 0 and ks[-1] == n, (len(ks), ks[:3], ks[-3:])
    q_sim = res.q_BN[0, ks]
    w_sim = res.omega_BN_B_rad_s[0, ks]
    sign = np.sign(np.sum(q_sim * odom[:, :4], axis=1))[:, None]      # q and -q are one attitude
    np.testing.assert_allclose(odom[:, :4] * sign, q_sim, rtol=0, atol=EQUIV_ATOL)
    np.testing.assert_allclose(odom[:, 4:7], w_sim, rtol=0, atol=EQUIV_ATOL)
    kj, joints = arr["joints"]
    np.testing.assert_allclose(joints[:, 0], res.boom_length_m[0, kj], rtol=0, atol=1e-12)


def test_ground_script_boom_command_changes_yaw_torque_and_attitude_as_core_predicts(tmp_path, ros_domain):
    """A scripted `boom 8.0` at t = 300 s (lockstep, applied at step 300): acknowledged; the boom ramps at
    trim_boom_rate_m_s; the published yaw torque moves by P_d N_L,z (L^2 - L0^2) (seed Eq. 9 term); the
    trajectory equals simulate(commands=[(300, 'boom_length_m', 8.0)]) and departs from the uncommanded one."""
    from magsat_ros.sim.batch import simulate

    p = load_params()
    script = tmp_path / "boom.txt"
    script.write_text("# boom extension\nat 300 boom 8.0\n")
    days = 0.009                                        # 777 steps; the boom reaches 8.0 m at t = 630 s
    rec = run_graph(tmp_path, ros_domain, days, launch_args=("--script", str(script)),
                    probe_args=("--only", "truth|relative_wind|fsw/status"))
    acks = rec["acks"]
    assert acks and acks[0]["last_verdict.accepted"] == "true" and acks[0]["last_command.name"] == "boom_length_m"
    assert float(acks[0]["last_command_t_s"]) == 300.0
    kj, joints = arrays(rec, "joints")
    l0, rate = p["trim_boom_length_initial_m"], p["trim_boom_rate_m_s"]
    expect_L = np.clip(l0 + rate * (kj - 300.0), l0, 8.0)       # exact ramp from the step the command acts on
    np.testing.assert_allclose(joints[:, 0], expect_L, rtol=0, atol=1e-9)
    # trajectory: as the core predicts with the same command
    res = simulate(p, days, seeds=[0], commands=[(300.0, "boom_length_m", 8.0)])
    free = simulate(p, days, seeds=[0])
    ks, odom = arrays(rec, "odom")
    q_sim = res.q_BN[0, ks]
    sign = np.sign(np.sum(q_sim * odom[:, :4], axis=1))[:, None]
    np.testing.assert_allclose(odom[:, :4] * sign, q_sim, rtol=0, atol=EQUIV_ATOL)
    late = ks > 600
    resp = np.abs(res.euler_BO_rad[0, ks[late]] - free.euler_BO_rad[0, ks[late]]).max()
    assert resp > 1e3 * EQUIV_ATOL, f"attitude did not respond to the boom ({resp:.2e} rad)"
    # yaw torque: the published torque is the core's on the commanded run, and it differs from the same
    # state with the boom at L0 by exactly the seed's Eq. 9 term P_d N_L,z (L^2 - L0^2)
    from magsat_ros.core.dynamics import IL, delivered_dipole_B, external_torque_B
    from magsat_ros.core.flight_logic import FlightLogic
    from magsat_ros.sim.plant import Plant

    kt, torque = arrays(rec, "torque")
    kw, wind = arrays(rec, "wind")
    wind_at = dict(zip(kw.tolist(), wind))
    torque_at = dict(zip(kt.tolist(), torque))
    plant, fl = Plant(p, seed=0), FlightLogic(p, batch=1)
    nl_z = p["aero_NL_m"][2]
    checked = 0
    for k in range(int(kt.max()) + 1):
        if k == 300:
            assert fl.apply_command("boom_length_m", 8.0)[0]
        if k >= 320 and k % 10 == 0 and k in torque_at and k in wind_at:
            row = np.ascontiguousarray(plant._rows()[0])
            m_b = delivered_dipole_B(np.ascontiguousarray(plant.last_act[1:4]), plant.pv)
            t_core = external_torque_B(plant.x, row, m_b, plant.pv, plant.geom)
            x0 = plant.x.copy()
            x0[IL] = l0
            t_l0 = external_torque_B(x0, row, m_b, plant.pv, plant.geom)
            np.testing.assert_allclose(torque_at[k], t_core, rtol=1e-9, atol=1e-15)
            v = wind_at[k]
            pd = 0.5 * plant.environment()["density_kg_m3"] * float(v @ v)
            predicted = pd * nl_z * (plant.x[IL] ** 2 - l0 ** 2)
            assert t_core[2] - t_l0[2] == pytest.approx(predicted, rel=1e-9)
            assert abs(predicted) > 1e-5                 # a real change (N m), not rounding
            checked += 1
        act = fl.step(plant.time_s, plant.measure()[None], plant.ephemeris()[None])[0]
        plant.step(act)
    assert checked >= 10


def test_momentum_dump_triggers_when_wheel_speed_leaves_its_band(tmp_path, ros_domain):
    """Ground narrows the dump band to 10 rpm and biases pitch 10 deg at t = 100 s: the pitch manoeuvre moves
    the wheel > 10 rpm off nominal, the fsw reports dump_active and fires the X/Z coils, as simulate() does."""
    from magsat_ros.sim.batch import simulate

    script = tmp_path / "dump.txt"
    script.write_text("at 100 dump_band 10\nat 100 pitch_bias 10\n")
    days = 0.004                                        # 345 steps
    rec = run_graph(tmp_path, ros_domain, days, launch_args=("--script", str(script)),
                    probe_args=("--only", "truth/odom|truth/joints|fsw/status"))
    last = rec["acks"][-1]                               # the ack of the second command (statuses are best effort)
    assert last["command_count"] == "2" and last["last_verdict.accepted"] == "true"
    assert float(last["dump_band_rpm"]) == 10.0 and float(last["pitch_bias_deg"]) == 10.0   # both applied
    res = simulate(load_params(), days, seeds=[0], commands=[(100.0, "dump_band_rpm", 10.0),
                                                              (100.0, "pitch_bias_deg", 10.0)])
    hist = [h for h in rec["fsw_history"] if 0 <= h[0] <= 345]
    dumping = [h for h in hist if h[1]]
    assert dumping, "the fsw never reported dump_active"
    assert all(h[2] for h in dumping), "a dump without X/Z coil firing"
    # the graph's dump flag at each reported step is the core's (the fsw reports after computing step k)
    assert all(bool(res.dump_active[0, k]) == d for k, d, _c in hist), hist
    kj, joints = arrays(rec, "joints")
    dev_rpm = np.abs(joints[:, 1] * 60 / (2 * math.pi) - load_params()["wheel_speed_nominal_rpm"])
    first = min(k for k, _d, _c in dumping)
    assert dev_rpm[kj < first].max() > 10.0            # it left its band before the dump began


def test_killing_a_node_makes_the_launcher_exit_nonzero_and_name_it(tmp_path, ros_domain):
    proc = start_launch(ros_domain, 1.0)
    deadline = time.monotonic() + 90
    gyro_pid = None
    while time.monotonic() < deadline and gyro_pid is None:
        time.sleep(0.5)
        out = subprocess.run(["pgrep", "-P", str(proc.pid), "-f", "magsat_ros.ros.nodes.gyro"], capture_output=True,
                             text=True).stdout.split()
        gyro_pid = int(out[0]) if out else None
    assert gyro_pid is not None, "the launcher did not start a gyro process"
    time.sleep(3.0)
    os.kill(gyro_pid, signal.SIGKILL)
    t_kill = time.monotonic()
    code, _out, err = finish(proc, 60)
    assert code != 0
    assert "node 'gyro' died (killed by SIGKILL)" in err or "silent node(s): gyro" in err, err[-2000:]
    assert time.monotonic() - t_kill < load_params()["lockstep_timeout_s"] + 15
    left = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
    assert not left
