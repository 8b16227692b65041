"""Node restart: the ``node_restart`` fault, a restarted node's resume, and the fsw's ground state.

Used by the sensor nodes (``common.SensorNode``) and the fsw through ``NodeRestart``; the launcher side is
``magsat launch --restart`` (``ros/supervisor/supervisor.py``). Documentation: docs/FAULTS.md, docs/ROBUSTNESS.md.

- ``node_restart`` fault (scenario YAML, ``node: fsw|ir_scanner|gyro``): the named node SIGKILLs itself (no
  cleanup) when it is asked for the first step k >= the fault's start step, before it answers it: a
  deterministic stand-in for a crash. It first publishes one record with ``dying_at_step`` on /magsat/stats
  (acknowledged before the kill), so the supervisor can report the step.
- A restarted node (ROS parameter ``restarted:=true``, set by the launcher) skips the node_restart faults that
  start at or before the first step it handles (it died there already), and before it answers anything it
  waits until every reader of each of its ``/magsat/*`` publishers has matched them: the graph's own readers
  (the subscribers column of ``nodes.interface.TOPIC_TABLE``: plant, fsw, sensors) and the nodes named in
  ``restart_readers`` (the launcher passes ``recorder`` with ``--record``) must appear in
  ``get_subscriptions_info_by_topic`` and ``publisher.get_subscription_count()`` must reach the number of
  readers listed there; bounded by ``restart_match_timeout_s``, then ``restart_settle_s`` more for the
  readers' side of the match (a best-effort reader drops samples from a writer it has not matched yet; the
  writer cannot see that, hence a settle time). The prototype compared the matched count with the readers
  the new node had discovered so far, which passes before the recorder is discovered at all: the bag lost
  the restarted node's first steps.
- At its first step the restarted node publishes one event on ``/magsat/events`` (DiagnosticArray, stamped
  with that step's sim time, as the plant's fault events): name ``node_restart/NODE``, level WARN, keys
  ``fault`` = node_restart, ``phase`` = restarted, ``node``, ``t_s``, ``step``, ``restart_index``, ``params``.
- The fsw's ground-settable state (``fsw_ground_state``) is what its /magsat/fsw/status publishes: mode, coils,
  pitch bias, roll-yaw bound, dump band, boom command, plus the command counters. The fsw sends it in its
  statistics records on /magsat/stats (at once after every ground command, and once a wall second); the
  supervisor passes the last one to the restarted fsw as ``restore_state`` (JSON), which ``restore_fsw_state``
  applies through the flight logic's own command handler. Not restorable: the internal filter state (roll
  average ring, last valid sensor values, dump latch, coil firing), which starts afresh as at power-up, and
  ground commands still held by a ``command_delay``.
"""
from __future__ import annotations

import json
import os
import signal
import time
from typing import Any

__all__ = ["NodeRestart", "fsw_ground_state", "restore_fsw_state", "graph_readers", "RESTART_PARAMS",
           "EVENT_PHASE"]

# ROS parameters of the restart machinery (declared by NodeRestart if the command line did not set them)
RESTART_PARAMS: dict[str, Any] = {"restarted": False, "restart_readers": "", "restart_index": 0,
                                  "restore_state": ""}
EVENT_PHASE = "restarted"
GRAPH_NODES = ("plant", "fsw", "ir_scanner", "gyro")
# status key of each ground command's current value in FlightLogic.status() (the rest are named as the command)
STATUS_KEY = {"boom_length_m": "boom_length_cmd_m", "fsw_mode": "mode"}


def graph_readers() -> dict[str, set[str]]:
    """{topic: graph nodes subscribing to it} from the interface table (the ground console is optional)."""
    from .interface import TOPIC_TABLE

    out: dict[str, set[str]] = {}
    for row in TOPIC_TABLE:
        if row.get("kind") == "topic":
            names = {s.strip() for s in row["subscribers"].split(",") if s.strip() in GRAPH_NODES}
            if row["topic"].startswith("/magsat/sensors/"):
                names.discard("plant")   # the plant watches sensors only after a re-send (to name a silent one)
            out[row["topic"]] = names
    return out


class NodeRestart:
    """The restart side of one node: its node_restart kill steps, its resume after a restart."""

    def __init__(self, node: Any, faults_file: str, dt: float) -> None:
        for key, default in RESTART_PARAMS.items():
            if not node.has_parameter(key):
                node.declare_parameter(key, default)
        self.node = node
        self.name = node.get_name()
        self.dt = float(dt)
        self.restarted = bool(node.get_parameter("restarted").value)
        self.index = int(node.get_parameter("restart_index").value)
        self.kill_steps: list[int] = []
        if faults_file:
            from ...core.faults import load_faults

            self.kill_steps = sorted(f.start_step(self.dt) for f in load_faults(faults_file).faults
                                     if f.name == "node_restart" and f.params.get("node") == self.name)
        self.first_k: int | None = None
        self._events = None
        if self.restarted:
            from diagnostic_msgs.msg import DiagnosticArray

            from .qos import COMMAND

            self._events = node.create_publisher(DiagnosticArray, "/magsat/events", COMMAND)

    @property
    def active(self) -> bool:
        """False when there is nothing to do per step (no kill scheduled, not restarted): callers may skip."""
        return bool(self.kill_steps) or (self.restarted and self.first_k is None)

    # ---------------------------------------------------------------- per step
    def before_step(self, k: int) -> None:
        """Call before answering a new step k (not a re-sent one): announce a resume, or die if scheduled."""
        if self.first_k is None:
            self.first_k = k
            if self.restarted:
                self.kill_steps = [s for s in self.kill_steps if s > k]
                self._announce(k)
        if self.kill_steps and self.kill_steps[0] <= k:
            self._die(k)

    def _die(self, k: int) -> None:
        self.node.publish_record({"dying_at_step": k}, wait_s=1.0)     # acknowledged before the kill
        os.kill(os.getpid(), signal.SIGKILL)

    def _announce(self, k: int) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from . import conversions as cv

        msg = DiagnosticArray()
        cv.stamp(k, self.dt, msg.header.stamp)
        st = DiagnosticStatus(name=f"node_restart/{self.name}", hardware_id="magsat",
                              level=DiagnosticStatus.WARN,
                              message=f"{self.name} restarted (restart {self.index}), resumed at step {k}")
        vals = {"fault": "node_restart", "phase": EVENT_PHASE, "node": self.name, "t_s": repr(k * self.dt),
                "step": str(k), "restart_index": str(self.index), "params": json.dumps({"node": self.name})}
        st.values = [KeyValue(key=a, value=b) for a, b in vals.items()]
        msg.status = [st]
        assert self._events is not None
        self._events.publish(msg)
        self.node.n_pub += 1
        self.node.publish_record({"resumed_at_step": k, "restart_index": self.index})

    # ---------------------------------------------------------------- start-up of a restarted node
    def wait_for_readers(self) -> dict[str, Any]:
        """A restarted node: wait (bounded) until its publishers have matched every reader (see module doc)."""
        if not self.restarted:
            return {}
        p = self.node.params
        extra = {r.strip() for r in str(self.node.get_parameter("restart_readers").value).split(",") if r.strip()}
        table = graph_readers()
        from .interface import NOT_RECORDED, STATS_READER, STATS_TOPIC

        pubs = [pb for pb in self.node.publishers if pb.topic_name.startswith("/magsat/")]
        t0 = time.monotonic()
        deadline = t0 + float(p["restart_match_timeout_s"])
        missing: list[str] = []
        while True:
            missing = []
            for pb in pubs:
                infos = self.node.get_subscriptions_info_by_topic(pb.topic_name)
                want = table.get(pb.topic_name, set()) | (set() if pb.topic_name in NOT_RECORDED else extra)
                if pb.topic_name == STATS_TOPIC:      # the supervisor that restarted it (its resumed record)
                    want = want | {STATS_READER}
                if not want <= {i.node_name for i in infos} or pb.get_subscription_count() < max(len(want),
                                                                                                len(infos)):
                    missing.append(pb.topic_name)
            if not missing or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        waited = time.monotonic() - t0
        if missing:
            self.node.get_logger().warning(f"restart: readers not matched within restart_match_timeout_s = "
                                           f"{float(p['restart_match_timeout_s']):g} s on {', '.join(missing)}")
        time.sleep(float(p["restart_settle_s"]))
        return {"match_wait_s": waited, "unmatched": missing}


# -------------------------------------------------------------------- fsw ground-settable state
def fsw_ground_state(fsw: Any) -> dict[str, Any]:
    """The fsw's ground-settable state as its /magsat/fsw/status publishes it (operator units: deg, rpm, m,
    mode string, bool), plus ``command_count``, ``last_command_step``, ``commands_lost``."""
    from .conversions import GROUND_COMMANDS

    st = fsw.logic.status(0)
    out: dict[str, Any] = {name: st[STATUS_KEY.get(name, name)] for name in GROUND_COMMANDS}
    out.update(command_count=int(fsw.command_count), last_command_step=int(fsw.last_command_step),
               commands_lost=int(getattr(fsw, "commands_lost", 0)))
    return out


def restore_fsw_state(fsw: Any) -> dict[str, Any]:
    """Apply the parameter ``restore_state`` (JSON of ``fsw_ground_state``) to a new fsw, through the flight
    logic's command handler (range-checked as a ground command); returns what was applied ({} if none)."""
    if not fsw.has_parameter("restore_state"):
        return {}
    text = str(fsw.get_parameter("restore_state").value)
    if not text:
        return {}
    state = json.loads(text)
    from .conversions import GROUND_COMMANDS

    for name in GROUND_COMMANDS:
        if name in state:
            ok, reason = fsw.logic.apply_command(name, state[name])
            if not ok:
                fsw.get_logger().error(f"restart: restoring {name} = {state[name]!r} refused: {reason}")
    # the restore is not a ground command: no 'last command' in the status
    fsw.logic.last_command[0] = None
    fsw.logic.last_verdict[0] = None
    fsw.command_count = int(state.get("command_count", 0))
    fsw.last_command_step = int(state.get("last_command_step", -1))
    if hasattr(fsw, "commands_lost"):
        fsw.commands_lost = int(state.get("commands_lost", 0))
    fsw.get_logger().info(f"restarted; ground-settable state restored from its last status: {state}")
    return state
