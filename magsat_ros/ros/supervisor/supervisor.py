"""The graph supervisor behind ``magsat launch``: every node its own OS process, on its own ROS domain.

``launch(LaunchOptions) -> LaunchResult`` runs a ``Supervisor`` (spawn, watch, restart policy, progress,
summary; the restart policy is ``restart.RestartPolicy``):
- environment of every child: ``ROS_DOMAIN_ID`` (given, else $ROS_DOMAIN_ID, else a valid id
  derived from the pid: ``ros/runtime/domains.py``) and
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (two graphs on one machine never see each other);
- children: ``python -m magsat_ros.ros.nodes.<node> --ros-args --params-file CONFIG -p use_sim_time:=true ...``,
  the recorder first (``--record BAG``, via ``nodes.recorder.start_recorder``), then ir_scanner, gyro, fsw,
  then the plant (which waits until the others are discovered), then the ground console on ``--script``
  (the plant then starts paused and the script drives it with run-until, so scripted runs stay deterministic);
- a lockstep graph's processes (the recorder included) run under SCHED_BATCH where the OS has it
  (``lockstep_sched_batch``, ``spawn_policy``): throughput, not wake-up latency, is what a lockstep run needs;
- progress through ``core.progress.Progress`` (a live line on a terminal, a plain line every few seconds
  otherwise): sim time, real-time factor, steps, messages, from the nodes' statistics records on /magsat/stats,
  which a small rclpy node of this process subscribes to (``stats.py``); ``LaunchOptions.on_record`` gets each
  record as it comes (``magsat soak`` tags its memory samples with the plant's simulated time that way); the
  children's output and the restart lines are printed above the live line;
- the end: the plant finishing its ``days`` ends the run; Ctrl-C / SIGTERM stop it early. Every child then
  gets SIGINT, then SIGKILL after ``stop_timeout_s``; the recorder is stopped last so its bag is finalized;
- a node that dies (or a plant that stops on a lockstep timeout) ends the run with a non-zero status and a
  line naming it;
- ``restart=True`` (``magsat launch --restart``): a dead ir_scanner, gyro or fsw is started again with the
  same parameters plus ``restarted:=true``, ``restart_index``, ``restart_readers`` (``recorder`` with
  ``--record``: the restarted node waits until the recorder has matched its publishers) and, for the fsw,
  ``restore_state`` (its last ground-settable state, from its statistics records: the values of its last
  /magsat/fsw/status); the plant's lockstep timeout is raised to ``restart_lockstep_timeout_s`` so it waits
  for the respawn while it keeps re-sending the awaited truth. At most ``restart_max_per_node`` restarts per
  node, then the run stops as without ``--restart``. The plant and the recorder are not restarted (a dead
  plant or recorder ends the run: the plant owns the state and the clock; the recorder's bag is finalized
  or, after SIGKILL, repairable with ``magsat bag repair``). ``LaunchResult.restarts`` lists each restart
  (node, exit, step it died at / resumed at, wall times); ros/runtime/restart.py is the node side.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, TextIO

from ...core.errors import MagsatError
from ...core.params import default_config_path, load_params
from ...core.progress import Progress
from ..runtime.domains import VALID_TEXT, default_domain, is_valid_domain
from .restart import RESTARTABLE, RestartPolicy
from .stats import StatsListener

__all__ = ["LaunchOptions", "LaunchResult", "launch", "Supervisor", "RESTARTABLE", "NODE_ORDER", "node_command",
           "graph_env", "default_domain"]

NODE_ORDER = ("ir_scanner", "gyro", "fsw", "plant")




@dataclass
class LaunchOptions:
    days: float = 1.0
    lockstep: bool = True
    rate: float = 1.0                       # real-time factor when not lockstep
    record: str | None = None
    config: str | None = None
    domain: int | None = None
    script: str | None = None
    faults: str | None = None               # fault scenario YAML (docs/FAULTS.md): -p faults_file:= every node
    restart: bool = False                   # respawn a dead ir_scanner, gyro or fsw instead of ending the run
    ros_params: dict[str, Any] = field(default_factory=dict)   # extra -p key:=value for every node
    progress: bool = True
    stop_timeout_s: float = 10.0
    stream: TextIO | None = None
    sched_batch: bool | None = None         # lockstep under SCHED_BATCH; None = the config's lockstep_sched_batch
    composed: bool = False                  # every node (and the recorder) in one process (composed.py)
    profile: str | None = None              # composed: cProfile the process's loop into this file (bench ros --profile)
    mission: bool = False                   # composed: the mission to reentry (config/mission.yaml, checkpoints)
    resume: str | None = None               # composed mission: go on from this bag's checkpoint
    foxglove: int | None = None             # --foxglove [PORT]: the Foxglove bridge on this port (0: foxglove_port)
    foxglove_host: str | None = None        # None: foxglove_host
    foxglove_commands: bool = False         # accept ground commands published by a Foxglove client
    on_record: Callable[[dict[str, Any]], None] | None = None   # each node's statistics record as it comes


@dataclass
class LaunchResult:
    code: int
    message: str
    steps: int = 0
    sim_time_s: float = 0.0
    wall_s: float = 0.0
    run_wall_s: float = 0.0                 # wall time from the first step to the last
    messages: int = 0
    failed_node: str | None = None
    recorder: dict[str, Any] | None = None
    stats: dict[str, dict[str, Any]] = field(default_factory=dict)
    # --restart: one dict per restart: node, exit, died_wall_s, plant_step (plant's last reported step when the
    # death was seen), dying_at_step (a node_restart fault's step), resumed_at_step, resumed_wall_s, downtime_s
    restarts: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items()}


def graph_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _ros_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def node_command(node: str, config: str, params: dict[str, Any]) -> list[str]:
    cmd = [sys.executable, "-m", f"magsat_ros.ros.nodes.{node}", "--ros-args", "--params-file", config,
           "-p", "use_sim_time:=true"]
    for k, v in params.items():
        cmd += ["-p", f"{k}:={_ros_value(v)}"]
    return cmd


@contextlib.contextmanager
def spawn_policy(batch: bool) -> Iterator[None]:
    """Processes started inside run under SCHED_BATCH (``lockstep_sched_batch``) where the OS has it.

    SCHED_BATCH keeps the normal fair share but never preempts a running task on wake-up: in a lockstep cycle
    each publish wakes 2-5 readers, and with wake-up preemption on 2 cores the publisher is switched out after
    each one (perf: ~20 us per reader per publish, mostly the context switch); under SCHED_BATCH it finishes its
    burst and the readers run when it waits. Linux keeps the policy per thread and a child inherits it through
    fork and exec, so the calling thread switches for the duration (no privilege needed between the normal
    policies) and is restored after: no ``preexec_fn``, which is unsafe next to the launcher's reader threads.
    """
    if not batch or not hasattr(os, "SCHED_BATCH"):
        yield
        return
    old_policy, old_param = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
    except OSError:              # a sandbox that forbids it: the default policy, slower but correct
        yield
        return
    try:
        yield
    finally:
        os.sched_setscheduler(0, old_policy, old_param)


class _Echo:
    """The launcher's stream for lines that stay (the children's output, restarts): above the live progress
    line while there is one (``bar``), else straight to ``out``."""

    def __init__(self, out: TextIO) -> None:
        self.out = out
        self.bar: Progress | None = None

    def write(self, s: str) -> None:
        bar = self.bar
        if bar is not None and bar.live:
            bar.note(s.rstrip("\n"))
        else:
            self.out.write(s)
            self.out.flush()


class _Child:
    def __init__(self, name: str, cmd: list[str], env: dict[str, str], echo: Any, batch: bool = False) -> None:
        self.name = name
        with spawn_policy(batch):
            self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                         bufsize=1)
        self.stderr_tail: list[str] = []
        self._threads = [threading.Thread(target=self._read_out, args=(echo,), daemon=True),
                         threading.Thread(target=self._read_err, args=(echo,), daemon=True)]
        for t in self._threads:
            t.start()

    def _read_out(self, echo: TextIO) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            if line.strip():
                echo.write(f"[{self.name}] {line}")

    def _read_err(self, echo: TextIO) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            if "RTPS_TRANSPORT_SHM" in line:      # Fast DDS noise about stale shared-memory ports
                continue
            self.stderr_tail = (self.stderr_tail + [line.rstrip()])[-20:]
            if self.name == "ground" or "[ERROR]" in line or "[WARN]" in line or self.name == "plant":
                echo.write(f"[{self.name}] {line}")

    def join(self, timeout: float = 2.0) -> None:
        for t in self._threads:
            t.join(timeout)


def foxglove_address(opt: LaunchOptions, params: Any) -> tuple[str, int] | None:
    """(host, port) of ``--foxglove``, checked: the range, the host's choices, and that the port is free."""
    import socket

    from ...core.params import validate_value

    if opt.foxglove is None:
        if opt.foxglove_commands or opt.foxglove_host:
            raise MagsatError("--foxglove-commands and --foxglove-host need --foxglove [PORT]")
        return None
    port = int(opt.foxglove) or int(params["foxglove_port"])
    if not 1 <= port <= 65535:
        raise MagsatError(f"--foxglove: port {port} is out of range [1, 65535]")
    host = str(params["foxglove_host"]) if opt.foxglove_host is None else str(opt.foxglove_host)
    try:
        validate_value("foxglove_host", host)
    except MagsatError as exc:
        raise MagsatError(f"--foxglove-host: {str(exc).split(': ', 1)[-1]}") from None
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise MagsatError(f"--foxglove: port {port} on {host} is in use ({exc.strerror})") from None
    return host, port


def _describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


def launch(opt: LaunchOptions) -> LaunchResult:
    """Run the graph (see module docstring); returns when it has stopped; never leaves a child running."""
    if opt.composed:            # composed.launch runs both kinds
        raise ValueError("LaunchOptions.composed: use magsat_ros.ros.supervisor.composed.launch")
    return Supervisor(opt).run()


class Supervisor:
    """One run of the graph: spawn the processes, watch them, apply the restart policy, show progress, and
    sum up. ``Supervisor(opt)`` checks the options (a bad config, fault scenario, span, rate, script or domain
    raises ``MagsatError`` before any process starts); ``run()`` returns the ``LaunchResult``."""

    def __init__(self, opt: LaunchOptions) -> None:
        self.opt = opt
        self.out = opt.stream or sys.stderr
        self.echo = _Echo(self.out)
        self.config = str(Path(opt.config).resolve()) if opt.config else str(default_config_path())
        self.params = load_params(self.config)        # a bad config fails here, in one line, before any process
        if opt.faults:
            from ...core.faults import load_faults

            load_faults(opt.faults)                  # a bad fault scenario too
        if not 0.0 < float(opt.days) <= 400.0:
            raise MagsatError(f"--days: {opt.days!r} is out of range (0, 400]")
        if not opt.lockstep and not 0.0 < float(opt.rate) <= 1.0e6:
            raise MagsatError(f"--rate: {opt.rate!r} is out of range (0, 1e6] (real-time factor)")
        if opt.script and not Path(opt.script).is_file():
            raise MagsatError(f"--script: {opt.script} is not a file")
        self.foxglove = foxglove_address(opt, self.params)      # a busy port fails here, before any process
        self.domain = default_domain() if opt.domain is None else int(opt.domain)
        if not is_valid_domain(self.domain):
            raise MagsatError(f"--domain: {self.domain} is not a valid ROS domain id ({VALID_TEXT})")
        self.env = graph_env(self.domain)
        self.batch = bool(opt.lockstep) and (bool(self.params["lockstep_sched_batch"]) if opt.sched_batch is None
                                             else bool(opt.sched_batch))
        dt = float(self.params["control_period_s"])
        self.n_steps = int(round(float(opt.days) * 86400.0 / dt))
        self.policy = RestartPolicy(self.params, enabled=bool(opt.restart), record=bool(opt.record))
        self.stats: dict[str, dict[str, Any]] = {}
        self.failures: dict[str, dict[str, Any]] = {}      # node -> its failure record (failure, failed_node)
        self.lock = threading.Lock()
        self.t0 = time.monotonic()
        self.children: dict[str, _Child] = {}
        self.node_params: dict[str, dict[str, Any]] = {}
        self.recorder: subprocess.Popen[str] | None = None
        self.run_start: dict[str, Any] = {}
        self._signal = 0
        self.listener: StatsListener | None = None

    # ---------------------------------------------------------------- statistics from the nodes
    def on_stat(self, rec: dict[str, Any]) -> None:
        """One statistics record of a node (its counters, or a restart's dying/resumed step)."""
        with self.lock:
            if "failure" in rec:
                self.failures[str(rec.get("node"))] = rec
            elif not self.policy.on_record(rec, time.monotonic() - self.t0):
                self.stats[str(rec.get("node"))] = rec
        if self.opt.on_record is not None:
            self.opt.on_record(rec)

    # ---------------------------------------------------------------- spawn
    def spawn(self) -> None:
        """The recorder first (with --record), then ir_scanner, gyro, fsw, the plant, and the ground console."""
        opt, params = self.opt, self.params
        if opt.record:
            from ..nodes import recorder as rec_mod

            extra = ["--params", self.config]
            if self.foxglove is not None:
                # the bridge in the recorder's process, fed by its subscriptions: every per-step sample reaches
                # one reader fewer (the cost of a bridge of its own, docs/FOXGLOVE.md)
                host, port = self.foxglove
                address = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
                extra += ["--foxglove", address] + (["--foxglove-commands"] if opt.foxglove_commands else [])
            with spawn_policy(self.batch):
                self.recorder = rec_mod.start_recorder(opt.record, env=self.env, extra_args=extra)
            if self.foxglove is not None:    # the recorder's own line is read by start_recorder: say it here
                self.echo.write(f"[recorder] foxglove bridge ready on ws://{address} (hosted by the recorder)\n")
        else:
            self.spawn_foxglove()
        common = dict(opt.ros_params)
        if opt.faults:
            common["faults_file"] = str(Path(opt.faults).resolve())
        for name in NODE_ORDER:
            p = dict(common)
            if name == "plant":
                p.update(lockstep=bool(opt.lockstep), real_time_factor=float(opt.rate), days=float(opt.days),
                         wait_for_recorder=bool(opt.record))
                if opt.script:
                    p["start_paused"] = True
                if opt.restart:
                    # a respawned node needs interpreter, kernels, discovery and its match wait before it answers
                    p["lockstep_timeout_s"] = max(float(params["lockstep_timeout_s"]),
                                                  float(params["restart_lockstep_timeout_s"]))
            self.node_params[name] = p
            self.start(name, node_command(name, self.config, p))
        if opt.script:
            gcmd = [sys.executable, "-m", "magsat_ros.ros.nodes.ground", "--script", opt.script,
                    "--lockstep" if opt.lockstep else "--free-running", "--ros-args", "--params-file", self.config]
            self.start("ground", gcmd)
        self.out.write(f"magsat launch: ROS_DOMAIN_ID={self.domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
                       f"({'lockstep' if opt.lockstep else f'{opt.rate:g} x real time'}, {opt.days:g} d = "
                       f"{self.n_steps} steps); console: ROS_DOMAIN_ID={self.domain} magsat-ground\n")
        self.out.flush()

    def spawn_foxglove(self) -> None:
        """The Foxglove bridge (``--foxglove``), before the nodes, so that a viewer sees the run from its start."""
        if self.foxglove is None:
            return
        host, port = self.foxglove
        cmd = [sys.executable, "-m", "magsat_ros.ros.nodes.foxglove_bridge", "--host", host, "--port", str(port),
               "--config", self.config] + (["--commands"] if self.opt.foxglove_commands else [])
        self.start("foxglove", cmd)

    def start(self, name: str, cmd: list[str]) -> None:
        self.children[name] = _Child(name, cmd, self.env, self.echo, self.batch)

    def take_records(self, settle_s: float = 0.0) -> None:
        """Hand the statistics records received so far to ``on_stat``; ``settle_s``: go on until none has
        arrived for that long (the last records of processes that have just ended)."""
        if self.listener is not None:
            self.listener.take(self.on_stat, settle_s)

    # ---------------------------------------------------------------- watch
    def run(self) -> LaunchResult:
        def on_signal(signum: int, _frame: Any) -> None:
            self._signal = signum

        old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        result = LaunchResult(code=0, message="")
        rec_stats = None
        try:
            self.listener = StatsListener(self.domain)
            self.spawn()
            result = self.watch()
            self.take_records(settle_s=0.3)
            self.note_restarts(result)
        finally:
            _stop_all(self.children, self.opt.stop_timeout_s)
            if self.listener is not None:
                self.take_records(settle_s=0.3)
                self.listener.close()
            if self.recorder is not None:
                from ..nodes import recorder as rec_mod

                try:
                    rec_stats = rec_mod.stop_recorder(self.recorder)
                except MagsatError as exc:
                    result.message += f"; {exc}"
                    result.code = result.code or 1
            for s, h in old.items():
                signal.signal(s, h)
        return self.summary(result, rec_stats)

    def watch(self) -> LaunchResult:
        """Poll the processes until the run ends (plant done, a death, a signal); restart per the policy."""
        next_progress = time.monotonic() + 1.0
        with Progress("magsat launch", total=max(self.n_steps, 1), enabled=self.opt.progress, stream=self.out) as bar:
            self.echo.bar = bar
            try:
                while True:
                    time.sleep(0.05)
                    self.take_records()
                    now = time.monotonic()
                    with self.lock:
                        ps = dict(self.stats.get("plant", {}))
                    if ps.get("step", 0) > 0 and "t" not in self.run_start:
                        self.run_start["t"] = now
                        self.run_start["step"] = ps.get("step", 0)
                        self.run_start["t_s0"] = float(ps.get("t_s", 0.0))     # a resumed run starts late
                    ended = self.check(now, ps)
                    if ended is not None:
                        break
                    if now >= next_progress:
                        next_progress = now + 1.0
                        self.progress(bar, now, ps)
            finally:
                self.echo.bar = None
        ended.run_wall_s = time.monotonic() - self.run_start["t"] if "t" in self.run_start else 0.0
        return ended

    def check(self, now: float, ps: dict[str, Any]) -> LaunchResult | None:
        """One look at the run: its result if it has ended, else None (dead restartable nodes respawned)."""
        if self._signal:
            return LaunchResult(code=130 if self._signal == signal.SIGINT else 143,
                                message=f"stopped by {signal.Signals(self._signal).name}")
        plant_code = self.children["plant"].proc.poll()
        if plant_code is not None:
            self.take_records(settle_s=0.3)          # its last record (the final counts or its failure)
            return self.plant_ended(plant_code)
        children = self.children
        dead = [(n, c.proc.poll()) for n, c in children.items() if n != "plant" and c.proc.poll() is not None]
        if dead:
            self.take_records(settle_s=0.3)          # their last records (a restart's resumed/dying step)
        # the console's script done (3: done, some commands were refused or unacknowledged) is no node death
        for n, c in dead:
            if n == "ground" and c == 3 and "ground_note" not in self.run_start:
                self.run_start["ground_note"] = 1.0
        dead = [(n, c) for n, c in dead if not (n == "ground" and c in (0, 3))]
        if dead and self.policy.may_restart([n for n, _c in dead]):
            for name, code in dead:
                self.restart(name, code, now, ps)
            return None
        if dead:
            name, code = dead[0]
            tail = [ln for ln in children[name].stderr_tail if ln.strip()]
            detail = f": {tail[-1]}" if tail and code > 0 else ""
            return LaunchResult(code=1, message=f"node '{name}' died ({_describe_exit(code)}){detail}",
                                failed_node=name)
        if self.recorder is not None and self.recorder.poll() is not None:
            return LaunchResult(code=1, message=f"node 'recorder' died ({_describe_exit(self.recorder.returncode)})",
                                failed_node="recorder")
        return None

    def plant_ended(self, plant_code: int) -> LaunchResult:
        """The plant's exit ends the run: done (0), else a failure naming the node it names."""
        if plant_code == 0 and "ground" in self.children:
            # a timed script resumes the plant as its last act: let the console exit and tell its verdict
            try:
                if self.children["ground"].proc.wait(timeout=5.0) == 3:
                    self.run_start["ground_note"] = True
            except subprocess.TimeoutExpired:
                pass
        if plant_code == 0:
            return LaunchResult(code=0, message=f"done: {self.n_steps} steps" + (
                "; ground script: some commands were refused or unacknowledged"
                if "ground_note" in self.run_start else ""))
        with self.lock:
            failure = dict(self.failures.get("plant", {}))
        if failure:
            why, failed = str(failure.get("failure")), str(failure.get("failed_node") or "plant")
        else:                     # no failure record (a crash): its last stderr line, for the reader only
            tail = [ln for ln in self.children["plant"].stderr_tail if ln.strip()]
            why, failed = (tail[-1] if tail else _describe_exit(plant_code)), "plant"
        return LaunchResult(code=1, message=f"plant stopped ({_describe_exit(plant_code)}): {why}",
                            failed_node=failed)

    def restart(self, name: str, code: int, now: float, ps: dict[str, Any]) -> None:
        """Respawn a dead restartable node with its parameters plus the restart ones (the policy's)."""
        self.children[name].join(2.0)
        self.take_records(settle_s=0.2)        # its last record (dying_at_step: acknowledged before the kill)
        with self.lock:
            last = dict(self.stats.pop(name, {}))
            rec = self.policy.record_death(name, _describe_exit(code), round(now - self.t0, 3),
                                           int(ps.get("step", 0)), int(last.get("pub", 0)))
            p = self.policy.respawn_params(name, self.node_params[name], rec["restart_index"])
        self.start(name, node_command(name, self.config, p))
        at = rec["dying_at_step"] if rec["dying_at_step"] is not None else f"~{rec['plant_step']}"
        self.echo.write(f"magsat launch: node '{name}' died ({rec['exit']}) at step {at}; restarting it "
                        f"(restart {rec['restart_index']} of at most {self.policy.max_per_node})\n")

    # ---------------------------------------------------------------- progress and summary
    def progress(self, bar: Progress, now: float, ps: dict[str, Any]) -> None:
        """The progress line's text: sim time, real-time factor, steps, messages."""
        with self.lock:
            msgs = sum(int(s.get("pub", 0)) for s in self.stats.values())
        t_s = float(ps.get("t_s", 0.0))
        wall = now - self.run_start.get("t", now)
        rtf = (t_s - float(self.run_start.get("t_s0", 0.0))) / wall if wall > 0 else 0.0
        step = int(ps.get("step", 0))
        bar.update(done=min(step, self.n_steps), text=f"t = {t_s:,.0f} s ({t_s / 86400:.3f} d)  real-time factor "
                   f"{rtf:,.0f}x  steps {step:,}  messages {msgs:,}{'  PAUSED' if ps.get('paused') else ''}")

    def note_restarts(self, result: LaunchResult) -> None:
        if self.policy.restarts:
            with self.lock:
                done = self.policy.describe()
            result.message += f"; {len(self.policy.restarts)} restart(s): " + ", ".join(done)

    def summary(self, result: LaunchResult, rec_stats: dict[str, Any] | None) -> LaunchResult:
        """Fill the result from the last statistics of every node; print the closing line."""
        with self.lock:
            result.stats = {k: dict(v) for k, v in self.stats.items()}
            result.restarts = [dict(r) for r in self.policy.restarts]
        ps = result.stats.get("plant", {})
        result.steps = int(ps.get("step", 0))
        result.sim_time_s = float(ps.get("t_s", 0.0))
        result.wall_s = time.monotonic() - self.t0
        result.messages = (sum(int(s.get("pub", 0)) for s in result.stats.values())
                           + sum(self.policy.pub_before.values()))
        result.recorder = rec_stats
        self.out.write(f"magsat launch: {result.message}\n")
        self.out.flush()
        return result


def _stop_all(children: dict[str, _Child], timeout_s: float) -> None:
    """SIGINT every live child, wait, then SIGKILL what is left; always reap."""
    for c in children.values():
        if c.proc.poll() is None:
            try:
                c.proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + timeout_s
    for c in children.values():
        try:
            c.proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()
        c.join()
