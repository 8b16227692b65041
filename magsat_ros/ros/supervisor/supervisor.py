"""The graph launcher behind ``magsat launch``: every node its own OS process, on its own ROS domain.

``launch(LaunchOptions) -> LaunchResult``:
- environment of every child: ``ROS_DOMAIN_ID`` (given, else $ROS_DOMAIN_ID, else 100 + pid % 100) and
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (two graphs on one machine never see each other);
- children: ``python -m magsat_ros.ros.nodes.<node> --ros-args --params-file CONFIG -p use_sim_time:=true ...``,
  the recorder first (``--record BAG``, via ``nodes.recorder.start_recorder``), then ir_scanner, gyro, fsw,
  then the plant (which waits until the others are discovered), then the ground console on ``--script``
  (the plant then starts paused and the script drives it with run-until, so scripted runs stay deterministic);
- a lockstep graph's processes (the recorder included) run under SCHED_BATCH where the OS has it
  (``lockstep_sched_batch``, ``spawn_policy``): throughput, not wake-up latency, is what a lockstep run needs;
- progress on stderr about once a second: sim time, real-time factor, steps, messages (from the nodes'
  ``MAGSAT_STAT`` lines);
- the end: the plant finishing its ``days`` ends the run; Ctrl-C / SIGTERM stop it early. Every child then
  gets SIGINT, then SIGKILL after ``stop_timeout_s``; the recorder is stopped last so its bag is finalized;
- a node that dies (or a plant that stops on a lockstep timeout) ends the run with a non-zero status and a
  line naming it;
- ``restart=True`` (``magsat launch --restart``): a dead ir_scanner, gyro or fsw is started again with the
  same parameters plus ``restarted:=true``, ``restart_index``, ``restart_readers`` (``recorder`` with
  ``--record``: the restarted node waits until the recorder has matched its publishers) and, for the fsw,
  ``restore_state`` (its last ground-settable state, from its MAGSAT_STAT lines: the values of its last
  /magsat/fsw/status); the plant's lockstep timeout is raised to ``restart_lockstep_timeout_s`` so it waits
  for the respawn while it keeps re-sending the awaited truth. At most ``restart_max_per_node`` restarts per
  node, then the run stops as without ``--restart``. The plant and the recorder are not restarted (a dead
  plant or recorder ends the run: the plant owns the state and the clock; the recorder's bag is finalized
  or, after SIGKILL, repairable with ``magsat bag repair``). ``LaunchResult.restarts`` lists each restart
  (node, exit, step it died at / resumed at, wall times); ros/supervisor/restart.py is the node side.
"""
from __future__ import annotations

import contextlib
import json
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
from ..runtime.node import STAT_PREFIX

__all__ = ["LaunchOptions", "LaunchResult", "launch", "NODE_ORDER", "node_command", "graph_env",
           "default_domain"]

NODE_ORDER = ("ir_scanner", "gyro", "fsw", "plant")
RESTARTABLE = ("ir_scanner", "gyro", "fsw")     # --restart: the nodes the launcher brings back


def default_domain() -> int:
    env = os.environ.get("ROS_DOMAIN_ID")
    if env and env.isdigit():
        return int(env)
    return 100 + os.getpid() % 100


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
    composed: bool = False                  # every node (and the recorder) in one process (ros/supervisor/composed.py)
    profile: str | None = None              # composed: cProfile the process's loop into this file (bench ros --profile)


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


class _Child:
    def __init__(self, name: str, cmd: list[str], env: dict[str, str], on_stat: Callable[[dict[str, Any]], None],
                 echo: TextIO, batch: bool = False) -> None:
        self.name = name
        with spawn_policy(batch):
            self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                         bufsize=1)
        self.stderr_tail: list[str] = []
        self._threads = [threading.Thread(target=self._read_out, args=(on_stat, echo), daemon=True),
                         threading.Thread(target=self._read_err, args=(echo,), daemon=True)]
        for t in self._threads:
            t.start()

    def _read_out(self, on_stat: Callable[[dict[str, Any]], None], echo: TextIO) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            if line.startswith(STAT_PREFIX):
                try:
                    on_stat(json.loads(line[len(STAT_PREFIX):]))
                except json.JSONDecodeError:
                    pass
            elif line.strip():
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


def _describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


def launch(opt: LaunchOptions) -> LaunchResult:
    """Run the graph (see module docstring); returns when it has stopped; never leaves a child running."""
    if opt.composed:
        from .composed import launch_composed

        return launch_composed(opt)
    out = opt.stream or sys.stderr
    config = str(Path(opt.config).resolve()) if opt.config else str(default_config_path())
    params = load_params(config)                 # a bad config fails here, in one line, before any process
    if opt.faults:
        from ...core.faults import load_faults

        load_faults(opt.faults)                      # a bad fault scenario too
    if not 0.0 < float(opt.days) <= 400.0:
        raise MagsatError(f"--days: {opt.days!r} is out of range (0, 400]")
    if not opt.lockstep and not 0.0 < float(opt.rate) <= 1.0e6:
        raise MagsatError(f"--rate: {opt.rate!r} is out of range (0, 1e6] (real-time factor)")
    if opt.script and not Path(opt.script).is_file():
        raise MagsatError(f"--script: {opt.script} is not a file")
    domain = default_domain() if opt.domain is None else int(opt.domain)
    if not 0 <= domain <= 232:
        raise MagsatError(f"--domain: {domain} is out of range [0, 232]")
    env = graph_env(domain)
    batch = bool(opt.lockstep) and (bool(params["lockstep_sched_batch"]) if opt.sched_batch is None
                                     else bool(opt.sched_batch))
    dt = float(params["control_period_s"])
    n_steps = int(round(float(opt.days) * 86400.0 / dt))

    stats: dict[str, dict[str, Any]] = {}
    lock = threading.Lock()
    t0 = time.monotonic()
    restarts: list[dict[str, Any]] = []
    dying: dict[str, int] = {}                  # node -> step its node_restart fault killed it at
    pub_before: dict[str, int] = {}              # messages published by the earlier lives of restarted nodes
    ground_state: dict[str, Any] = {}            # the fsw's last ground-settable state (for --restart)

    def on_stat(rec: dict[str, Any]) -> None:
        name = str(rec.get("node"))
        with lock:
            if "dying_at_step" in rec:
                # normally read before the death is seen (below); a late line fills the record it belongs to
                late = [r for r in restarts if r["node"] == name and r["resumed_at_step"] is None]
                if late and late[-1]["dying_at_step"] is None:
                    late[-1]["dying_at_step"] = int(rec["dying_at_step"])
                else:
                    dying[name] = int(rec["dying_at_step"])
                return
            if "resumed_at_step" in rec:
                for r in reversed(restarts):
                    if r["node"] == name and r.get("resumed_at_step") is None:
                        r["resumed_at_step"] = int(rec["resumed_at_step"])
                        r["resumed_wall_s"] = round(time.monotonic() - t0, 3)
                        r["downtime_s"] = round(r["resumed_wall_s"] - r["died_wall_s"], 3)
                        break
                return
            if isinstance(rec.get("ground_state"), dict):
                ground_state.update(rec["ground_state"])
            stats[name] = rec

    stop = {"signal": 0}

    def on_signal(signum: int, _frame: Any) -> None:
        stop["signal"] = signum

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    children: dict[str, _Child] = {}
    node_params: dict[str, dict[str, Any]] = {}
    recorder = None
    rec_stats = None
    result = LaunchResult(code=0, message="")
    try:
        if opt.record:
            from ..nodes import recorder as rec_mod

            with spawn_policy(batch):
                recorder = rec_mod.start_recorder(opt.record, env=env, extra_args=["--params", config])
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
            node_params[name] = p
            children[name] = _Child(name, node_command(name, config, p), env, on_stat, out, batch)
        if opt.script:
            gcmd = [sys.executable, "-m", "magsat_ros.ros.nodes.ground", "--script", opt.script,
                    "--lockstep" if opt.lockstep else "--free-running", "--ros-args", "--params-file", config]
            children["ground"] = _Child("ground", gcmd, env, on_stat, out, batch)
        out.write(f"magsat launch: ROS_DOMAIN_ID={domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
                  f"({'lockstep' if opt.lockstep else f'{opt.rate:g} x real time'}, {opt.days:g} d = "
                  f"{n_steps} steps); console: ROS_DOMAIN_ID={domain} magsat-ground\n")
        out.flush()
        next_progress = time.monotonic() + 1.0
        tty = hasattr(out, "isatty") and out.isatty()
        run_start: dict[str, float] = {}
        while True:
            time.sleep(0.05)
            now = time.monotonic()
            with lock:
                ps = dict(stats.get("plant", {}))
            if ps.get("step", 0) > 0 and "t" not in run_start:
                run_start["t"] = now
                run_start["step"] = ps.get("step", 0)
            if stop["signal"]:
                result = LaunchResult(code=130 if stop["signal"] == signal.SIGINT else 143,
                                      message=f"stopped by {signal.Signals(stop['signal']).name}")
                break
            plant_code = children["plant"].proc.poll()
            if plant_code is not None:
                if plant_code == 0 and "ground" in children:
                    # a timed script resumes the plant as its last act: let the console exit and tell its verdict
                    try:
                        if children["ground"].proc.wait(timeout=5.0) == 3:
                            run_start["ground_note"] = True
                    except subprocess.TimeoutExpired:
                        pass
                if plant_code == 0:
                    result = LaunchResult(code=0, message=f"done: {n_steps} steps" + (
                        "; ground script: some commands were refused or unacknowledged"
                        if "ground_note" in run_start else ""))
                else:
                    tail = [ln for ln in children["plant"].stderr_tail if ln.strip()]
                    why = tail[-1] if tail else _describe_exit(plant_code)
                    failed = "plant"
                    if "silent node(s): " in why or "missing node(s) " in why:
                        failed = why.rsplit(": ", 1)[-1].rsplit(" ", 1)[-1] if "missing" in why else \
                            why.rsplit("silent node(s): ", 1)[-1]
                    result = LaunchResult(code=1, message=f"plant stopped ({_describe_exit(plant_code)}): {why}",
                                          failed_node=failed)
                break
            dead = [(n, c.proc.poll()) for n, c in children.items() if n != "plant" and c.proc.poll() is not None]
            # the console's script done (3: done, some commands refused or unacknowledged) is no node death
            for n, c in dead:
                if n == "ground" and c == 3 and "ground_note" not in run_start:
                    run_start["ground_note"] = 1.0
            dead = [(n, c) for n, c in dead if not (n == "ground" and c in (0, 3))]
            if dead and opt.restart and all(
                    n in RESTARTABLE and sum(r["node"] == n for r in restarts) < int(params["restart_max_per_node"])
                    for n, _c in dead):
                for name, code in dead:
                    children[name].join(2.0)          # its last stat lines (dying_at_step) are read
                    with lock:
                        last = dict(stats.pop(name, {}))
                        pub_before[name] = pub_before.get(name, 0) + int(last.get("pub", 0))
                        idx = sum(r["node"] == name for r in restarts) + 1
                        rec = {"node": name, "exit": _describe_exit(code), "restart_index": idx,
                               "died_wall_s": round(now - t0, 3), "plant_step": int(ps.get("step", 0)),
                               "dying_at_step": dying.pop(name, None), "resumed_at_step": None,
                               "resumed_wall_s": None, "downtime_s": None}
                        restarts.append(rec)
                        gs = dict(ground_state)
                    p = dict(node_params[name], restarted=True, restart_index=idx)
                    if opt.record:
                        p["restart_readers"] = "recorder"
                    if name == "fsw" and gs:
                        # a YAML single-quoted string: every -p value is parsed as YAML
                        p["restore_state"] = "'" + json.dumps(gs, sort_keys=True).replace("'", "''") + "'"
                    children[name] = _Child(name, node_command(name, config, p), env, on_stat, out, batch)
                    at = rec["dying_at_step"] if rec["dying_at_step"] is not None else f"~{rec['plant_step']}"
                    out.write(f"magsat launch: node '{name}' died ({rec['exit']}) at step {at}; restarting it "
                              f"(restart {idx} of at most {int(params['restart_max_per_node'])})\n")
                    out.flush()
                continue
            if dead:
                name, code = dead[0]
                tail = [ln for ln in children[name].stderr_tail if ln.strip()]
                detail = f": {tail[-1]}" if tail and code > 0 else ""
                result = LaunchResult(code=1, message=f"node '{name}' died ({_describe_exit(code)}){detail}",
                                      failed_node=name)
                break
            if recorder is not None and recorder.poll() is not None:
                result = LaunchResult(code=1, message=f"node 'recorder' died ({_describe_exit(recorder.returncode)})",
                                      failed_node="recorder")
                break
            if opt.progress and now >= next_progress:
                next_progress = now + (1.0 if tty else 5.0)
                with lock:
                    msgs = sum(int(s.get("pub", 0)) for s in stats.values())
                t_s = float(ps.get("t_s", 0.0))
                wall = now - run_start.get("t", now)
                rtf = t_s / wall if wall > 0 else 0.0
                line = (f"t = {t_s:,.0f} s ({t_s / 86400:.3f} d, {100.0 * ps.get('step', 0) / max(n_steps, 1):.1f} %)"
                        f"  real-time factor {rtf:,.0f}x  steps {ps.get('step', 0):,}  messages {msgs:,}"
                        f"{'  PAUSED' if ps.get('paused') else ''}")
                out.write(("\r" + line + "   ") if tty else (line + "\n"))
                out.flush()
        if tty and opt.progress:
            out.write("\n")
        result.run_wall_s = time.monotonic() - run_start["t"] if "t" in run_start else 0.0
        if restarts:
            with lock:
                done = [f"{r['node']} at step {r['resumed_at_step'] if r['resumed_at_step'] is not None else '?'}"
                        f" ({r['exit']}; back after {r['downtime_s'] if r['downtime_s'] is not None else '?'} s)"
                        for r in restarts]
            result.message += f"; {len(restarts)} restart(s): " + ", ".join(done)
    finally:
        _stop_all(children, opt.stop_timeout_s)
        if recorder is not None:
            from ..nodes import recorder as rec_mod

            try:
                rec_stats = rec_mod.stop_recorder(recorder)
            except MagsatError as exc:
                result.message += f"; {exc}"
                result.code = result.code or 1
        for s, h in old.items():
            signal.signal(s, h)
    with lock:
        result.stats = {k: dict(v) for k, v in stats.items()}
        result.restarts = [dict(r) for r in restarts]
    ps = result.stats.get("plant", {})
    result.steps = int(ps.get("step", 0))
    result.sim_time_s = float(ps.get("t_s", 0.0))
    result.wall_s = time.monotonic() - t0
    result.messages = sum(int(s.get("pub", 0)) for s in result.stats.values()) + sum(pub_before.values())
    result.recorder = rec_stats
    out.write(f"magsat launch: {result.message}\n")
    out.flush()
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
