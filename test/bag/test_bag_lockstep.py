"""Bags of real lockstep runs of the graph (plant, ir_scanner, gyro, fsw), recorded by the recorder
pre-subscribed to the interface table: full deserialization with rosbags and the mcap readers, ROS schema
names, counts against the nodes' own publish counters and the publishers' sequence numbers, digest identity
of two runs, and fsw substitution (unchanged: no divergence; a changed pitch-loop gain: divergence)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from magsat_ros.bag.digest import bag_digest
from magsat_ros.bag.reader import BagReader

pytest.importorskip("magsat_ros.ros.supervisor.supervisor")
from magsat_ros.ros.runtime.interface import TOPIC_TABLE  # noqa: E402

GRAPH_NODES = ("plant", "ir_scanner", "gyro", "fsw")
IGNORED = {"/rosout", "/parameter_events"}
CORE_TOPICS = {"/magsat/sensors/ir", "/magsat/sensors/gyro", "/magsat/sensors/wheel_tach", "/magsat/cmd/joints",
               "/magsat/cmd/coil_dipole", "/magsat/truth/odom"}


def _checked(res) -> tuple[object, dict]:
    """A run of ``magsat launch --record BAG`` as the CLI runs it (the launcher starts the recorder through
    ``start_recorder``, pre-subscribed to the interface table by default): ended well, with its counters."""
    assert res.code == 0, res.message
    assert res.recorder is not None
    return res, res.recorder


# status topics also tick once per wall second, so they publish while the plant holds step 0 for the recorder
WALL_CLOCK_STATUS = {"/magsat/fsw/status", "/magsat/plant/status"}


def _complete(stats: dict) -> bool:
    """Every step-driven topic recorded from step 0 with nothing lost."""
    return all(s["missed_before_subscribe"] == 0 and s["lost"] == 0 for n, s in stats["topics"].items()
               if n not in IGNORED and n not in WALL_CLOCK_STATUS)


def _run_complete(res) -> tuple[object, dict]:
    """One recorded lockstep run; its recording must be complete from step 0 (the start-up handshake of
    docs/BAGS.md: the plant holds step 0 until the recorder has matched every publisher and every writer has
    matched the recorder). A step-driven message sent before the recorder matched fails here: no rerun."""
    res, stats = _checked(res)
    missed = {n: s["missed_before_subscribe"] for n, s in stats["topics"].items()
              if n not in IGNORED and n not in WALL_CLOCK_STATUS and s["missed_before_subscribe"]}
    lost = {n: s["lost"] for n, s in stats["topics"].items() if n not in IGNORED and s["lost"]}
    assert not missed, f"the recording missed the first step(s): {missed}"
    assert not lost, f"the recorder lost messages: {lost}"
    return res, stats


@pytest.fixture(scope="module")
def runs(recorded_lockstep_runs):
    """The session's two recorded runs (test/conftest.py), each checked complete."""
    tmp, res = recorded_lockstep_runs
    return tmp, _run_complete(res["a"]), _run_complete(res["b"])


def test_lockstep_bag_fully_deserializes_with_rosbags_and_mcap(runs) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    tmp = runs[0]
    with AnyReader([tmp / "a"]) as ar:
        n = sum(1 for conn, _t, raw in ar.messages() if ar.deserialize(raw, conn.msgtype) is not None)
        assert n == sum(c.msgcount for c in ar.connections) > 0
    with open(next((tmp / "a").glob("*.mcap")), "rb") as f:
        m = sum(1 for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert m == n


def test_schema_names_are_ros_names_and_match_the_interface_table(runs) -> None:
    r = BagReader(runs[0] / "a")
    table = {row["topic"]: row["type"] for row in TOPIC_TABLE if row["kind"] == "topic"}
    for name, t in r.topics.items():
        assert re.fullmatch(r"[a-z][a-z0-9_]*/msg/[A-Z][A-Za-z0-9]*", t.type), t.type
        if name in table:
            assert t.type == table[name]
    assert CORE_TOPICS <= set(r.topics)


@pytest.mark.parametrize("which", ["a", "b"])
def test_message_counts_match_what_the_nodes_published(runs, which) -> None:
    """In the bag + missed before the recorder matched (from the publishers' own sequence numbers) = the sum of
    the graph nodes' publish counters; nothing lost after matching."""
    tmp, (res_a, st_a), (res_b, st_b) = runs
    res, stats = (res_a, st_a) if which == "a" else (res_b, st_b)
    r = BagReader(tmp / which)
    in_bag = sum(t.count for n, t in r.topics.items() if n not in IGNORED)
    missed = sum(s["missed_before_subscribe"] for n, s in stats["topics"].items() if n not in IGNORED)
    published = sum(int(res.stats[node]["pub"]) for node in GRAPH_NODES)
    assert stats["lost"] == 0
    # every message is accounted for, except that each wall-clock status publisher (plant, fsw) may send one last
    # status while the launcher is already stopping the recorder
    assert 0 <= published - (in_bag + missed) <= len(WALL_CLOCK_STATUS)
    # the lockstep streams are complete from step 0 (the recorder was subscribed before the graph started)
    assert all(stats["topics"][t]["missed_before_subscribe"] == 0 for t in CORE_TOPICS)


@pytest.mark.parametrize("which", ["a", "b"])
def test_every_lockstep_stream_holds_every_step_through_the_final_one(runs, which) -> None:
    """Truth, sensor and command streams: the distinct header stamps in the bag are exactly the steps 0..n of
    the run, the final state and its answers included (the plant stays up ``end_linger_s`` after the final
    commands; a sample whose writer has exited before the recorder took it would be missing here)."""
    import struct

    from mcap.reader import make_reader

    tmp, (res_a, _), (res_b, _) = runs
    n = (res_a if which == "a" else res_b).steps
    steps: dict[str, set[int]] = {t: set() for t in CORE_TOPICS | {"/magsat/truth/joints", "/clock"}}
    with open(next((tmp / which).glob("*.mcap")), "rb") as f:
        for _s, ch, m in make_reader(f).iter_messages(topics=list(steps)):
            sec, nsec = struct.unpack_from("<iI", m.data, 4)     # header stamp (Clock: clock) after the CDR header
            steps[ch.topic].add(round(sec + nsec * 1e-9))        # t_k = k * 1 s
    for topic, got in steps.items():
        assert got == set(range(n + 1)), (topic, sorted(set(range(n + 1)) - got))


def test_two_lockstep_runs_give_the_same_digest(runs) -> None:
    """Same seed, same config, both recorded by ``magsat launch --record``: the default ``--digest`` agrees."""
    tmp, (_ra, st_a), (_rb, st_b) = runs
    assert _complete(st_a) and _complete(st_b)
    da, db = bag_digest(tmp / "a"), bag_digest(tmp / "b")
    assert CORE_TOPICS <= set(da["topics"])
    # per topic: the payload hash and the count with lockstep re-sends collapsed; how many re-sends a run needed
    # ("repeats") depends on wall-clock timing and is not part of the digest
    def key(d):
        return {t: (v["sha256"], v["count"]) for t, v in d["topics"].items()}

    assert key(da) == key(db) and da["sha256"] == db["sha256"]


def _substitute(bag: Path, *params: str) -> dict:
    env = dict(os.environ)          # the session's private domain and localhost-only discovery (conftest)
    args = [a for p in params for a in ("--param", p)]
    out = subprocess.run([sys.executable, "-m", "magsat_ros.ros.nodes.replay", str(bag), "--substitute", "fsw", "--json",
                          *args], env=env, capture_output=True, text=True, timeout=180)
    assert out.returncode in (0, 1), out.stderr[-800:]
    report = json.loads(out.stdout[out.stdout.index("{"):])
    assert out.returncode == (1 if report["diverged"] else 0)
    return report


def test_substituted_fsw_unchanged_reproduces_the_recorded_commands(runs) -> None:
    r = _substitute(runs[0] / "a")
    assert set(r["outputs"]) == {"/magsat/cmd/joints", "/magsat/cmd/coil_dipole"}
    assert {"/magsat/sensors/ir", "/magsat/sensors/gyro", "/magsat/sensors/wheel_tach"} <= set(r["inputs"])
    assert not r["diverged"] and r["first_divergence"] is None
    assert all(c["recorded"] == c["live"] > 0 for c in r["counts"].values())


def test_substituted_fsw_with_a_changed_gain_diverges_at_the_first_command(runs) -> None:
    r = _substitute(runs[0] / "a", "pitch_loop_natural_frequency_rad_s=0.03")   # nominal 0.02
    f = r["first_divergence"]
    assert r["diverged"] and f["topic"] == "/magsat/cmd/joints" and f["field"] == "effort" and f["t_s"] == 0.0
    # the pitch loop's wheel torque changes; a PD law with a higher natural frequency commands more torque
    assert abs(f["live"][0]) > abs(f["recorded"][0])
    assert r["channels"]["/magsat/cmd/joints/effort"]["max_abs_diff"] > 0
