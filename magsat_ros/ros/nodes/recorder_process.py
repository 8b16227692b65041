"""The recorder as a process: start it before a graph, stop it after (``magsat launch --record``, the tests).

``start_recorder(bag, extra_args=(), env=None, expect=None) -> Popen`` returns once the recorder has made its
first discovery pass; ``stop_recorder(proc) -> dict`` finalizes the bag and returns the recorder's counters;
``expect_specs*`` build its ``--expect`` topic specs (from a {topic: (type, QoS)} table, an earlier bag, or the
interface table). Re-exported by ``recorder``.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any, Mapping, Sequence

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ...bag.errors import BagExistsError
from ...core.errors import MagsatError
from ..runtime.interface import NOT_RECORDED

__all__ = ["start_recorder", "stop_recorder", "expect_specs", "expect_specs_from_bag", "expect_specs_from_interface"]


def expect_specs(table: Mapping[str, tuple[str, QoSProfile]]) -> list[str]:
    """``{topic: (pkg/msg/Type, offered QoSProfile)}`` -> ``--expect`` specs (for :func:`start_recorder`)."""
    out = []
    for name, (type_name, qos) in table.items():
        words = ["best_effort" if qos.reliability == ReliabilityPolicy.BEST_EFFORT else "reliable"]
        if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            words.append("transient_local")
        out.append(":".join([name, type_name, *words]))
    return out


def expect_specs_from_bag(bag: str | os.PathLike[str], exclude: Sequence[str] = ("/rosout", "/parameter_events")
                          ) -> list[str]:
    """``--expect`` specs for every topic of an earlier bag (name, type, reliability, durability as offered)."""
    from ...bag.reader import BagReader

    out = []
    for name, t in sorted(BagReader(bag).topics.items()):
        if name in exclude:
            continue
        qos = t.offered_qos_profiles
        words = ["best_effort" if "best_effort" in qos else "reliable"]
        if "transient_local" in qos and "volatile" not in qos:
            words.append("transient_local")
        out.append(":".join([name, t.type, *words]))
    return out


def expect_specs_from_interface() -> list[str]:
    """``--expect`` specs of every topic in the graph's interface table (``nodes.interface.TOPIC_TABLE``).

    For the launcher: ``start_recorder(bag, env=env, expect=expect_specs_from_interface())``.
    """
    from ..runtime.interface import TOPIC_TABLE

    out = []
    for row in TOPIC_TABLE:
        if row.get("kind") != "topic" or row["topic"] in NOT_RECORDED:
            continue
        words = row["qos"].split()
        spec = [row["topic"], row["type"], "best_effort" if "best_effort" in words else "reliable"]
        if "transient_local" in words:
            spec.append("transient_local")
        out.append(":".join(spec))
    return out


def start_recorder(bag: str | os.PathLike[str], *, extra_args: Sequence[str] = (),
                   env: Mapping[str, str] | None = None, ready_timeout_s: float = 20.0,
                   expect: Sequence[str] | None = None) -> subprocess.Popen[str]:
    """Start a recorder process on ``bag`` and return once it has made its first discovery pass.

    For ``magsat launch --record BAG``: call it *before* starting the graph's nodes, with the same ``env``
    (ROS_DOMAIN_ID etc.) as the nodes; stop it with :func:`stop_recorder` after the nodes have finished.
    ``expect``: ``--expect`` specs (see :func:`expect_specs`) of the graph's topics; None (default) = every topic
    of the magsat interface table (:func:`expect_specs_from_interface`), ``()`` = none. A lockstep graph runs its
    first steps within milliseconds of its publishers appearing, faster than discovery, so without them the
    first messages of late-discovered topics are missed (counted as ``missed_before_subscribe``). Expected
    topics that never get a publisher leave no trace in the bag.
    Raises BagExistsError if ``bag`` exists and MagsatError if the recorder does not come up in time.
    """
    if Path(bag).exists():
        raise BagExistsError(f"{bag} exists already, not overwriting")
    cmd = [sys.executable, "-m", "magsat_ros.ros.nodes.recorder", str(bag), "--stats-json", *extra_args]
    for spec in (expect_specs_from_interface() if expect is None else expect):
        cmd += ["--expect", spec]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(env) if env is not None else None)
    ready = {"ok": False}

    def wait_line() -> None:
        while proc.stdout is not None:   # the middleware may print warnings on stdout first
            line = proc.stdout.readline()
            if not line or "recorder ready" in line:
                ready["ok"] = bool(line)
                return

    t = threading.Thread(target=wait_line, daemon=True)
    t.start()
    t.join(ready_timeout_s)
    if not ready["ok"]:
        proc.kill()
        _out, err = proc.communicate()
        last = (err or "").strip().splitlines()[-1:] or ["no output"]
        raise MagsatError(f"recorder for {bag} did not start within {ready_timeout_s} s: {last[0]}")
    return proc


def stop_recorder(proc: subprocess.Popen[str], timeout_s: float = 30.0) -> dict[str, Any]:
    """SIGINT the recorder, wait for it to finalize the bag; return its final counters (see Recorder.stats)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, _err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _err = proc.communicate()
        raise MagsatError(f"recorder did not finalize its bag within {timeout_s} s (killed; "
                          "`magsat bag repair` recovers it)") from None
    lines = [ln for ln in (out or "").splitlines() if ln.startswith("{")]
    try:
        return dict(json.loads(lines[-1]))
    except (IndexError, json.JSONDecodeError):
        raise MagsatError(f"recorder exited with status {proc.returncode} without its counters") from None
