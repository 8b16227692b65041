"""The Foxglove bridge against a live, recorded graph, through a real WebSocket client (the `websockets` package).

Truths: the Foxglove WebSocket protocol as foxglove-sdk's server speaks it (serverInfo, advertise, subscribe,
binary message data); rclpy's own deserializer on the forwarded CDR, compared field by field with the recorded
bag's message of the same step; the frame transform N -> B against the odometry's q_BN and N -> O against the
orbit frame built with numpy from r and v (docs/INTERFACES.md); the console's range checks (core/ground_commands.py)
and the fsw's verdict for client-published commands, and the bag holding only the command that passed; the
server's refusal of a client publish when commands are off; and a busy port refused in one line, exit 2.
"""
from __future__ import annotations

import asyncio
import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rclpy")
websockets = pytest.importorskip("websockets")

from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from magsat_ros.bag import load_bag  # noqa: E402

PY = sys.executable
MAGSAT = [PY, "-m", "magsat_ros.cli.main"]
RTF = 20.0
MIN_ODOM_FRAMES = 30    # the client listens until the command is accepted and this many odometry frames came
SPAN_S = 3600.0   # long enough for a loaded host: the fixture stops the launch (SIGINT) once the client has its data
ODOM, TF, LOG, FSW = "/magsat/truth/odom", "/foxglove/tf", "/foxglove/log", "/magsat/fsw/status"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_for_line(proc: subprocess.Popen[str], needle: str, timeout: float) -> str:
    assert proc.stderr is not None
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    for line in proc.stderr:
        lines.append(line)
        if needle in line:
            return line
        if time.monotonic() > deadline:
            break
    pytest.fail(f"no {needle!r} within {timeout} s: {''.join(lines)[-3000:]}")


def _frame(m: bytes) -> tuple[int, int, bytes]:
    """(subscription id, log time ns, payload) of a binary messageData frame (opcode 1)."""
    assert m[0] == 1
    return int.from_bytes(m[1:5], "little"), int.from_bytes(m[5:13], "little"), m[13:]


async def _client(port: int, commands: list[str] | None, until: str | None, timeout_s: float) -> dict[str, Any]:
    """Connect, subscribe to odom, the transforms, the log and the fsw status; send ``commands`` once the fsw
    reports; collect until 1 s after a log message contains ``until`` (None: at once) and MIN_ODOM_FRAMES
    odometry frames have come (or the time runs out)."""
    out: dict[str, Any] = {"info": None, "channels": {}, "frames": {}, "status": [], "logs": []}
    want = {ODOM: 1, TF: 2, LOG: 3, FSW: 4}
    topic_of: dict[int, str] = {}
    sent = False
    seen_until = until is None
    retried: set[str] = set()
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                m = await asyncio.wait_for(ws.recv(), 0.5)
            except asyncio.TimeoutError:
                continue
            except websockets.ConnectionClosed as e:     # the server went away: keep what came, say why
                out["closed"] = repr(e)
                break
            if isinstance(m, str):
                d = json.loads(m)
                if d["op"] == "serverInfo":
                    out["info"] = d
                    if commands is None:         # a client publish where the server offers none
                        await ws.send(json.dumps({"op": "advertise", "channels": [
                            {"id": 9, "topic": "/magsat/ground/command", "encoding": "json",
                             "schemaName": "magsat.Command"}]}))
                elif d["op"] == "advertise":
                    subs = []
                    for c in d["channels"]:
                        out["channels"][c["topic"]] = c
                        if c["topic"] in want:
                            topic_of[want[c["topic"]]] = c["topic"]
                            subs.append({"id": want[c["topic"]], "channelId": c["id"]})
                    if subs:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                elif d["op"] == "status":
                    out["status"].append(d)
                    # a channel advertised while this client was connecting can be refused once ("Unknown
                    # channel ID"); a client such as Foxglove subscribes again, so this one does too, once
                    cid = d["message"].rsplit(":", 1)[-1].strip() if "Unknown channel ID" in d["message"] else ""
                    sub = next(({"id": want[t], "channelId": c["id"]} for t, c in out["channels"].items()
                                if t in want and str(c["id"]) == cid), None)
                    if sub is not None and cid not in retried:
                        retried.add(cid)
                        await asyncio.sleep(0.2)
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))
                continue
            if m[0] == 2:                       # the server's time (sim time)
                out.setdefault("times", []).append(int.from_bytes(m[1:9], "little"))
                continue
            sid, t_ns, payload = _frame(m)
            topic = topic_of.get(sid)
            out["frames"].setdefault(topic, []).append((t_ns, payload))
            if topic == LOG:
                rec = json.loads(payload)
                out["logs"].append(rec)
                if until is not None and until in rec["message"]:
                    seen_until = True
            if seen_until and len(out["frames"].get(ODOM, [])) >= MIN_ODOM_FRAMES:
                deadline = min(deadline, time.monotonic() + 1.0)         # enough data: one more second
            if topic == FSW and commands is not None and not sent:
                await ws.send(json.dumps({"op": "advertise", "channels": [
                    {"id": 9, "topic": "/magsat/ground/command", "encoding": "json", "schemaName": "magsat.Command"}]}))
                await asyncio.sleep(0.2)
                for c in commands:
                    await ws.send(b"\x01" + (9).to_bytes(4, "little") + json.dumps({"command": c}).encode())
                sent = True
    return out


@pytest.fixture(scope="module")
def live(tmp_path_factory, module_ros_domains, module_procs) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("foxglove")
    d = module_ros_domains.new()
    port = _free_port()
    bag = tmp / "bag"
    p = module_procs.popen([*MAGSAT, "launch", "--rate", str(RTF), "--days", repr(SPAN_S / 86400.0), "--record",
                            str(bag), "--domain", str(d), "--foxglove", str(port), "--foxglove-commands"],
                           env=module_ros_domains.env(d), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = _wait_for_line(p, "foxglove bridge ready", 120)
    assert ready.startswith("[recorder] ") and "hosted by the recorder" in ready, ready
    got = asyncio.run(_client(port, ["boom 99", "boom 5.1"], "accepted by the fsw", 240))
    if p.poll() is None:
        p.send_signal(signal.SIGINT)       # the launcher stops the graph and finalizes the bag: exit 130
    out, err = p.communicate(timeout=300)
    assert p.returncode in (0, 130) and "closed" not in got, (p.returncode, got.get("closed"), err[-3000:])
    got["bag"] = load_bag(bag, [ODOM, "/magsat/ground/boom_length"])
    return got


def test_server_info_and_channels(live) -> None:
    info, ch = live["info"], live["channels"]
    assert info["name"] == "magsat_ros" and {"clientPublish", "time"} <= set(info["capabilities"])
    odom = ch[ODOM]
    assert odom["encoding"] == "cdr" and odom["schemaEncoding"] == "ros2msg" and odom["schemaName"] == "nav_msgs/msg/Odometry"
    assert "MSG: geometry_msgs/PoseWithCovariance" in odom["schema"]       # the nested definitions travel along
    assert {"/magsat/sensors/ir", "/magsat/cmd/coil_dipole", "/clock"} <= set(ch)
    assert ch[TF]["schemaName"] == "foxglove.FrameTransforms" and ch[LOG]["schemaName"] == "foxglove.Log"


def test_forwarded_cdr_equals_the_bag_message_of_the_same_step(live) -> None:
    frames = live["frames"][ODOM]
    b = live["bag"][ODOM]
    by_stamp = {int(s) * 10**9 + int(n): i for i, (s, n) in enumerate(zip(b["header.stamp.sec"],
                                                                          b["header.stamp.nanosec"]))}
    matched = 0
    for _t, payload in frames:
        m = deserialize_message(payload, Odometry)
        i = by_stamp.get(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
        if i is None:
            continue
        p, o, v, w = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear, m.twist.twist.angular
        got = [p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z]
        want = [b[f"pose.pose.position.{c}"][i] for c in "xyz"] + [b[f"pose.pose.orientation.{c}"][i] for c in "xyzw"]
        want += [b[f"twist.twist.linear.{c}"][i] for c in "xyz"] + [b[f"twist.twist.angular.{c}"][i] for c in "xyz"]
        assert got == want and m.child_frame_id == b["child_frame_id"][i]
        matched += 1
    assert matched >= 20, f"only {matched} of {len(frames)} forwarded odometry messages matched a bag step"


def test_frame_transforms_are_q_BN_and_the_orbit_frame(live) -> None:
    odom = {}
    for _t, payload in live["frames"][ODOM]:
        m = deserialize_message(payload, Odometry)
        odom[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] = m
    checked = 0
    for t_ns, payload in live["frames"][TF]:
        tfs = {t["child_frame_id"]: t for t in json.loads(payload)["transforms"]}
        m = odom.get(t_ns)
        if m is None:
            continue
        o, p, v = m.pose.pose.orientation, m.pose.pose.position, m.twist.twist.linear
        rb = tfs["B"]["rotation"]
        np.testing.assert_allclose([rb[k] for k in "xyzw"], [o.x, o.y, o.z, o.w], rtol=0, atol=1e-12)
        r, vv = np.array([p.x, p.y, p.z]), np.array([v.x, v.y, v.z])
        z = -r / np.linalg.norm(r)
        y = -np.cross(r, vv) / np.linalg.norm(np.cross(r, vv))
        ro = tfs["O"]["rotation"]
        # orientation of O in N: its matrix's columns are x_O, y_O, z_O in N
        np.testing.assert_allclose(Rotation.from_quat([ro[k] for k in "xyzw"]).as_matrix(),
                                   np.column_stack([np.cross(y, z), y, z]), atol=1e-12)
        assert tfs["B"]["parent_frame_id"] == tfs["O"]["parent_frame_id"] == "N"
        checked += 1
    assert checked >= 20


def test_client_commands_are_checked_and_acknowledged(live) -> None:
    logs = [(r["level"], r["message"]) for r in live["logs"] if r["name"] == "commands"]
    assert any(lv == 4 and msg.startswith("boom 99: refused: boom: 99.0 m is out of range [0.0, 12.0]")
               for lv, msg in logs), logs
    assert any(lv == 2 and msg.startswith("boom 5.1: accepted by the fsw: boom_length_m = 5.1") for lv, msg in logs)
    # nothing unchecked reached the fsw: the bag holds the one command that passed
    np.testing.assert_array_equal(live["bag"]["/magsat/ground/boom_length"]["data"], [5.1])


def test_without_commands_a_client_publish_is_refused(ros_domain, procs, ros_domains) -> None:
    port = _free_port()
    p = procs.popen([PY, "-m", "magsat_ros.ros.nodes.foxglove_bridge", "--port", str(port)],
                    env=ros_domains.env(ros_domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None and "foxglove bridge ready" in p.stdout.readline()
    got = asyncio.run(_client(port, None, "never", 3.0))
    assert "clientPublish" not in got["info"]["capabilities"]
    assert any("does not support clientPublish" in s["message"] and s["level"] == 2 for s in got["status"])


def test_a_busy_port_is_one_line_exit_2(tmp_path: Path, ros_domains) -> None:
    d = ros_domains.new()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run([*MAGSAT, "launch", "--days", "0.001", "--domain", str(d), "--foxglove", str(port),
                            "--record", str(tmp_path / "bag")], env=ros_domains.env(d), capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert f"--foxglove: port {port} on 127.0.0.1 is in use" in r.stderr and "Traceback" not in r.stderr
        assert not (tmp_path / "bag").exists()
        r = subprocess.run([PY, "-m", "magsat_ros.ros.nodes.foxglove_bridge", "--port", str(port)],
                           env=ros_domains.env(d), capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and f"127.0.0.1:{port}" in r.stderr, r.stderr


def test_a_bridge_of_its_own_without_a_recorder(tmp_path: Path, procs, ros_domains) -> None:
    """Without --record the bridge is a process of its own (with --record the recorder's process hosts it, as in
    the fixture above): the same odometry and frame transforms reach a client."""
    d = ros_domains.new()
    port = _free_port()
    p = procs.popen([*MAGSAT, "launch", "--rate", str(RTF), "--days", repr(SPAN_S / 86400.0), "--domain", str(d),
                     "--foxglove", str(port)], env=ros_domains.env(d), stdout=subprocess.PIPE,
                    stderr=subprocess.PIPE, text=True)
    ready = _wait_for_line(p, "foxglove bridge ready", 120)
    got = asyncio.run(_client(port, None, None, 240.0))
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
    _out, err = p.communicate(timeout=300)
    assert p.returncode in (0, 130) and "closed" not in got, (p.returncode, got.get("closed"), err[-3000:])
    assert ready.startswith("[foxglove] ") and "hosted" not in ready, ready
    assert len(got["frames"].get(ODOM, [])) >= 20
    test_frame_transforms_are_q_BN_and_the_orbit_frame(got)
