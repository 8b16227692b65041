"""The restart policy of ``magsat launch --restart`` (the node side is ``ros/runtime/restart.py``).

Which nodes come back (``RESTARTABLE``: ir_scanner, gyro, fsw; never the plant or the recorder), how often
(``restart_max_per_node`` each), with which parameters (the node's own plus ``restarted:=true``,
``restart_index``, ``restart_readers`` = ``recorder`` when recording, and for the fsw ``restore_state``: its
last ground-settable state), and the record of each restart (node, exit, step it died at / resumed at, wall
times, downtime). Documentation: docs/ROBUSTNESS.md.
"""
from __future__ import annotations

import json
from typing import Any, Mapping, Sequence

__all__ = ["RESTARTABLE", "RestartPolicy"]

RESTARTABLE = ("ir_scanner", "gyro", "fsw")     # --restart: the nodes the supervisor brings back


class RestartPolicy:
    """Restart bookkeeping of one run. Not thread-safe: the supervisor holds its lock around the calls that
    its reader threads and its watch loop share (``on_record``, ``record_death``, ``describe``)."""

    def __init__(self, params: Mapping[str, Any], *, enabled: bool, record: bool) -> None:
        self.enabled = enabled
        self.record = record
        self.max_per_node = int(params["restart_max_per_node"])
        self.restarts: list[dict[str, Any]] = []
        self.dying: dict[str, int] = {}             # node -> step its node_restart fault killed it at
        self.pub_before: dict[str, int] = {}        # messages published by the earlier lives of restarted nodes
        self.ground_state: dict[str, Any] = {}      # the fsw's last ground-settable state

    def count(self, node: str) -> int:
        return sum(r["node"] == node for r in self.restarts)

    def may_restart(self, dead: Sequence[str]) -> bool:
        """True if every dead node may be brought back (restart on, restartable, budget left)."""
        return self.enabled and all(n in RESTARTABLE and self.count(n) < self.max_per_node for n in dead)

    def on_record(self, rec: Mapping[str, Any], wall_s: float) -> bool:
        """Take a node's restart record (dying/resumed step) or its ground state; True if the record was only
        about a restart (not a statistics record to keep)."""
        name = str(rec.get("node"))
        if "dying_at_step" in rec:
            # normally read before the death is seen; a late record fills the restart it belongs to
            late = [r for r in self.restarts if r["node"] == name and r["resumed_at_step"] is None]
            if late and late[-1]["dying_at_step"] is None:
                late[-1]["dying_at_step"] = int(rec["dying_at_step"])
            else:
                self.dying[name] = int(rec["dying_at_step"])
            return True
        if "resumed_at_step" in rec:
            for r in reversed(self.restarts):
                if r["node"] == name and r.get("resumed_at_step") is None:
                    r["resumed_at_step"] = int(rec["resumed_at_step"])
                    r["resumed_wall_s"] = round(wall_s, 3)
                    r["downtime_s"] = round(r["resumed_wall_s"] - r["died_wall_s"], 3)
                    break
            return True
        if isinstance(rec.get("ground_state"), dict):
            self.ground_state.update(rec["ground_state"])
        return False

    def record_death(self, name: str, exit_text: str, wall_s: float, plant_step: int, pub: int) -> dict[str, Any]:
        """A restart begins: its record (the node's messages so far are kept for the run's total)."""
        self.pub_before[name] = self.pub_before.get(name, 0) + pub
        rec = {"node": name, "exit": exit_text, "restart_index": self.count(name) + 1, "died_wall_s": wall_s,
               "plant_step": plant_step, "dying_at_step": self.dying.pop(name, None), "resumed_at_step": None,
               "resumed_wall_s": None, "downtime_s": None}
        self.restarts.append(rec)
        return rec

    def respawn_params(self, name: str, params: Mapping[str, Any], index: int) -> dict[str, Any]:
        """The ROS parameters of a respawned node."""
        p = dict(params, restarted=True, restart_index=index)
        if self.record:
            p["restart_readers"] = "recorder"
        if name == "fsw" and self.ground_state:
            # a YAML single-quoted string: every -p value is parsed as YAML
            p["restore_state"] = "'" + json.dumps(dict(self.ground_state), sort_keys=True).replace("'", "''") + "'"
        return p

    def describe(self) -> list[str]:
        """One phrase per restart for the run's closing line."""
        return [f"{r['node']} at step {r['resumed_at_step'] if r['resumed_at_step'] is not None else '?'}"
                f" ({r['exit']}; back after {r['downtime_s'] if r['downtime_s'] is not None else '?'} s)"
                for r in self.restarts]
