"""``plant`` node: a thin adapter around ``sim.plant.Plant`` (orbit, environment, boom, attitude and wheel).

Publishes /clock (sim time), the truth (Odometry + JointState), environment and torque telemetry and its own
status; subscribes to the fsw's actuator commands; offers the run-control services. Topics, types, frames,
units and QoS: docs/ROS_INTERFACE.md.

Clocks:
- ``lockstep:=true`` (default): the plant publishes the truth of step k and integrates k -> k+1 only once the
  fsw's actuator command stamped k has arrived (joint command and coil dipole). Same config + seed ->
  bit-identical runs. It re-publishes the awaited truth every ``lockstep_retry_s`` (best-effort telemetry may
  drop a sample), and after ``lockstep_timeout_s`` without the command it stops with exit status 3 and a line
  naming the silent node (the sensor whose last output is older than step k, else fsw).
- ``lockstep:=false``: free-running at ``real_time_factor`` x real time; each step uses the latest command.

Run control (std_srvs/Trigger): /magsat/plant/pause, /resume, /step (one control step while paused) and
/run_until: set this node's parameter ``run_until_s`` (sim seconds, standard parameter service), then call
the Trigger; the plant runs and pauses at the first step with t >= run_until_s. ``start_paused:=true`` holds
at t = 0 until resumed (scripted ground sessions use it).

Faults (docs/FAULTS.md): ``faults_file:=FILE`` (a scenario YAML; ``magsat launch --faults FILE`` passes it to
every node: the plant honours the dynamics faults, the sensor nodes the sensor faults); runtime faults: set
this node's parameter ``fault_spec`` to a one-line spec (``NAME key=value ... [at=S] [for=S]``), then call
/magsat/plant/fault (std_srvs/Trigger). Every fault start and end (and every runtime scheduling) is
published on /magsat/events (diagnostic_msgs/DiagnosticArray), stamped with its sim time.
"""
from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, MagneticField
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from ...core.dynamics import E_B, E_RHO, IH, IQ, IW, P_DENS, delivered_dipole_B, external_torque_B
from ...core.errors import MagsatError
from ...core.faults import load_faults, parse_fault_spec
from ...core.frames import dcm_from_quat, dcm_ON, euler312_from_dcm
from ...sim.plant import Plant, run_length
from ..runtime import conversions as cv
from ..runtime.node import MagsatNode, NodeFailure, run_node
from ..runtime.qos import CLOCK, COMMAND, TELEMETRY
from ..runtime.wire import hot_layouts, stamp_parts

__all__ = ["PlantNode", "main", "TOPICS"]

TOPICS = {
    "truth": "/magsat/truth/odom", "joints": "/magsat/truth/joints", "euler": "/magsat/truth/euler_BO",
    "torque": "/magsat/truth/external_torque", "field": "/magsat/environment/magnetic_field",
    "density": "/magsat/environment/density", "wind": "/magsat/environment/relative_wind",
    "status": "/magsat/plant/status", "cmd_joints": "/magsat/cmd/joints", "cmd_coil": "/magsat/cmd/coil_dipole",
    "events": "/magsat/events", "ir": "/magsat/sensors/ir", "gyro": "/magsat/sensors/gyro", "tach": "/magsat/sensors/wheel_tach",
}
PARTNERS = ("ir_scanner", "gyro", "fsw")
# faults the plant alone realizes (so they can start at any step of a running graph)
RUNTIME_FAULTS = ("coil_stuck_on", "coil_stuck_off", "wheel_friction_rise", "wheel_stuck", "boom_jam")


class PlantNode(MagsatNode):
    def __init__(self) -> None:
        super().__init__("plant", {"lockstep": True, "real_time_factor": 1.0, "days": 1.0, "run_until_s": -1.0,
                                   "start_paused": False, "faults_file": "", "fault_spec": "",
                                   "wait_for_recorder": False})
        p = self.params
        self.dt = float(p["control_period_s"])
        self.lockstep = bool(self.param("lockstep"))
        rtf = float(self.param("real_time_factor"))
        if not 0.0 < rtf <= 1.0e6:
            raise NodeFailure(f"real_time_factor: {rtf!r} is out of range (0, 1e6]")
        self.rtf = rtf
        days = float(self.param("days"))
        if not 0.0 <= days <= 400.0:
            raise NodeFailure(f"days: {days!r} is out of range [0, 400] (0 = run until stopped)")
        n_asked = int(round(days * 86400.0 / self.dt)) if days > 0 else -1
        # with drag decay the run ends at the reentry, as the headless simulator's (sim.plant.run_length)
        n_end, self.reentry = run_length(p, n_asked if n_asked >= 0 else int(round(400 * 86400.0 / self.dt)))
        self.n_steps = n_end if (n_asked >= 0 or self.reentry is not None) else -1
        if self.reentry is not None:
            self.get_logger().info(f"{self.reentry.line()}: the run ends at step {self.n_steps}")
        ff = str(self.param("faults_file"))
        self.plant = Plant(p, seed=int(p["seed"]), faults=load_faults(ff) if ff else None)
        self.tel_every = int(p["telemetry_every_n_steps"])
        self.retry_s = float(p["lockstep_retry_s"])
        self.timeout_s = float(p["lockstep_timeout_s"])
        self.graph_wait_s = float(p["graph_wait_s"])
        self.superrot = float(p["atmosphere_superrotation_scale"])
        # publishers
        self.pub_clock = self.create_publisher(Clock, "/clock", CLOCK)
        self.pub_truth = self.create_publisher(Odometry, TOPICS["truth"], TELEMETRY)
        self.pub_joints = self.create_publisher(JointState, TOPICS["joints"], TELEMETRY)
        self.pub_euler = self.create_publisher(Vector3Stamped, TOPICS["euler"], TELEMETRY)
        self.pub_torque = self.create_publisher(WrenchStamped, TOPICS["torque"], TELEMETRY)
        self.pub_field = self.create_publisher(MagneticField, TOPICS["field"], TELEMETRY)
        self.pub_density = self.create_publisher(Float64, TOPICS["density"], TELEMETRY)
        self.pub_wind = self.create_publisher(Vector3Stamped, TOPICS["wind"], TELEMETRY)
        self.pub_status = self.create_publisher(DiagnosticArray, TOPICS["status"], TELEMETRY)
        self.pub_events = self.create_publisher(DiagnosticArray, TOPICS["events"], COMMAND)
        self._schedule_sent = False
        # hot path: truth and telemetry CDR written, actuator CDR read, through the fixed layouts (wire.py)
        self.wire = hot_layouts()
        self._warm_up()
        self.cmd_j: dict[int, tuple[Any, ...]] = {}
        self.cmd_c: dict[int, tuple[Any, ...]] = {}
        self.latest_act = self.plant.last_act.copy()
        self.hot_subscription(JointState, TOPICS["cmd_joints"], self._on_cmd_joints, COMMAND, raw=True)
        # the coil command (published just before the joints one) does not wake the loop (hot_subscription)
        self.hot_subscription(Vector3Stamped, TOPICS["cmd_coil"], self._on_cmd_coil, COMMAND, raw=True, wakes=False)
        # sensor outputs, slow path, subscribed on the first re-send only (_watch_sensors)
        self.last_seen = {"ir_scanner": -1, "gyro": -1}
        self._sensor_watch = False
        # --record: the recorder's matched-publisher counts (_recorder_ready)
        self._rec_sub: Any = None
        self._rec_counts: dict[str, int] | None = None
        self._recorder_seen_s: float | None = None
        self._rec_wait0 = 0.0                     # wall time the recorder wait began (_recorder_ready)
        # run control
        self.budget: int | None = 0 if bool(self.param("start_paused")) else None
        self.create_service(Trigger, "/magsat/plant/pause", self._srv_pause)
        self.create_service(Trigger, "/magsat/plant/resume", self._srv_resume)
        self.create_service(Trigger, "/magsat/plant/step", self._srv_step)
        self.create_service(Trigger, "/magsat/plant/run_until", self._srv_run_until)
        self.create_service(Trigger, "/magsat/plant/fault", self._srv_fault)
        # loop state
        self.k = 0
        self.published_k = -1
        self.t_wait0 = 0.0
        self.t_retry = 0.0
        self.ready = False
        self.n_retry = 0
        self.k_first = 0
        self.t_start = time.monotonic()
        self.wall_run0: float | None = None
        self.next_step_wall = 0.0
        self.done = False
        self.t_done = 0.0                         # wall time the final state went out (once done)
        self.t_final_answer: float | None = None  # wall time the final state's commands arrived (lockstep)
        self.exit_code = 0
        self._status_next = 0.0
        # lockstep: called with k after each step's integration, before step k's truth goes out (the mission's
        # checkpoints, ros/supervisor/mission.py)
        self.on_advance: Any = None

    def _warm_up(self) -> None:
        """Load (or compile) every kernel of a step and of its telemetry before joining the graph, on copies of
        the state: a first call can take seconds after a core source change (numba cache), which would
        otherwise stall the lockstep's first step."""
        from ...core.dynamics import rk4_into

        pl = self.plant
        pl.measure()          # the step's own sensor sample of k (cached: step() reuses it, nothing changes)
        rows = pl._rows()
        rk4_into(pl.x.copy(), rows, pl.last_act.copy(), pl.pv, pl.mats, pl.geom, pl.dt, pl.substeps,
                 pl._ws.copy(), pl._kb.copy())
        row = np.ascontiguousarray(rows[0])
        c_bn = dcm_from_quat(np.ascontiguousarray(pl.x[IQ:IQ + 4]))
        euler312_from_dcm(c_bn @ dcm_ON(row[0:3], row[3:6]).T)
        external_torque_B(pl.x.copy(), row, delivered_dipole_B(np.ascontiguousarray(pl.last_act[1:4]), pl.pv),
                          pl.pv, pl.geom)

    # ---------------------------------------------------------------- subscriptions
    def _seen(self, who: str, msg: Any) -> None:
        self.last_seen[who] = max(self.last_seen[who], cv.step_of(msg.header.stamp, self.dt))

    def _watch_sensors(self) -> None:
        """Subscribe to the sensor outputs, only to name a silent sensor at a lockstep timeout: created at the
        first re-send of an awaited step (an alive sensor answers the re-sent truth), so that no sensor message
        reaches the plant in normal stepping."""
        if self._sensor_watch:
            return
        self._sensor_watch = True
        self.create_subscription(Vector3Stamped, TOPICS["ir"], lambda m: self._seen("ir_scanner", m), TELEMETRY)
        self.create_subscription(Imu, TOPICS["gyro"], lambda m: self._seen("gyro", m), TELEMETRY)

    def _on_cmd_joints(self, data: bytes) -> None:
        got = self.read_step(self.wire["cmd_joints"], data)
        if got is None:
            return
        k, vals = got
        if self.lockstep:
            if k == self.k:
                self.cmd_j[k] = vals
                self._try_advance()
        else:
            self.latest_act[0] = vals[3]
            self.latest_act[4] = vals[2]

    def _on_cmd_coil(self, data: bytes) -> None:
        got = self.read_step(self.wire["cmd_coil"], data)
        if got is None:
            return
        k, vals = got
        if self.lockstep:
            if k == self.k:
                self.cmd_c[k] = vals
                self._try_advance()
        else:
            self.latest_act[1:4] = vals[2:5]

    def partial(self) -> bool:
        return bool(self.cmd_j) != bool(self.cmd_c)

    # ---------------------------------------------------------------- stepping
    def _paused(self) -> bool:
        return self.budget is not None and self.budget <= 0

    def _try_advance(self) -> None:
        k = self.k
        if k in self.cmd_j and k in self.cmd_c:
            if self.done:                  # the final state answered: nothing changes, the run may end (finished)
                if self.t_final_answer is None:
                    self.t_final_answer = time.monotonic()
                return
            act = cv.act_from_values(self.cmd_j.pop(k), self.cmd_c.pop(k))
            self.cmd_j.clear()
            self.cmd_c.clear()
            self._advance(act)
            if self.on_advance is not None and not self.done:
                self.on_advance(self.k)    # every node has answered step k - 1, nothing of step k is out yet
            if not self.done and not self._paused():
                self._publish_step()

    def _advance(self, act: np.ndarray) -> None:
        self.plant.step(act)
        self.k = self.plant.k
        self.latest_act = self.plant.last_act.copy()
        if self.budget is not None:
            self.budget -= 1
            if self.budget <= 0:
                self._publish_status()
        if self.n_steps >= 0 and self.k >= self.n_steps:
            self.done = True
            self._publish_truth()          # the final state, for listeners
            self._publish_status()
            self.t_done = time.monotonic()
            self.t_retry = self.t_done + self.retry_s

    def _publish_events(self) -> None:
        """Fault starts/ends due at this step (and, once, the loaded schedule) on /magsat/events."""
        pl = self.plant
        pl.update_faults()
        events = pl.pop_fault_events()
        if not self._schedule_sent:
            self._schedule_sent = True
            events.insert(0, {"t_s": self.k * self.dt, "step": self.k, "fault": "schedule", "phase": "loaded",
                              "start_s": None, "end_s": None, "params": {},
                              "spec": "; ".join(f.spec() for f in pl.faults.faults)})
        if events:
            self._send_events(events)

    def _send_events(self, events: list[dict[str, Any]]) -> None:
        msg = DiagnosticArray()
        cv.stamp(self.k, self.dt, msg.header.stamp)
        for ev in events:
            st = DiagnosticStatus(name=f"fault/{ev['fault']}", hardware_id="magsat", message=ev["spec"])
            st.level = DiagnosticStatus.WARN if ev["phase"] in ("start", "scheduled") else DiagnosticStatus.OK
            vals = {"fault": ev["fault"], "phase": ev["phase"], "t_s": repr(float(ev["t_s"])),
                    "step": str(ev["step"]),
                    "start": "" if ev["start_s"] is None else repr(float(ev["start_s"])),
                    "end": "" if ev["end_s"] is None else repr(float(ev["end_s"])),
                    "params": json.dumps(ev["params"], sort_keys=True)}
            st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
            msg.status.append(st)
        self.pub_events.publish(msg)
        self.n_pub += 1

    def _publish_truth(self) -> None:
        self._publish_events()
        pl = self.plant
        env_row = pl._rows()[0]
        x = pl.x
        omega_rel = x[IH] / pl.params["wheel_inertia_kg_m2"] + x[IW + 1]
        odom, joints = cv.truth_values(x, env_row[0:3], env_row[3:6], omega_rel, float(pl.last_act[0]), self.k,
                                       self.dt)
        w = self.wire
        self.pub_truth.publish(w["truth"].encode(odom))
        self.pub_joints.publish(w["joints"].encode(joints))
        self.pub_clock.publish(w["clock"].encode(odom[:2]))
        self.n_pub += 3
        self.sim_time_s = self.k * self.dt

    def _publish_step(self) -> None:
        """Truth of step k (lockstep: the sensors' trigger), then the slower telemetry."""
        self._publish_truth()
        self.published_k = self.k
        now = time.monotonic()
        self.t_wait0 = now
        self.t_retry = now + self.retry_s
        if self.k % self.tel_every == 0:
            self._publish_telemetry()

    def _publish_telemetry(self) -> None:
        """Euler angles vs O, external torque, field, density and relative wind of step k, straight to CDR."""
        pl = self.plant
        row = pl._rows()[0]
        x = pl.x
        sec, nsec = stamp_parts(self.k, self.dt)
        c_bn = dcm_from_quat(np.ascontiguousarray(x[IQ:IQ + 4]))
        r, v = row[0:3], row[3:6]
        psi, phi, theta = euler312_from_dcm(c_bn @ dcm_ON(r, v).T)
        w = self.wire
        self.pub_euler.publish(w["euler"].encode((sec, nsec, float(phi), float(theta), float(psi))))
        m_b = delivered_dipole_B(np.ascontiguousarray(pl.last_act[1:4]), pl.pv)
        tq = external_torque_B(x, np.ascontiguousarray(row), m_b, pl.pv, pl.geom)
        self.pub_torque.publish(w["torque"].encode((sec, nsec, float(tq[0]), float(tq[1]), float(tq[2]))))
        b_b = c_bn @ row[E_B:E_B + 3]
        self.pub_field.publish(w["field"].encode((sec, nsec, float(b_b[0]), float(b_b[1]), float(b_b[2]))))
        self.pub_density.publish(w["density"].encode((float(row[E_RHO] * pl.pv[P_DENS]),)))
        v_b = c_bn @ cv.relative_wind_N(row, self.superrot)
        self.pub_wind.publish(w["wind"].encode((sec, nsec, float(v_b[0]), float(v_b[1]), float(v_b[2]))))
        self.n_pub += 5

    def _publish_status(self) -> None:
        now = time.monotonic()
        wall = (now - self.wall_run0) if self.wall_run0 else 0.0
        values = {"mode": "lockstep" if self.lockstep else "free_running", "paused": self._paused(),
                  "step": self.k, "t_s": self.k * self.dt, "done": self.done,
                  "real_time_factor_target": self.rtf if not self.lockstep else 0.0,
                  "real_time_factor": (self.k * self.dt / wall) if wall > 0 else 0.0,
                  "wheel_speed_rpm": float(self.plant.truth()["wheel_speed_rpm"])}
        msg = DiagnosticArray()
        cv.stamp(self.k, self.dt, msg.header.stamp)
        st = DiagnosticStatus(name="plant", hardware_id="magsat", level=DiagnosticStatus.OK,
                              message="paused" if self._paused() else "running")
        st.values = [KeyValue(key=k, value=(("true" if v else "false") if isinstance(v, bool) else
                                            v if isinstance(v, str) else repr(v))) for k, v in values.items()]
        msg.status = [st]
        self.pub_status.publish(msg)
        self.n_pub += 1

    # ---------------------------------------------------------------- services
    def _srv_pause(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self.budget = 0
        res.success, res.message = True, f"paused at t = {self.k * self.dt:.3f} s (step {self.k})"
        self._publish_status()
        return res

    def _resume_with(self, budget: int | None) -> None:
        self.budget = budget
        if self.ready and not self.done and not self._paused():
            if self.lockstep and self.published_k != self.k:
                self._publish_step()
            self.next_step_wall = time.monotonic()
        self._publish_status()

    def _srv_resume(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._resume_with(None)
        res.success, res.message = True, f"running from t = {self.k * self.dt:.3f} s"
        return res

    def _srv_step(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        if not self._paused():
            res.success, res.message = False, "step: the plant is running; pause it first"
            return res
        self._resume_with(1)
        res.success, res.message = True, f"stepping t = {self.k * self.dt:.3f} s -> {(self.k + 1) * self.dt:.3f} s"
        return res

    def _srv_run_until(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        t_until = float(self.param("run_until_s"))
        t_now = self.k * self.dt
        if not math.isfinite(t_until) or t_until <= t_now:
            res.success = False
            res.message = (f"run_until: parameter run_until_s = {t_until!r} s must be a finite time after "
                           f"the current t = {t_now:.3f} s")
            return res
        self._resume_with(int(math.ceil((t_until - t_now) / self.dt - 1e-9)))
        res.success, res.message = True, f"running until t = {t_until:.3f} s"
        return res

    def _srv_fault(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        """Schedule the fault in parameter ``fault_spec`` (default start: the next step not yet sensed)."""
        spec = str(self.param("fault_spec")).strip()
        k0 = self.k + 1 if self.published_k == self.k else self.k
        try:
            f = parse_fault_spec(spec, now_s=k0 * self.dt)
        except MagsatError as exc:
            res.success, res.message = False, str(exc)
            return res
        if f.name not in RUNTIME_FAULTS:
            res.success = False
            res.message = (f"fault: {f.name} cannot be injected at run time (the sensor nodes and the uplink take "
                           f"it from --faults FILE); at run time: {', '.join(RUNTIME_FAULTS)}")
            return res
        if f.at_s < k0 * self.dt:
            res.success = False
            res.message = f"fault: at = {f.at_s!r} s is in the past; valid: at >= {k0 * self.dt!r} s (next step)"
            return res
        try:
            self.plant.add_fault(f)
        except MagsatError as exc:
            res.success, res.message = False, str(exc)
            return res
        end = None if f.for_s is None else f.at_s + f.for_s
        self._send_events([{"t_s": self.k * self.dt, "step": self.k, "fault": f.name, "phase": "scheduled",
                            "start_s": f.at_s, "end_s": end, "params": dict(f.params), "spec": f.spec()}])
        res.success, res.message = True, f"fault scheduled: {f.spec()}"
        return res

    # ---------------------------------------------------------------- loop
    def stat_fields(self) -> dict[str, Any]:
        wall = (time.monotonic() - self.wall_run0) if self.wall_run0 else 0.0
        return {"step": self.k, "paused": self._paused(), "done": self.done, "run_wall_s": wall,
                "lockstep_retries": self.n_retry}

    def finished(self) -> bool:
        """The run is over and its last traffic is out: in lockstep the sensors and the fsw have answered the
        final state (its commands are here, or ``lockstep_timeout_s`` passed), and, when recording, every
        process stays up ``end_linger_s`` longer, so that the recorder takes the last messages while their
        writers still exist (a sample whose writer process has exited before the recorder took it is gone)."""
        if not self.done:
            return False
        now = time.monotonic()
        if self.lockstep and self.t_final_answer is None:
            if now - self.t_done < self.timeout_s:
                return False
            self.t_final_answer = now          # not answered in time: end anyway
        linger = float(self.params["end_linger_s"]) if bool(self.param("wait_for_recorder")) else 0.0
        return now - (self.t_final_answer or self.t_done) >= linger

    def _missing_partners(self) -> list[str]:
        names = {n for n, _ in self.get_node_names_and_namespaces()}
        return [n for n in PARTNERS if n not in names]

    def _recorder_ready(self, now: float) -> bool:
        """With ``wait_for_recorder`` (the launcher's --record), the bag must hold the run from step 0. Ready when
        every match with the recorder is seen from both sides (``_recorder_unmatched``), then ``recorder_settle_s``
        more. Bounded: ``recorder_match_timeout_s`` after the rest of the graph is complete, the run stops with a
        line naming the unmatched topics (it never starts without them: that would lose its first steps)."""
        if not bool(self.param("wait_for_recorder")):
            return True
        if self._rec_sub is None:
            from diagnostic_msgs.msg import DiagnosticArray

            from ..runtime.interface import STATUS_TOPIC
            from .recorder import STATUS_QOS

            def on_status(msg: Any) -> None:
                if msg.status:
                    self._rec_counts = {kv.key: int(kv.value) for kv in msg.status[0].values if kv.value.isdigit()}

            self._rec_sub = self.create_subscription(DiagnosticArray, STATUS_TOPIC, on_status, STATUS_QOS)
            self._rec_wait0 = now
        missing = self._recorder_unmatched()
        if missing:
            self._recorder_seen_s = None
            limit = float(self.params["recorder_match_timeout_s"])
            if now - self._rec_wait0 > limit:
                raise NodeFailure(f"recorder: not matched within recorder_match_timeout_s = {limit:g} s on "
                                  f"{', '.join(missing)}; the run does not start without the recorder (its bag "
                                  f"would lack the first steps)", failed_node="recorder")
            return False
        if self._recorder_seen_s is None:
            self._recorder_seen_s = now
        return now - self._recorder_seen_s >= float(self.params["recorder_settle_s"])

    def _recorder_unmatched(self) -> list[str]:
        """The topics whose match with the recorder is not yet seen from both sides: (1) the recorder's latched
        /magsat/recorder/status says its subscription on every topic of the interface table that has publishers
        has matched all of them (the reader's side of each match), (2) every publisher of this plant has matched
        every subscription the graph shows on its topic (the writer's side; the sensors and the fsw check theirs
        before their first message, ``MagsatNode.await_readers``)."""
        from ..runtime.interface import NOT_RECORDED, STATUS_TOPIC, TOPIC_TABLE

        if self._rec_counts is None:
            return [f"{STATUS_TOPIC} (no counts received)"]
        up = {n for n, _ in self.get_node_names_and_namespaces()}
        missing = []
        for row in TOPIC_TABLE:
            t = row["topic"]
            if row.get("kind") != "topic" or t in NOT_RECORDED:
                continue
            if not any(i.node_name == "recorder" for i in self.get_subscriptions_info_by_topic(t)):
                missing.append(t)
                continue
            # publishers the plant has discovered, and at least the table's publisher once its node is up
            # (a node seen before its endpoints must not make its topic look publisher-less)
            n_pub = max(self.count_publishers(t), int(row["publisher"].split()[0] in up))
            if n_pub and self._rec_counts.get(t, 0) < n_pub:
                missing.append(t)
        return missing + [pub.topic_name for pub in self.publishers
                          if (pub.topic_name.startswith("/magsat/") or pub.topic_name == "/clock")
                          and pub.topic_name not in missing
                          and pub.get_subscription_count() < self.readers_to_match(pub)]

    def _check_ready(self, now: float) -> None:
        complete = (self.count_subscribers(TOPICS["truth"]) >= 2 and self.count_publishers(TOPICS["cmd_joints"]) >= 1
                    and self.count_publishers(TOPICS["cmd_coil"]) >= 1 and not self._missing_partners())
        if complete and self._recorder_ready(now):
            self.ready = True
            self.cpu_at_first = time.process_time()
            self.k_first = self.k
            self.wall_run0 = now
            self.next_step_wall = now
            self.get_logger().info(f"graph ready ({'lockstep' if self.lockstep else f'{self.rtf:g} x real time'})")
            if not self._paused():
                self._publish_step()
            self._publish_status()
        elif not complete and now - self.t_start > self.graph_wait_s:
            missing = self._missing_partners() or list(PARTNERS)
            raise NodeFailure(f"graph not complete after graph_wait_s = {self.graph_wait_s:g} s: "
                              f"missing node(s) {', '.join(missing)}", failed_node=missing[-1])

    def tick(self, now: float) -> float:
        self.report_stats(now)
        if now >= self._status_next:
            self._status_next = now + 1.0
            self._publish_status()
        if not self.ready:
            self._check_ready(now)
            return 0.05
        if self.done:
            if self.lockstep and self.t_final_answer is None and now >= self.t_retry:
                self._resend_truth(now)        # the final state, until it is answered (finished())
            return 0.01
        if self._paused():
            return 0.02
        if self.lockstep:
            if self.published_k == self.k:
                # the first step also waits out the partners' start-up (numba loading, tables)
                limit = self.timeout_s if self.k > self.k_first else max(self.timeout_s, self.graph_wait_s)
                if now - self.t_wait0 > limit:
                    self._timeout()
                if now >= self.t_retry:
                    self._watch_sensors()
                    self._resend_truth(now)    # the awaited step (best-effort telemetry)
            return 0.02
        # free running
        period = self.dt / self.rtf
        if now >= self.next_step_wall:
            if now - self.next_step_wall > 1.0:
                self.next_step_wall = now       # fell behind: do not try to catch up a backlog
            self.next_step_wall += period
            self._advance(self.latest_act)
            if not self.done and not self._paused():
                self._publish_step()
        return max(0.0, min(0.02, self.next_step_wall - time.monotonic()))

    def _resend_truth(self, now: float) -> None:
        self.t_retry = now + self.retry_s
        self._publish_truth()
        self.n_retry += 1

    def _timeout(self) -> None:
        k = self.k
        missing = self._missing_partners()
        silent = [n for n in ("ir_scanner", "gyro") if self.last_seen[n] < k]
        who = missing or silent or ["fsw"]
        raise NodeFailure(f"lockstep timeout: no actuator command for step {k} (t = {k * self.dt:.3f} s) within "
                          f"lockstep_timeout_s = {self.timeout_s:g} s; silent node(s): {', '.join(who)}",
                          failed_node=", ".join(who))


def main(args: list[str] | None = None) -> int:
    return run_node(PlantNode, "magsat plant node (orbit, environment, boom, attitude and wheel dynamics)", args)


if __name__ == "__main__":
    raise SystemExit(main())
