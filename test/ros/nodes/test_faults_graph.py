"""Faults in the ROS graph: a short lockstep run with ``magsat launch --faults FILE --record BAG``. The
recorded /magsat/events carry every start and end at the scheduled sim times, and the graph with the faults
equals the headless simulator with the same schedule (plant-side coil fault, sensor-node gyro fault)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("magsat_ros.ros.supervisor.supervisor")
from magsat_ros.bag.load import typestore_for  # noqa: E402
from magsat_ros.bag.reader import BagReader  # noqa: E402
from magsat_ros.core.errors import MagsatError  # noqa: E402
from magsat_ros.core.faults import load_faults  # noqa: E402
from magsat_ros.core.params import load_params  # noqa: E402
from magsat_ros.ros.supervisor.supervisor import LaunchOptions, launch  # noqa: E402
from magsat_ros.sim import simulate  # noqa: E402

DAYS = 0.001            # 86 control steps of 1 s
SCENARIO = """faults:
  - {at: 10.0, for: 30.0, fault: gyro_bias_step, step_deg_s: 0.05}
  - {at: 20.0, fault: coil_stuck_on, axis: y, dipole_A_m2: 60.0}
  - {at: 30.0, for: 20.0, fault: dropout, sensor: ir}
"""
# graph vs headless: the wheel momentum rebuilt from the wire costs an ulp per step (test_graph.EQUIV_ATOL)
EQUIV_ATOL = 1e-9


def _messages(bag: Path, topic: str) -> list:
    rd = BagReader(bag)
    store = typestore_for(rd.topics.values())
    typ = rd.topics[topic].type
    return [store.deserialize_cdr(m.data, typ) for m in rd.messages([topic])]


def test_faults_file_events_in_bag_and_graph_equals_headless(tmp_path: Path, ros_domain: int) -> None:
    f = tmp_path / "faults.yaml"
    f.write_text(SCENARIO)
    bag = tmp_path / "bag"
    res = launch(LaunchOptions(days=DAYS, domain=ros_domain, record=str(bag), faults=str(f), progress=False))
    assert res.code == 0, res.message
    events = []
    for msg in _messages(bag, "/magsat/events"):
        for st in msg.status:
            kv = {v.key: v.value for v in st.values}
            events.append((float(kv["t_s"]), kv["fault"], kv["phase"], msg.header.stamp.sec))
    assert events[0][1:3] == ("schedule", "loaded")
    assert events[1:] == [(10.0, "gyro_bias_step", "start", 10), (20.0, "coil_stuck_on", "start", 20),
                          (30.0, "dropout", "start", 30), (40.0, "gyro_bias_step", "end", 40),
                          (50.0, "dropout", "end", 50)]
    sim = simulate(load_params(), DAYS, seeds=[0], faults=load_faults(f))
    gyro = {m.header.stamp.sec: m.angular_velocity.y for m in _messages(bag, "/magsat/sensors/gyro")}
    ir = {m.header.stamp.sec: m.vector.y for m in _messages(bag, "/magsat/sensors/ir")}
    ks = np.array(sorted(k for k in gyro if k < 86))
    assert len(ks) >= 80
    np.testing.assert_allclose([gyro[k] for k in ks], sim.meas[0, ks, 2], rtol=0, atol=EQUIV_ATOL)
    assert all(np.isnan(ir[k]) for k in range(30, 50) if k in ir)
    odom = {m.header.stamp.sec: m.pose.pose.orientation for m in _messages(bag, "/magsat/truth/odom")}
    q = np.array([[odom[k].x, odom[k].y, odom[k].z, odom[k].w] for k in ks])
    qs = sim.q_BN[0, ks]
    q *= np.sign(np.sum(q * qs, axis=1))[:, None]
    np.testing.assert_allclose(q, qs, rtol=0, atol=EQUIV_ATOL)


def test_launch_refuses_a_bad_fault_file(tmp_path: Path, ros_domain: int) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("faults:\n  - {at: 5.0, fault: gyro_bias_step, step_deg_s: 7.0}\n")
    with pytest.raises(MagsatError, match=r"entry 1 \(gyro_bias_step\): step_deg_s = 7.0 is out of range"):
        launch(LaunchOptions(days=DAYS, domain=ros_domain, faults=str(f), progress=False))


def test_console_fault_command_parses_and_refuses_bad_specs() -> None:
    from magsat_ros.ros.nodes.ground import CommandError, parse_command

    p = load_params()
    cmd = parse_command("fault coil_stuck_on axis=z dipole_A_m2=40 for=60", p)
    assert (cmd.word, cmd.is_control, cmd.value) == ("fault", True, "coil_stuck_on axis=z dipole_A_m2=40 for=60")
    with pytest.raises(CommandError, match=r"dipole_A_m2 = 400 is out of range \[-200.0, 200.0\]"):
        parse_command("fault coil_stuck_on axis=z dipole_A_m2=400", p)
    with pytest.raises(CommandError, match=r"unknown fault 'meltdown'"):
        parse_command("fault meltdown", p)


def test_runtime_fault_from_the_console_jams_the_boom_and_lands_in_the_bag(tmp_path: Path, ros_domain: int) -> None:
    """Script: boom command at 10 s, ``fault boom_jam for=30`` at 20 s through /magsat/plant/fault."""
    script = tmp_path / "s.txt"
    script.write_text("at 10 boom 5.5\nat 20 fault boom_jam for=30\n")
    bag = tmp_path / "bag"
    res = launch(LaunchOptions(days=DAYS, domain=ros_domain, record=str(bag), script=str(script), progress=False))
    assert res.code == 0, res.message
    ev = [({v.key: v.value for v in st.values}) for m in _messages(bag, "/magsat/events") for st in m.status]
    jam = [e for e in ev if e["fault"] == "boom_jam"]
    assert [e["phase"] for e in jam] == ["scheduled", "start", "end"]
    t0, t1 = float(jam[1]["t_s"]), float(jam[2]["t_s"])
    assert t0 in (20.0, 21.0) and t1 == t0 + 30.0 and float(jam[0]["start"]) == t0
    boom = {m.header.stamp.sec: m.position[1] for m in _messages(bag, "/magsat/truth/joints")}
    rate = load_params()["trim_boom_rate_m_s"]
    k0, k1 = int(t0), int(t1)
    # the boom ramps at its rate toward 5.5 m, stops for exactly the jam window, then ramps on
    assert boom[k0 - 1] < boom[k0]
    assert all(boom[k] == boom[k0] for k in range(k0, k1 + 1) if k in boom)
    assert boom[k1 + 5] == pytest.approx(boom[k0] + 5 * rate, abs=1e-12)


UPLINK = """faults:
  - {at: 5.0, for: 10.0, fault: command_loss}
  - {at: 25.0, for: 10.0, fault: command_delay, delay_s: 20.0}
"""


def test_uplink_faults_in_the_graph_lose_and_delay_commands_as_headless(tmp_path: Path, ros_domain: int
                                                                        ) -> None:
    """``boom 5.5`` at 10 s falls in a command_loss window: no acknowledgement, the boom never moves; ``boom
    6.0`` at 30 s falls in a 20 s command_delay window: the fsw applies it from step 50. Truth: the headless
    simulator with the same script and faults (core.faults.filter_commands), to the graph's wire rounding."""
    f = tmp_path / "uplink.yaml"
    f.write_text(UPLINK)
    script = tmp_path / "s.txt"
    script.write_text("at 10 boom 5.5\nat 30 boom 6.0\n")
    bag = tmp_path / "bag"
    res = launch(LaunchOptions(days=DAYS, domain=ros_domain, record=str(bag), faults=str(f), script=str(script),
                               progress=False))
    assert res.code == 0, res.message
    assert "some commands were refused or unacknowledged" in res.message
    p = load_params()
    cmds = [(10.0, "boom_length_m", 5.5), (30.0, "boom_length_m", 6.0)]
    sim = simulate(p, DAYS, seeds=[0], commands=cmds, faults=load_faults(f))
    L0 = p["trim_boom_length_initial_m"]
    boom = {m.header.stamp.sec: m.position[1] for m in _messages(bag, "/magsat/truth/joints")}
    cmd = {m.header.stamp.sec: m.position[1] for m in _messages(bag, "/magsat/cmd/joints")}
    # lost: the commanded length stays the initial one through the delay; delayed: the new command from step 50
    assert all(cmd[k] == L0 for k in range(0, 50) if k in cmd)
    assert all(cmd[k] == 6.0 for k in range(50, 86) if k in cmd)
    ks = np.array(sorted(k for k in boom if k < 86))
    # a recorder that matches late misses the first steps (docs/ROBUSTNESS.md); the facts are from step 10 on
    assert set(range(11, 86)) <= set(ks.tolist()), sorted(set(range(11, 86)) - set(ks.tolist()))
    np.testing.assert_allclose([boom[k] for k in ks], sim.boom_length_m[0, ks], rtol=0, atol=1e-12)
    assert boom[49] == L0 and boom[52] > L0
    odom = {m.header.stamp.sec: m.pose.pose.orientation for m in _messages(bag, "/magsat/truth/odom")}
    q = np.array([[odom[k].x, odom[k].y, odom[k].z, odom[k].w] for k in ks])
    qs = sim.q_BN[0, ks]
    q *= np.sign(np.sum(q * qs, axis=1))[:, None]
    np.testing.assert_allclose(q, qs, rtol=0, atol=EQUIV_ATOL)
    status = [{v.key: v.value for v in st.values} for m in _messages(bag, "/magsat/fsw/status") for st in m.status]
    last = status[-1]
    assert (last["command_count"], last["commands_lost"], last["last_command_step"]) == ("1", "1", "50")
