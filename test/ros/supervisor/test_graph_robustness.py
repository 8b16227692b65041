"""The lockstep graph as real processes: soak counts and memory, the soak's bag diagnosed (`magsat diagnose
--figures`), a node killed mid-run, two graphs side by side.

Each graph on its own ROS domain from the conftest allocator (two for the side-by-side test), localhost
discovery; every process is started through `magsat launch` / `magsat soak` in its own process group, which
the conftest's teardown stops if anything is left.
Independent truths: the message count the plant's publish schedule predicts from the step count (one
message per step plus the step-0 state), the node we killed ourselves, the domain each graph was given, the
super-rotation scale the graph flew (King-Hele, seed Eq. 1) for the diagnosis of its bag.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from magsat_ros.bag.info import bag_info
from magsat_ros.core.params import load_params
from magsat_ros.ros.supervisor.soak import TELEMETRY_TOPICS, child_processes, predicted_counts

PY = sys.executable
DT = float(load_params()["control_period_s"])


def _start(procs, domains, *args: str, domain: int | None = None) -> tuple[subprocess.Popen[str], int]:
    """``magsat ARGS --domain D --json`` on ``domain`` (default: a fresh one); stopped by the ``procs`` teardown
    if left."""
    domain = domains.new() if domain is None else domain
    p = procs.popen([PY, "-m", "magsat_ros.cli.main", *args, "--domain", str(domain), "--json"],
                    env=domains.env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return p, domain


def _finish(p: subprocess.Popen[str], timeout: float) -> tuple[int, dict, str]:
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGINT)
        try:
            out, err = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
        pytest.fail(f"did not finish within {timeout} s: {err[-2000:]}")
    try:
        rep = json.loads(out)
    except json.JSONDecodeError:
        rep = {}
    return p.returncode, rep, err


# Memory bound of the short soak: no process may grow by more than 16 MiB between the first and the last hour
# of a 0.3-day run (25,920 steps: many wall seconds even at ~1,000 steps/s, so the plant's once-per-wall-second
# statistics records, which date the samples, reach both the first and the last window). The plant's RSS rises
# by ~8 MB over its first hours and then stays flat (the 5-day `magsat soak` of docs/ROBUSTNESS.md: <= 8.0 MB
# first -> last hour over 5 days; 8.0 MB here over 0.3 d, so an 8 MiB bound sat at the edge). The windows are
# ~22,000 steps apart: a leak of one 80-byte message per step would add ~1.8 MB, so this short run cannot see
# small leaks (the 5-day figure does); it catches a per-step leak of > ~0.8 kB a step and unbounded queues in
# the recorder (a bag's worth of messages).
RSS_GROWTH_BOUND_KB = 16 * 1024


# The soak flies the graph super-rotation scenario (default physics, boom at trim, loose roll-yaw bound) for the
# diagnoser's shortest flight: two training arcs of 1.5 orbits (2 x 2.34 h) and one held out fit in 0.3 d.
SOAK_DAYS = 0.3
SCENARIO = Path(__file__).resolve().parents[3] / "config" / "scenario_graph_superrotation.yaml"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def soak_run(tmp_path_factory, module_procs, module_ros_domains) -> dict:
    """One `magsat soak --bag DIR`: its report for the counts and memory, its bag for the diagnoser."""
    bag = tmp_path_factory.mktemp("soak") / "bag"
    p, _d = _start(module_procs, module_ros_domains, "soak", "--days", str(SOAK_DAYS), "--sample-s", "0.25",
                   "--config", str(SCENARIO), "--bag", str(bag))
    code, rep, err = _finish(p, 900)
    return {"code": code, "report": rep, "stderr": err, "bag": bag}


def test_soak_count_equals_the_step_prediction_and_memory_is_flat(soak_run) -> None:
    n = int(round(SOAK_DAYS * 86400 / DT))
    code, rep, err = soak_run["code"], soak_run["report"], soak_run["stderr"]
    assert rep, err[-3000:]
    assert rep["steps"] == n
    # every step-driven topic from step 0: a recording that missed its first step fails here
    assert code == 0 and rep["all_predicted_match"], {k: v for k, v in rep["topics"].items() if v["match"] is False}
    pred = predicted_counts(n, int(load_params()["telemetry_every_n_steps"]))
    for name, want in pred.items():
        assert rep["topics"][name]["recorded"] == want
    assert rep["bag_complete"] and rep["recorder_lost"] == 0
    assert {"plant", "fsw", "gyro", "ir_scanner", "recorder", "launcher"} <= set(rep["memory"])
    for name, m in rep["memory"].items():
        assert m["growth_kB"] is not None and m["growth_kB"] <= RSS_GROWTH_BOUND_KB, (name, m)
        assert m["peak_rss_kB"] > 10_000                 # a real Python process was sampled


def test_diagnose_with_figures_on_the_graphs_bag_names_the_superrotation_it_flew(soak_run, tmp_path: Path) -> None:
    """`magsat diagnose BAG --figures DIR --json` on the bag the soak recorded from the graph (separate node
    processes in lockstep, the recorder), against the default co-rotating prelaunch model (nominal_model.yaml).
    Truth: the graph flew King-Hele super-rotation at scale 1 (seed Eq. 1, config/magsat.yaml). The verdict must
    name it alone, the fit must find scale 1 within 0.05 with 1 inside its 90 % interval, the corrected model must
    close the held-out RA and declination gap to a tenth, and the three figures must be PNG images matplotlib
    decodes. (The graph diagnosed against its own configuration is not a clean null on this exact odometry: a
    sub-arcsecond residual the per-arc restarts leave is reported as structure; see docs/DIAGNOSIS.md 4b.)"""
    from matplotlib.image import imread

    assert soak_run["code"] == 0, soak_run["stderr"][-3000:]
    figs = tmp_path / "figures"
    r = subprocess.run([PY, "-m", "magsat_ros.cli.main", "diagnose", str(soak_run["bag"]), "--train", "0.2",
                        "--figures", str(figs), "--json"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    rep = json.loads(r.stdout)
    assert {"flight", "noise", "where", "which", "verdict", "shrinkage", "cost", "model", "figures"} <= set(rep)
    fl = rep["flight"]
    assert fl["span_days"] == pytest.approx(SOAK_DAYS) and fl["arcs_train"] == 2 and fl["arcs_holdout"] == 1, fl
    assert Path(rep["model"]).name == "nominal_model.yaml"
    assert rep["verdict"] == {"verdict": "effect superrotation", "kind": "single", "effects": ["superrotation"]}
    fit = rep["which"]["fit"]["superrotation"]
    assert fit["params"] == ["atmosphere_superrotation_scale"]
    (value,), ((lo, hi),) = fit["value"], fit["ci90"]
    assert abs(value - 1.0) < 0.05 and lo <= 1.0 <= hi, fit
    for ch in ("ra_deg", "dec_deg"):
        c = rep["shrinkage"]["channels"][ch]
        assert c["rms_after"] < 0.1 * c["rms_before"], (ch, c)
    files = [Path(f) for f in rep["figures"]]
    assert sorted(f.name for f in files) == ["pitch_axis_trace.png", "residual_spectrum.png", "residual_vs_phase.png"]
    for f in files:
        assert f.parent == figs and f.read_bytes()[:8] == PNG
        img = imread(f)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200 and img.std() > 0.01, (f, img.shape)


def _wait_stepping(bag: Path, proc: subprocess.Popen[str], timeout: float) -> None:
    """Until the recorder has flushed a chunk of the run (the plant is stepping)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, "launch ended before the kill"
        files = list(bag.glob("*.mcap"))
        if files and files[0].stat().st_size > 60_000:
            return
        time.sleep(0.2)
    pytest.fail("graph did not start stepping")


@pytest.mark.parametrize("victim", ["gyro", "fsw"])
def test_a_node_killed_mid_run_is_named_and_the_bag_is_finalized(tmp_path: Path, victim: str, procs,
                                                                 ros_domains) -> None:
    bag = tmp_path / "bag"
    p, _dom = _start(procs, ros_domains, "launch", "--days", "0.2", "--record", str(bag))
    try:
        _wait_stepping(bag, p, 120)
        kids = {name: pid for pid, name in child_processes(p.pid).items()}
        assert victim in kids, kids
        os.kill(kids[victim], signal.SIGKILL)
        t_kill = time.monotonic()
        code, rep, err = _finish(p, 120)
        t_end = time.monotonic()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert code == 1, err[-3000:]
    assert rep["failed_node"] == victim and f"'{victim}'" in rep["message"] and "SIGKILL" in rep["message"]
    # noticed within the launcher's stop timeout (10 s) plus the recorder's finalization, not at the run's end
    assert t_end - t_kill < 60.0
    assert rep["steps"] < int(round(0.2 * 86400 / DT))
    info = bag_info(bag)                                  # opens with no repair
    assert not info["truncated"] and all(f["complete"] for f in info["files"])
    rec = info["recorder"]
    assert rec["received"] == rec["written"] == info["message_count"]
    assert sum(t["count"] for t in info["topics"]) == info["message_count"]
    odom = next(t for t in info["topics"] if t["name"] == "/magsat/truth/odom")
    # distinct states (the plant re-sends the awaited truth every lockstep_retry_s while the dead node is being
    # noticed; those repeats carry the same bytes and are counted apart)
    from magsat_ros.bag.digest import bag_digest

    d = bag_digest(bag, exclude=())["topics"]["/magsat/truth/odom"]
    assert odom["count"] == d["count"] + d["repeats"]
    assert 0 < d["count"] <= rep["steps"] + 1


def test_two_graphs_side_by_side_do_not_cross_talk(tmp_path: Path, procs, ros_domains) -> None:
    script = tmp_path / "a.script"
    script.write_text("at 60 boom 6.0\n")
    da, db = 0.004, 0.006
    bags = {"a": tmp_path / "a", "b": tmp_path / "b"}
    pa, dom_a = _start(procs, ros_domains, "launch", "--days", str(da), "--record", str(bags["a"]), "--script",
                       str(script))
    pb, dom_b = _start(procs, ros_domains, "launch", "--days", str(db), "--record", str(bags["b"]))
    assert dom_a != dom_b
    (ca, ra, ea), (cb, rb, eb) = _finish(pa, 300), _finish(pb, 300)
    assert ca == 0, ea[-3000:]
    assert cb == 0, eb[-3000:]
    info = {k: bag_info(v) for k, v in bags.items()}
    cnt = {k: {t["name"]: t for t in i["topics"]} for k, i in info.items()}
    na, nb = round(da * 86400 / DT), round(db * 86400 / DT)
    assert ra["steps"] == na and rb["steps"] == nb
    for k, n in (("a", na), ("b", nb)):
        c = cnt[k]
        odom = c["/magsat/truth/odom"]
        # exactly its own steps from step 0, none of the other's
        assert odom["lost"] == 0 and odom["missed_before_subscribe"] == 0 and odom["count"] == n + 1
        assert c["/clock"]["count"] <= n + 1
        assert info[k]["end_ns"] == n * int(round(DT * 1e9))
    # the ground command of graph a is in a's bag only
    assert cnt["a"]["/magsat/ground/boom_length"]["count"] == 1
    assert cnt["b"].get("/magsat/ground/boom_length", {"count": 0})["count"] == 0


def test_recorder_sigkilled_during_a_launch_loses_at_most_one_flush_and_repair_recovers_the_rest(
        tmp_path: Path, procs, ros_domains) -> None:
    """SIGKILL the recorder of a real `magsat launch --record` run; `magsat bag repair` gives a complete bag.

    Truth: the plant's own step count. What the recorder had not yet closed into a chunk (at most
    ``bag_flush_period_s`` of data) is lost; the plant keeps stepping until the launcher, polling every 50 ms,
    stops it. Tolerance: lost odometry messages <= the measured step rate x (bag_flush_period_s + 1 s for the
    launcher to notice and the plant to stop), and what is recovered is one gap-free run of steps.
    """
    import numpy as np

    from magsat_ros.bag.load import load_bag

    bag = tmp_path / "bag"
    p, _dom = _start(procs, ros_domains, "launch", "--days", "0.2", "--record", str(bag))
    try:
        _wait_stepping(bag, p, 120)
        time.sleep(1.5)
        kids = {name: pid for pid, name in child_processes(p.pid).items()}
        assert "recorder" in kids, kids
        os.kill(kids["recorder"], signal.SIGKILL)
        code, rep, err = _finish(p, 120)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert code == 1 and rep["failed_node"] == "recorder" and "SIGKILL" in rep["message"], err[-2000:]
    before = bag_info(bag)
    assert before["truncated"]                         # killed: no summary, no footer
    rp = subprocess.run([PY, "-m", "magsat_ros.cli.main", "bag", "repair", str(bag), "--json"],
                        capture_output=True, text=True, timeout=120)
    assert rp.returncode == 0, rp.stderr[-2000:]
    after = bag_info(bag)
    assert not after["truncated"] and all(f["complete"] for f in after["files"])
    assert after["message_count"] >= before["message_count"]
    odom = load_bag(bag, ["/magsat/truth/odom"])["/magsat/truth/odom"]
    k = np.round((odom["header.stamp.sec"] + odom["header.stamp.nanosec"] * 1e-9) / DT).astype(int)
    # one gap-free run of steps; a step appears twice where the plant re-sent its truth (lockstep retry on a
    # loaded host), never out of order
    assert k.size > 0 and np.all(np.diff(k) >= 0) and np.all(np.diff(np.unique(k)) == 1), np.flatnonzero(np.diff(k) != 1)
    rate = rep["steps"] / max(rep["run_wall_s"], 1e-9)
    lost = rep["steps"] + 1 - (k[-1] + 1)
    flush = float(load_params()["bag_flush_period_s"])
    assert 0 <= lost <= rate * (flush + 1.0), (lost, rate)


HERE = Path(__file__).resolve().parent
# Topics whose content is the trajectory and what reaches the actuators (state, sensors, commands).
TRAJECTORY_TOPICS = ("/magsat/truth/odom", "/magsat/truth/joints", "/magsat/truth/euler_BO",
                     "/magsat/truth/external_torque", "/magsat/sensors/ir", "/magsat/sensors/gyro",
                     "/magsat/sensors/wheel_tach", "/magsat/cmd/joints", "/magsat/cmd/coil_dipole")


def _missing_steps(bag: Path, n: int) -> dict[str, list[int]]:
    """Per trajectory topic, the steps 0..n (telemetry: those it is sent at) whose header stamp is not in the bag."""
    import struct

    from mcap.reader import make_reader

    every = int(load_params()["telemetry_every_n_steps"])
    seen: dict[str, set[int]] = {t: set() for t in TRAJECTORY_TOPICS}
    with open(next(bag.glob("*.mcap")), "rb") as f:
        for _s, ch, m in make_reader(f).iter_messages(topics=list(TRAJECTORY_TOPICS)):
            sec, nsec = struct.unpack_from("<iI", m.data, 4)
            seen[ch.topic].add(int(round((sec + nsec * 1e-9) / DT)))
    telemetry = set(range(0, n, every))
    return {t: sorted((telemetry if t in TELEMETRY_TOPICS else set(range(n + 1))) - got)[:20]
            for t, got in seen.items()}


def _fsw_verdicts(bag: Path) -> list[dict[str, str]]:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from magsat_ros.bag.reader import BagReader

    out = []
    for m in BagReader(bag).messages(["/magsat/fsw/status"]):
        for st in deserialize_message(m.data, DiagnosticArray).status:
            out.append({kv.key: kv.value for kv in st.values})
    return out


def test_bad_messages_on_the_command_topics_are_rejected_and_change_nothing(tmp_path: Path, procs,
                                                                            ros_domains) -> None:
    """A foreign node publishes NaN, +-inf, out-of-range floats and unknown mode strings onto the ground topics.

    Truth: a run of the same graph without the foreign node. The fsw must reject every message with a reason
    (its status after each command: accepted false, a non-empty reason), and the two bags' trajectory and
    actuator-command topics must be byte-identical (per-topic SHA-256 of the CDR payloads, lockstep re-sends
    collapsed), i.e. the plant's state is unchanged and nothing beyond the unchanged command was sent.
    """
    from magsat_ros.bag.digest import bag_digest

    # 0.02 d = 1,728 lockstep steps: several seconds of graph time even on a fast machine, so the foreign node's
    # ~1 s of commands (sent once the graph steps) all reach the fsw before the run ends.
    days = 0.02
    n = int(round(days * 86400 / DT))
    want = predicted_counts(n, int(load_params()["telemetry_every_n_steps"]))
    digests = {}
    for label in ("clean", "bad"):
        bag = tmp_path / label
        dom = ros_domains.new()
        pub = None
        if label == "bad":
            pub = procs.popen([PY, str(HERE / "bad_publisher.py"), str(tmp_path / "sent.json")],
                              env=ros_domains.env(dom), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        p, _dom = _start(procs, ros_domains, "launch", "--days", str(days), "--record", str(bag), domain=dom)
        code, rep, err = _finish(p, 300)
        if pub is not None:
            try:
                pout, perr = pub.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                pub.kill()
                pout, perr = pub.communicate()
            assert pub.returncode == 0, perr[-2000:]
        assert code == 0, err[-3000:]
        d = bag_digest(bag, exclude=())["topics"]
        # the recording holds every step from step 0 through the final one (no rerun of an incomplete one), each
        # once: bag_digest's counts are of distinct messages (a lockstep re-send, a byte-identical repeat of the
        # previous message on its topic, is counted in "repeats" instead)
        missing = _missing_steps(bag, n)
        assert not any(missing.values()), (label, {t: ks for t, ks in missing.items() if ks})
        got = {t: d[t]["count"] if t in d else 0 for t in TRAJECTORY_TOPICS}
        assert got == {t: want[t] for t in TRAJECTORY_TOPICS}, label
        digests[label] = {t: d[t]["sha256"] for t in TRAJECTORY_TOPICS}
        if label == "bad":
            bad_bag = bag
    assert digests["bad"] == digests["clean"]
    sent = json.loads((tmp_path / "sent.json").read_text())
    verdicts = [v for v in _fsw_verdicts(bad_bag) if v.get("last_command.name")]
    # every bad message produced one status (published at once after each command), each a rejection
    assert max(int(v["command_count"]) for v in verdicts) == len(sent)
    by_count = {int(v["command_count"]): v for v in verdicts}
    assert sorted(by_count) == list(range(1, len(sent) + 1))     # one status after each command
    # (messages on different topics may reach the fsw in another order than sent: compare as multisets)
    topics = sorted(t for t, _v in sent)
    names = []
    for v in by_count.values():
        name = v["last_command.name"]             # the core's command name (boom_length_m, mode, ...)
        names.append("fsw_mode" if name == "mode" else next(t for t in set(topics) if name.startswith(t)))
        assert v["last_verdict.accepted"].lower() in ("false", "0"), v
        assert v["last_verdict.reason"].strip(), v
    assert sorted(names) == topics
