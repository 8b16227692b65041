"""``fsw`` node: the flight logic, a thin adapter around ``core.flight_logic.FlightLogic`` (batch 1).

Inputs: /magsat/sensors/ir, /magsat/sensors/wheel_tach, /magsat/sensors/gyro (the three samples of step k,
matched by header stamp) and the ground-command topics /magsat/ground/* (reliable). The on-board ephemeris
(argument of latitude, orbit rate, model field in O) comes from this node's own copy of the environment
tables (``sim.plant.EnvironmentChunks`` + ``ephemeris_from_row``), as Magsat's logic used a field model and
not a magnetometer: the fsw listens to nothing but sensors and ground.

Outputs: /magsat/cmd/joints (wheel motor torque, boom length) and /magsat/cmd/coil_dipole, stamped k, and
/magsat/fsw/status (diagnostic_msgs/DiagnosticArray: ``FlightLogic.status()`` flattened, plus
``command_count``, ``last_command_step`` and ``last_command_t_s``), every ``fsw_status_every_n_steps`` steps,
every wall second, and at once after each ground command (the console's acknowledgement).

A ground command is applied between control steps, before the step the fsw computes next
(``last_command_step``); a refused command changes nothing (FlightLogic guarantees it).
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import Imu, JointState

from ...core.flight_logic import FlightLogic
from ...sim.plant import CHUNK_STEPS, EnvironmentChunks, ephemeris_from_row
from ..runtime import conversions as cv
from ..runtime.node import MagsatNode, run_node
from ..runtime.qos import COMMAND, TELEMETRY
from ..runtime.wire import hot_layouts, stamp_parts

__all__ = ["FswNode", "main", "STATUS_TOPIC"]

STATUS_TOPIC = "/magsat/fsw/status"


class FswNode(MagsatNode):
    def __init__(self) -> None:
        super().__init__("fsw", {"faults_file": ""})
        p = self.params
        self.dt = float(p["control_period_s"])
        self.substeps = int(p["dynamics_substeps"])
        self.logic = FlightLogic(p, batch=1)
        self.env = EnvironmentChunks(p)
        self.status_every = int(p["fsw_status_every_n_steps"])
        self.eph = np.zeros(5)
        self.last_k = -1
        self.command_count = 0
        self.last_command_step = -1
        self._in: dict[str, dict[int, Any]] = {"ir": {}, "tach": {}, "gyro": {}}
        # uplink faults of the scenario file (docs/FAULTS.md): a command received while a command_loss window
        # is active never reaches the flight logic; one received in a command_delay window waits in _delayed
        # as (step it arrives, name, message) and is applied before the first step at or after receipt + delay
        self._uplink = None
        ff = str(self.param("faults_file"))
        if ff:
            from ...core.faults import load_faults

            sched = load_faults(ff)
            if any(f.name in ("command_loss", "command_delay") for f in sched.faults):
                self._uplink = sched
        self._delayed: list[tuple[int, str, Any]] = []
        self.commands_lost = 0
        from ..runtime.restart import NodeRestart, restore_fsw_state

        self.restart = NodeRestart(self, ff, self.dt)     # node_restart fault; resume after launch --restart
        restore_fsw_state(self)                           # a restarted fsw: its last ground-settable state
        # warm-up before joining the lockstep: environment chunk 0 and the logic kernel (a throwaway instance)
        FlightLogic(p, batch=1).step(0.0, np.zeros((1, 4)), self.ephemeris(0)[None, :].copy())
        self.pub_j = self.create_publisher(JointState, "/magsat/cmd/joints", COMMAND)
        self.pub_c = self.create_publisher(Vector3Stamped, "/magsat/cmd/coil_dipole", COMMAND)
        self.pub_status = self.create_publisher(DiagnosticArray, STATUS_TOPIC, TELEMETRY)
        # hot path: sensor CDR read and actuator CDR written through the fixed layouts (wire.py)
        self.wire = hot_layouts()
        self.b_j = self.b_c = b""
        # ir (published just before tach) does not wake the loop (common.MagsatNode.hot_subscription)
        self.hot_subscription(Vector3Stamped, "/magsat/sensors/ir", lambda m: self._on("ir", m), TELEMETRY, raw=True,
                              wakes=False)
        self.hot_subscription(JointState, "/magsat/sensors/wheel_tach", lambda m: self._on("tach", m), TELEMETRY,
                              raw=True)
        self.hot_subscription(Imu, "/magsat/sensors/gyro", lambda m: self._on("gyro", m), TELEMETRY, raw=True)
        for name, (topic, mtype, *_rest) in cv.GROUND_COMMANDS.items():
            self.create_subscription(mtype, topic, lambda m, n=name: self._on_ground(n, m), COMMAND)
        self._status_next = 0.0
        self.restart.wait_for_readers()

    # ---------------------------------------------------------------- control steps
    def _on(self, which: str, data: bytes) -> None:
        got = self.read_step(self.wire[which], data)
        if got is None:
            return
        k, vals = got
        self._in[which] = {k: vals}
        if all(k in d for d in self._in.values()):
            self._control(k)

    def partial(self) -> bool:
        steps = [next(iter(d), -1) for d in self._in.values()]
        return max(steps) > self.last_k and min(steps) != max(steps)

    def ephemeris(self, k: int) -> np.ndarray:
        """On-board ephemeris of step k from this node's environment tables (the plant's very rows)."""
        c, j = divmod(k, CHUNK_STEPS)
        if c > 0:
            self.env.drop_before(c)
        row = self.env.chunk(c)[2 * self.substeps * j]
        ephemeris_from_row(row, self.eph)
        return self.eph

    def _control(self, k: int) -> None:
        if k == self.last_k:                     # a re-sent step: answer from the cache, never step twice
            self._send()
            return
        if k < self.last_k:
            return
        if self.restart.active:                  # node_restart fault / first step after a restart
            self.restart.before_step(k)
        if self._delayed:
            self._deliver_delayed(k)
        meas = cv.meas_from_values(self._in["ir"][k], self._in["tach"][k], self._in["gyro"][k])
        act = self.logic.step(k * self.dt, meas[None, :], self.ephemeris(k)[None, :])[0]
        # the numbers cv.fill_actuators writes, encoded straight to CDR
        sec, nsec = stamp_parts(k, self.dt)
        self.b_j = self.wire["cmd_joints"].encode((sec, nsec, float(act[4]), float(act[0])))
        self.b_c = self.wire["cmd_coil"].encode((sec, nsec, float(act[1]), float(act[2]), float(act[3])))
        self.last_k = k
        self.sim_time_s = k * self.dt
        self.await_readers_once()
        self._send()
        if k % self.status_every == 0:
            self.publish_status()

    def _send(self) -> None:
        self.pub_c.publish(self.b_c)
        self.pub_j.publish(self.b_j)
        self.n_pub += 2

    # ---------------------------------------------------------------- ground commands and status
    def _on_ground(self, name: str, msg: Any) -> None:
        self.n_sub += 1
        if self._uplink is not None:
            k_due = self.last_k + 1                       # the step this command would act on
            act = self._uplink.active(k_due, self.dt)
            if any(f.name == "command_loss" for f in act):
                self.commands_lost += 1
                self.get_logger().warning(f"ground command {name} lost in the uplink (fault command_loss)")
                return                                    # never reached the spacecraft: no acknowledgement
            delay = sum(f.params["delay_s"] for f in act if f.name == "command_delay")
            if delay > 0.0:
                k_arr = max(k_due, int(math.ceil((k_due * self.dt + delay) / self.dt - 1e-9)))
                self._delayed.append((k_arr, name, msg))
                self.get_logger().warning(f"ground command {name} delayed in the uplink by {delay:g} s "
                                          f"(fault command_delay): arrives at step {k_arr}")
                return
        self._apply_ground(name, msg, self.last_k + 1)

    def _deliver_delayed(self, k: int) -> None:
        """Apply the delayed commands that arrive at or before step k (in order of arrival), then report."""
        due = [d for d in self._delayed if d[0] <= k]
        if not due:
            return
        self._delayed = [d for d in self._delayed if d[0] > k]
        for _k_arr, name, msg in sorted(due, key=lambda d: d[0]):
            self._apply_ground(name, msg, k)

    def _apply_ground(self, name: str, msg: Any, k_apply: int) -> None:
        try:
            value = cv.ground_from_msg(name, msg)
        except (TypeError, ValueError, OverflowError) as exc:
            value = getattr(msg, "data", None)
            self.logic.last_command[0] = (name, value)
            self.logic.last_verdict[0] = (False, f"{name}: cannot read {value!r} ({exc})")
            accepted, reason = self.logic.last_verdict[0]
        else:
            accepted, reason = self.logic.apply_command(name, value)
        self.command_count += 1
        self.last_command_step = k_apply
        self.get_logger().info(f"ground command {name} = {value!r}: {'accepted' if accepted else 'REJECTED'} "
                               f"({reason})")
        self.publish_status()
        self.report_stats(time.monotonic(), force=True)   # the supervisor keeps the last ground state (--restart)

    def publish_status(self) -> None:
        k = max(self.last_k, 0)
        extra = {"command_count": self.command_count, "commands_lost": self.commands_lost,
                 "commands_delayed_pending": len(self._delayed), "last_command_step": self.last_command_step,
                 "last_command_t_s": self.last_command_step * self.dt if self.last_command_step >= 0 else -1.0,
                 "step": self.last_k, "t_s": self.last_k * self.dt}
        msg = cv.status_to_diagnostics("fsw", self.logic.status(0), extra, k, self.dt)
        self.pub_status.publish(msg)
        self.n_pub += 1

    def stat_fields(self) -> dict[str, Any]:
        from ..runtime.restart import fsw_ground_state

        return {"step": self.last_k, "commands": self.command_count, "ground_state": fsw_ground_state(self)}

    def tick(self, now: float) -> float:
        self.report_stats(now)
        if now >= self._status_next:
            self._status_next = now + 1.0
            self.publish_status()
        return 0.02


def main(args: list[str] | None = None) -> int:
    return run_node(FswNode, "magsat flight-software node (pitch loop, momentum dump, roll-yaw coils)", args)


if __name__ == "__main__":
    raise SystemExit(main())
