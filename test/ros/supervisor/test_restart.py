"""`magsat launch --restart` and the `node_restart` fault (a node dies mid-run, the run goes on).

Graph tests each on its own ROS domain (test/conftest.py; localhost discovery; `launch` stops every process
it started). Truths:
- the steps the run must hold: `robustness.soak.predicted_counts` (the plant's publish schedule), and every
  step 0..n by header stamp on the step-driven topics;
- the trajectory: `sim.restart.reference_run`, the closed loop stepped from Python with `sim.Plant`
  (bit-identical to `simulate`, checked here too) and the fsw's restart realized as a flight-logic power-up
  with its ground-settable state given back; the restart falls inside a gyro dropout, so the power-up
  (held gyro value 0 instead of the last valid one) visibly changes the wheel torque: the uninterrupted
  run differs, which shows the comparison can tell the two apart;
- the schedule we wrote (which node dies at which step).
Headless checks (no ROS): validation of `node_restart`, `simulate` with it = without it (documented: no effect).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from magsat_ros.core.faults import FaultError, parse_fault
from magsat_ros.core.params import load_params
from magsat_ros.sim.restart import reference_run
from magsat_ros.ros.supervisor.soak import predicted_counts
from magsat_ros.sim import simulate

P = load_params()
DT = float(P["control_period_s"])
N = 100                                  # control steps of the graph runs
DAYS = N * DT / 86400.0
SCRIPT = "at 10 boom 6.0\nat 15 pitch_bias 0.5\n"
COMMANDS = [(10.0, "boom_length_m", 6.0), (15.0, "pitch_bias_deg", 0.5)]
GYRO_KILL, FSW_KILL = 30, 60
SCENARIO = f"""faults:
  - {{at: {GYRO_KILL}.0, fault: node_restart, node: gyro}}
  - {{at: 50.0, for: 20.0, fault: dropout, sensor: gyro}}
  - {{at: {FSW_KILL}.0, fault: node_restart, node: fsw}}
"""
FAULTS = [{"at": float(GYRO_KILL), "fault": "node_restart", "node": "gyro"},
          {"at": 50.0, "for": 20.0, "fault": "dropout", "sensor": "gyro"},
          {"at": float(FSW_KILL), "fault": "node_restart", "node": "fsw"}]
PREDICTED = tuple(predicted_counts(N, int(P["telemetry_every_n_steps"])))
# graph vs headless: the wheel momentum rebuilt from the wire costs an ulp per step (test_faults_graph.EQUIV_ATOL)
EQUIV_ATOL = 1e-9


# ---------------------------------------------------------------------------------------------- headless
def test_node_restart_validation_names_the_restartable_nodes() -> None:
    f = parse_fault({"at": 5.0, "fault": "node_restart", "node": "fsw"})
    assert f.params == {"node": "fsw"} and f.start_step(DT) == 5
    for node in ("plant", "ground"):
        with pytest.raises(FaultError, match=f"node = '{node}' cannot be restarted.*valid: fsw, ir_scanner, gyro"):
            parse_fault({"at": 5.0, "fault": "node_restart", "node": node})
    with pytest.raises(FaultError, match="is not one of"):
        parse_fault({"at": 5.0, "fault": "node_restart", "node": "recorder"})


def test_reference_run_equals_simulate_and_node_restart_has_no_headless_effect() -> None:
    """reference_run without an fsw restart is simulate bit for bit; simulate ignores node_restart (only its
    start event), and so does reference_run for a sensor node; an fsw restart powers the logic up afresh."""
    sim = simulate(P, DAYS, seeds=[int(P["seed"])], commands=COMMANDS)
    ref = reference_run(P, N, commands=COMMANDS)
    assert np.array_equal(ref["q_BN"], sim.q_BN[0]) and np.array_equal(ref["meas"], sim.meas[0, :N])
    sensor_only = [f for f in FAULTS if f.get("node") != "fsw"]
    s2 = simulate(P, DAYS, seeds=[int(P["seed"])], commands=COMMANDS, faults=FAULTS)
    s1 = simulate(P, DAYS, seeds=[int(P["seed"])], commands=COMMANDS, faults=sensor_only[1:])
    assert np.array_equal(s2.q_BN, s1.q_BN)
    assert [(e["step"], e["fault"], e["phase"]) for e in s2.meta["fault_events"]] == [
        (30, "node_restart", "start"), (50, "dropout", "start"), (60, "node_restart", "start"), (70, "dropout", "end")]
    r1 = reference_run(P, N, commands=COMMANDS, faults=sensor_only)
    assert np.array_equal(r1["q_BN"], s1.q_BN[0])
    r2 = reference_run(P, N, commands=COMMANDS, faults=FAULTS)
    assert list(r2["fsw_restart_steps"]) == [FSW_KILL]
    assert np.array_equal(r2["q_BN"][:FSW_KILL + 1], r1["q_BN"][:FSW_KILL + 1])
    # inside the gyro dropout the restarted logic holds 0 rad/s (power-up) instead of the last valid rate
    assert abs(r2["act"][FSW_KILL, 0] - r1["act"][FSW_KILL, 0]) > 1e-3
    assert np.abs(r2["q_BN"] - r1["q_BN"]).max() > 1e-4


# ---------------------------------------------------------------------------------------------- graph
launcher = pytest.importorskip("magsat_ros.ros.supervisor.supervisor")


def _bag_steps(bag: Path) -> tuple[dict[str, set[int]], dict[str, list], dict[str, int]]:
    """Per topic: the set of steps (header stamps; /clock: its clock), the deserialized messages, and the
    distinct message count (consecutive byte-identical repeats, lockstep re-sends, collapsed)."""
    from magsat_ros.bag.digest import bag_digest
    from magsat_ros.bag.load import typestore_for
    from magsat_ros.bag.reader import BagReader

    rd = BagReader(bag)
    store = typestore_for(rd.topics.values())
    steps: dict[str, set[int]] = {}
    msgs: dict[str, list] = {}
    for m in rd.messages(list(rd.topics)):
        msg = store.deserialize_cdr(m.data, rd.topics[m.topic].type)
        msgs.setdefault(m.topic, []).append(msg)
        st = msg.clock if m.topic == "/clock" else getattr(getattr(msg, "header", None), "stamp", None)
        if st is not None:
            steps.setdefault(m.topic, set()).add(int(round((st.sec + st.nanosec * 1e-9) / DT)))
    counts = {n: t["count"] for n, t in bag_digest(bag)["topics"].items()}
    return steps, msgs, counts


def _launch_recorded(tmp_path: Path, domain: int, restart: bool, scenario: str, script: str | None):
    f = tmp_path / "faults.yaml"
    f.write_text(scenario)
    sc = None
    if script:
        sc = tmp_path / "script.txt"
        sc.write_text(script)
    bag = tmp_path / "bag"
    res = launcher.launch(launcher.LaunchOptions(days=DAYS, domain=domain, record=str(bag), faults=str(f),
                                                 script=None if sc is None else str(sc), restart=restart,
                                                 progress=False))
    # the bag holds the run from step 0 (docs/BAGS.md, start-up handshake): nothing sent before the recorder
    # matched (a restarted publisher is not counted there: its first messages must be in the bag)
    topics = (res.recorder or {}).get("topics", {})
    missed = {n: topics[n]["missed_before_subscribe"] for n in PREDICTED if topics.get(n, {}).get(
        "missed_before_subscribe")}
    assert not missed, f"the recording missed the first step(s): {missed}"
    return res, bag


def test_restart_brings_back_gyro_and_fsw_the_bag_holds_every_step_and_truth_equals_headless(
        tmp_path: Path, ros_domain: int) -> None:
    res, bag = _launch_recorded(tmp_path, ros_domain, True, SCENARIO, SCRIPT)
    assert res.code == 0, res.message
    assert res.steps == N
    assert [(r["node"], r["exit"], r["dying_at_step"], r["resumed_at_step"]) for r in res.restarts] == [
        ("gyro", "killed by SIGKILL", GYRO_KILL, GYRO_KILL), ("fsw", "killed by SIGKILL", FSW_KILL, FSW_KILL)]
    assert all(r["downtime_s"] > 0 for r in res.restarts)
    assert "2 restart(s): gyro at step 30" in res.message and "fsw at step 60" in res.message
    assert res.recorder["lost"] == 0

    steps, msgs, counts = _bag_steps(bag)
    # every step of the run in the bag: each step-driven topic holds exactly what the step count predicts
    pred = predicted_counts(N, int(P["telemetry_every_n_steps"]))
    pred["/magsat/events"] = 1 + 4 + 2        # schedule; node_restart x2 + dropout start/end; 2 restart events
    for topic, want in pred.items():
        assert counts.get(topic) == want, (topic, counts.get(topic), want)
    for topic in ("/clock", "/magsat/truth/odom", "/magsat/truth/joints", "/magsat/sensors/ir",
                  "/magsat/sensors/wheel_tach", "/magsat/sensors/gyro", "/magsat/cmd/joints",
                  "/magsat/cmd/coil_dipole"):
        if topic in pred:
            assert steps[topic] == set(range(N + 1)), (topic, sorted(set(range(N + 1)) - steps[topic]))

    # the events: the plant's fault starts, and each restarted node's own event at the step it resumed
    ev = [(int(kv["step"]), kv["fault"], kv["phase"], kv.get("node", ""))
          for m in msgs["/magsat/events"] for kv in ({v.key: v.value for v in st.values} for st in m.status)]
    assert (GYRO_KILL, "node_restart", "start", "") in ev and (FSW_KILL, "node_restart", "start", "") in ev
    assert (GYRO_KILL, "node_restart", "restarted", "gyro") in ev
    assert (FSW_KILL, "node_restart", "restarted", "fsw") in ev

    # trajectory: the headless loop with the fsw powered up afresh at its restart step (ground state kept)
    ref = reference_run(P, N, commands=COMMANDS, faults=FAULTS)
    odom = {}
    for m in msgs["/magsat/truth/odom"]:
        o = m.pose.pose.orientation
        odom[int(round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) / DT))] = [o.x, o.y, o.z, o.w]
    q = np.array([odom[k] for k in range(N + 1)])
    q *= np.sign(np.sum(q * ref["q_BN"], axis=1))[:, None]
    np.testing.assert_allclose(q, ref["q_BN"], rtol=0, atol=EQUIV_ATOL)
    boom = {int(round(m.header.stamp.sec / DT)): m.position[1] for m in msgs["/magsat/truth/joints"]}
    np.testing.assert_allclose([boom[k] for k in range(N + 1)], ref["boom_length_m"], rtol=0, atol=1e-12)
    gyro = {int(round(m.header.stamp.sec / DT)): m.angular_velocity.y for m in msgs["/magsat/sensors/gyro"]}
    np.testing.assert_allclose([gyro[k] for k in range(N)], ref["meas"][:, 2], rtol=0, atol=EQUIV_ATOL)
    torque = {int(round(m.header.stamp.sec / DT)): m.effort[0] for m in msgs["/magsat/cmd/joints"]}
    np.testing.assert_allclose([torque[k] for k in range(N)], ref["act"][:, 0], rtol=0, atol=EQUIV_ATOL)
    # ... and not the uninterrupted one (the power-up inside the gyro dropout changes the wheel torque)
    uninterrupted = reference_run(P, N, commands=COMMANDS, faults=[f for f in FAULTS if f.get("node") != "fsw"])
    assert abs(torque[FSW_KILL] - uninterrupted["act"][FSW_KILL, 0]) > 1e-3

    # the fsw's ground-set state survived its restart: boom 6.0 m, pitch bias 0.5 deg, 2 commands counted
    last = {}
    for m in msgs["/magsat/fsw/status"]:
        kv = {v.key: v.value for v in m.status[0].values}
        if int(kv["step"]) > FSW_KILL:
            last = kv
    assert last, "no fsw status after the restart"
    assert float(last["boom_length_cmd_m"]) == 6.0 and float(last["pitch_bias_deg"]) == pytest.approx(0.5, abs=1e-9)
    assert last["command_count"] == "2"


def test_without_restart_a_node_restart_fault_stops_the_run_naming_the_node(tmp_path: Path, ros_domain: int
                                                                           ) -> None:
    kill = 20
    res, bag = _launch_recorded(tmp_path, ros_domain, False,
                                f"faults:\n  - {{at: {kill}.0, fault: node_restart, node: ir_scanner}}\n", None)
    assert res.code == 1 and res.failed_node == "ir_scanner", res.message
    assert "node 'ir_scanner' died (killed by SIGKILL)" in res.message
    assert res.restarts == []
    # the bag is finalized (opens without repair) and holds the run up to the step the scanner died at
    assert res.recorder["written"] == res.recorder["received"] and res.recorder["lost"] == 0
    steps, _msgs, _counts = _bag_steps(bag)
    assert set(range(kill + 1)) <= steps["/magsat/truth/odom"]
    assert max(steps["/magsat/sensors/ir"]) == kill - 1



def test_an_outside_sigkill_of_the_ir_scanner_at_any_moment_is_survived_and_truth_equals_headless(
        tmp_path: Path, ros_domains, ros_domain: int, procs) -> None:
    """Not the fault's clean step boundary: the scanner is SIGKILLed from outside 0.3 s into the stepping
    (anywhere in a step, possibly between its IR and tach messages; 3,000 steps last >= 3 s at the graph's
    fastest, so the kill is inside the run). With --restart the run ends normally; every step is
    in the bag and the trajectory is the headless simulator's (a sensor restart changes nothing)."""
    import json
    import signal
    import subprocess
    import sys
    import time

    from magsat_ros.ros.supervisor.soak import child_processes

    n = 3000
    days = n * DT / 86400.0
    bag = tmp_path / "bag"
    proc = procs.popen([sys.executable, "-m", "magsat_ros.cli.main", "launch", "--days", repr(days),
                        "--record", str(bag), "--restart", "--domain", str(ros_domain), "--json"],
                       env=ros_domains.env(ros_domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        deadline = time.monotonic() + 180.0
        for line in proc.stderr:                  # the plant logs "graph ready" when it starts stepping
            if "graph ready" in line or time.monotonic() > deadline:
                break
        time.sleep(0.3)
        pids = [pid for pid, name in child_processes(proc.pid).items() if name == "ir_scanner"]
        assert len(pids) == 1, child_processes(proc.pid)
        os.kill(pids[0], signal.SIGKILL)
        out, _err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
    rep = json.loads(out)
    assert proc.returncode == 0, rep["message"]
    assert rep["steps"] == n
    (r,) = rep["restarts"]
    assert (r["node"], r["exit"], r["dying_at_step"]) == ("ir_scanner", "killed by SIGKILL", None)
    assert 0 <= r["resumed_at_step"] < n
    assert rep["recorder"]["lost"] == 0
    steps, msgs, counts = _bag_steps(bag)
    pred = predicted_counts(n, int(P["telemetry_every_n_steps"]))
    pred["/magsat/events"] = 1 + 1            # the step-0 schedule and the restarted scanner's event
    for topic, want in pred.items():
        assert counts.get(topic) == want, (topic, counts.get(topic), want)
    for topic in ("/magsat/sensors/ir", "/magsat/sensors/wheel_tach", "/magsat/cmd/joints", "/magsat/truth/odom"):
        assert steps[topic] == set(range(n + 1)), (topic, sorted(set(range(n + 1)) - steps[topic])[:10])
    sim = simulate(P, days, seeds=[int(P["seed"])])
    ir = {int(round(m.header.stamp.sec / DT)): (m.vector.x, m.vector.y) for m in msgs["/magsat/sensors/ir"]}
    np.testing.assert_allclose([ir[k] for k in range(n)], sim.meas[0, :n, :2], rtol=0, atol=EQUIV_ATOL)
    odom = {}
    for m in msgs["/magsat/truth/odom"]:
        o = m.pose.pose.orientation
        odom[int(round(m.header.stamp.sec / DT))] = [o.x, o.y, o.z, o.w]
    q = np.array([odom[k] for k in range(n + 1)])
    q *= np.sign(np.sum(q * sim.q_BN[0], axis=1))[:, None]
    np.testing.assert_allclose(q, sim.q_BN[0], rtol=0, atol=EQUIV_ATOL)


def test_restarts_per_node_are_bounded_by_the_config(tmp_path: Path, ros_domain: int) -> None:
    """restart_max_per_node = 1: the gyro's first death (step 10) is restarted, its second (step 20) ends the
    run naming it, as without --restart."""
    from magsat_ros.core.params import load_params

    assert load_params()["restart_max_per_node"] == 5
    cfg = tmp_path / "scenario.yaml"      # a scenario file holds only what it changes
    cfg.write_text("/**:\n  ros__parameters:\n    restart_max_per_node: 1\n", encoding="utf-8")
    assert load_params(cfg)["restart_max_per_node"] == 1
    f = tmp_path / "faults.yaml"
    f.write_text("faults:\n  - {at: 10.0, fault: node_restart, node: gyro}\n"
                 "  - {at: 20.0, fault: node_restart, node: gyro}\n")
    res = launcher.launch(launcher.LaunchOptions(days=DAYS, domain=ros_domain, config=str(cfg),
                                                 faults=str(f), restart=True, progress=False))
    assert res.code == 1 and res.failed_node == "gyro", res.message
    assert "node 'gyro' died (killed by SIGKILL)" in res.message
    assert [(r["node"], r["dying_at_step"], r["resumed_at_step"]) for r in res.restarts] == [("gyro", 10, 10)]
