"""``magsat launch --composed``: plant, ir_scanner, gyro, fsw and the recorder in ONE process.

Each stays a separate rclpy node (its own name, publishers, subscriptions, services and QoS, all in one
context), so the DDS graph other processes see is the separate-process graph's: ``ros2 topic echo``, the
ground console and the Foxglove bridge work unchanged. What changes is who serves them: one loop
(``ComposedLoop``) over ONE persistent rcl wait set holding every node's lockstep subscriptions, with raw CDR
takes (the per-process ``FastLoop`` of ros/runtime/node.py, extended across the nodes), one
``SingleThreadedExecutor`` shared by the nodes for services, parameters and slow topics (run only when a
node's ``FastLoop.poll`` finds work, and once every ``full_service_period_s``), and the recorder drained every
``bag_batch_period_s`` between turns. A lockstep cycle then costs no process switch: the publish of one node
makes the next node's subscription ready before the loop waits again.

Why this loop and not rclpy's EventsExecutor: ``magsat bench ros`` measures both on a three-node ring in one
process (``three_hop_cycles_per_s``, bench/rclpy_loops.py); they are within the run-to-run spread of each other
(and both ~20x the default executor), while this loop keeps the nodes' raw-CDR hot path and their
callback groups unchanged, and the EventsExecutor stays experimental in rclpy.

Refused in composed mode (one line, exit 2): ``--restart`` and ``node_restart`` faults (one process holds every
node: a node that dies takes the others with it, there is nothing to restart in isolation). The
separate-process graph stays the default.

Process entry: ``python -m magsat_ros.ros.supervisor.composed [--record BAG] --ros-args --params-file CONFIG
-p use_sim_time:=true -p plant:days:=D ...`` (``node:key:=value`` sets one node's parameter). Each node
publishes its statistics records on /magsat/stats as in a process of its own; the recorder's final counters
go to the bag's metadata. Exit: the plant's status (0 at the end of the run), 2 on a configuration error,
3 on a NodeFailure.
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from ...core.errors import MagsatError
from .supervisor import Supervisor, node_command

__all__ = ["ComposedLoop", "ComposedSupervisor", "launch", "main", "COMPOSED_NODES", "check_composable"]

COMPOSED_NODES = ("ir_scanner", "gyro", "fsw", "plant")    # construction order (the plant last, as launched)


def _mission_options(opt: Any) -> None:
    """``--mission``: config/mission.yaml and config/mission_commands.txt unless given; until the reentry unless
    ``days`` is given (a slice from the launch)."""
    from ...core.params import default_config_path

    if opt.faults:
        raise MagsatError(f"--mission --faults {opt.faults}: refused; the mission flies the nominal spacecraft "
                          "(its checkpoints hold no fault state)")
    if not opt.lockstep:
        raise MagsatError("--mission --rate: refused; the mission runs in lockstep (checkpoints and resume need it)")
    cfg_dir = Path(default_config_path()).parent
    opt.config = opt.config or str(cfg_dir / "mission.yaml")
    opt.script = opt.script or str(cfg_dir / "mission_commands.txt")
    if opt.days is None:                # the launcher's longest span; the reentry ends the run before it
        opt.days = 400.0


def check_composable(restart: bool, faults: str | None) -> None:
    """Raise MagsatError (one line) for what composed mode refuses."""
    if restart:
        raise MagsatError("--composed --restart: refused; every node shares one process in composed mode, so a "
                          "node that dies cannot be restarted alone (run without --composed for --restart)")
    if faults:
        from ...core.faults import load_faults

        sched = load_faults(faults)
        kinds = {f.name for f in getattr(sched, "faults", [])}
        if "node_restart" in kinds:
            raise MagsatError(f"--composed --faults {faults}: refused; a node_restart fault kills one node's "
                              "process, which in composed mode holds every node (run without --composed)")


class ComposedLoop:
    """Serve the hot subscriptions of several MagsatNodes from one wait set (see module docstring)."""

    def __init__(self, nodes: Sequence[Any], recorder: Any = None, service_period_s: float = 0.05,
                 full_service_period_s: float = 1.0) -> None:
        from rclpy.executors import SingleThreadedExecutor

        from ..runtime.node import FastLoop

        self.nodes = list(nodes)
        self.recorder = recorder
        ctx = self.nodes[0].context
        self.executor = SingleThreadedExecutor(context=ctx)
        for n in self.nodes:
            self.executor.add_node(n)
        # the recorder's queues are drained by the loop (``drain_all``); its own executor (its message-lost
        # events, its callbacks) turns once every full_service_period_s: in the shared one, its always-ready
        # subscriptions would make every service turn rebuild a wait set over every recorded topic
        self.rec_executor = None
        if recorder is not None:
            self.rec_executor = SingleThreadedExecutor(context=ctx)
            self.rec_executor.add_node(recorder)
        self.polls = [FastLoop(n, service_period_s, full_service_period_s, executor=self.executor)
                      for n in self.nodes]
        self.service_period_s = service_period_s
        self.full_service_period_s = full_service_period_s
        # one wake-up drains a batch; in one process a drain costs a take on every recorded topic, so batches
        # are bigger than the recorder process's (still far below bag_subscription_depth at any step rate)
        self.batch_period_s = max(0.02, float(recorder.batch_period_s)) if recorder is not None else 0.0

    def poll(self) -> bool:
        """``FastLoop.poll`` for every node at once: the newest /clock to each node's time source, then one
        persistent wait set over every node's other entities (rebuilt only when a node adds or removes one),
        checked without waiting. A fresh wait set per node and turn cost ~4 ms per call here."""
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        from ..runtime.node import take_clock_and_others

        others: list[Any] = []
        srv: list[Any] = []
        cli: list[Any] = []
        tmr: list[Any] = []
        for node in self.nodes:
            others += take_clock_and_others(node)
            srv += node.services
            cli += node.clients
            tmr += node.timers
        key = tuple(id(e) for e in others + srv + cli + tmr)
        if key != getattr(self, "_poll_key", None):
            self._poll_key = key
            self._poll_ws = _rclpy.WaitSet(len(others), 0, len(tmr), len(cli), len(srv), 0,
                                           self.nodes[0].context.handle)
            self._poll_entities = (others, tmr, cli, srv)
        ws = self._poll_ws
        others, tmr, cli, srv = self._poll_entities
        ws.clear_entities()
        for sub in others:
            ws.add_subscription(sub.handle)
        for t in tmr:
            ws.add_timer(t.handle)
        for c in cli:
            ws.add_client(c.handle)
        for v in srv:
            ws.add_service(v.handle)
        ws.wait(0)
        return any(ws.get_ready_entities(kind) for kind in ("subscription", "timer", "client", "service"))

    def run(self, done: Any) -> None:
        """Until ``done()`` or the context shuts down (SIGINT/SIGTERM through rclpy's handlers)."""
        from rclpy.executors import ExternalShutdownException
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        from ..runtime.node import take_all

        nodes = self.nodes
        ctx = nodes[0].context
        follow = [list(n.hot_followers) for n in nodes]
        leads = [[s for s in n.hot_subs if s not in f] for n, f in zip(nodes, follow)]
        ws = _rclpy.WaitSet(sum(len(n.hot_subs) for n in nodes), 0, 0, 0, 0, 0, ctx.handle)
        plan = list(zip(nodes, leads, follow))
        rec = self.recorder
        next_service = next_full = next_drain = 0.0
        wait_s = 0.0

        try:
            while ctx.ok() and not done():
                ws.clear_entities()
                for node, ld, fl in plan:
                    for s in ld:
                        ws.add_subscription(s.handle)
                    if fl and node.partial():
                        for s in fl:
                            ws.add_subscription(s.handle)
                ws.wait(int(max(0.0, wait_s) * 1e9))
                ready = ws.get_ready_entities("subscription")
                for node, ld, fl in plan:
                    woke = False
                    for s in fl:
                        take_all(node, s)
                    for s in ld:
                        if s.handle.pointer in ready:
                            woke = True
                            take_all(node, s)
                    if woke:
                        node.n_wake += 1
                now = time.monotonic()
                if rec is not None and now >= next_drain:
                    next_drain = now + self.batch_period_s
                    rec.drain_all()
                    rec.periodic()
                if now >= next_service:
                    next_service = now + self.service_period_s
                    if now >= next_full:
                        next_full = now + self.full_service_period_s
                        self.polls[0].service(2 * len(nodes))
                        if self.rec_executor is not None:
                            self.rec_executor.spin_once(timeout_sec=0.0)
                    elif self.poll():
                        self.polls[0].service(1)
                now = time.monotonic()
                wait_s = min(node.tick(now) for node in nodes)
                if rec is not None:
                    wait_s = min(wait_s, max(0.0, next_drain - now))
        except ExternalShutdownException:
            pass
        except _rclpy.RCLError:
            if ctx.ok():
                raise


def _factory(name: str) -> Any:
    if name == "plant":
        from ..nodes.plant import PlantNode

        return PlantNode
    if name == "fsw":
        from ..nodes.fsw import FswNode

        return FswNode
    if name == "gyro":
        from ..nodes.gyro import GyroNode

        return GyroNode
    from ..nodes.ir_scanner import IrScannerNode

    return IrScannerNode


def main(argv: Sequence[str] | None = None) -> int:
    """The composed process (see module docstring)."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    from ...core.errors import ParameterError
    from ...core.params import load_params
    from ..runtime.node import MagsatNode, NodeFailure

    argv = list(sys.argv if argv is None else argv)
    ap = argparse.ArgumentParser(prog="magsat-composed", description="plant, ir_scanner, gyro, fsw (and the "
                                 "recorder) as separate rclpy nodes in one process")
    ap.add_argument("--record", default=None, metavar="BAG")
    ap.add_argument("--config", default=None, metavar="FILE", help="parameter file of the recorder")
    ap.add_argument("--profile", default=None, metavar="FILE",
                    help="profile the run's loop with cProfile into FILE (pstats format)")
    ap.add_argument("--checkpoint-period-s", type=float, default=0.0, metavar="S",
                    help="with --record: the loop's state into the bag every S sim seconds (mission.py)")
    ap.add_argument("--fingerprint", default="", help="the configuration's fingerprint, stored in checkpoints")
    ap.add_argument("--resume-from", default=None, metavar="OLD_BAG",
                    help="with --record: copy OLD_BAG up to its checkpoint into the new bag and go on from there")
    args = ap.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)

    def on_signal(_signum: int, _frame: Any) -> None:
        MagsatNode.stop_requested = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    nodes: list[Any] = []
    recorder = None
    code = 0
    try:
        if args.record:
            from ..nodes.recorder import Recorder, expect_specs_from_interface

            recorder = Recorder(args.record, load_params(args.config))
            for spec in expect_specs_from_interface():
                recorder.expect(spec)
            recorder.discover()
        for name in COMPOSED_NODES:
            nodes.append(_factory(name)())
        plant = nodes[-1]
        if recorder is not None and (args.checkpoint_period_s > 0 or args.resume_from):
            _mission_setup(args, dict(zip(COMPOSED_NODES, nodes)), recorder)
        gc.freeze()                     # see runtime.node.run_node

        def done() -> bool:
            return bool(plant.finished() or MagsatNode.stop_requested)

        loop = ComposedLoop(nodes, recorder)
        if args.profile:
            import cProfile

            prof = cProfile.Profile()
            try:
                prof.runcall(loop.run, done)
            finally:
                prof.dump_stats(args.profile)
        else:
            loop.run(done)
        code = int(getattr(plant, "exit_code", 0))
    except NodeFailure as exc:
        sys.stderr.write(f"composed: {exc}\n")
        code = 3
        if nodes:
            try:
                nodes[-1].publish_record({"failure": f"composed: {exc}", "failed_node": exc.failed_node},
                                         error=True, wait_s=1.0)
            except Exception:  # noqa: BLE001 - the exit status still tells
                pass
    except (ParameterError, MagsatError) as exc:
        sys.stderr.write(f"composed: {exc}\n")
        code = 2
    except KeyboardInterrupt:
        code = 0
    finally:
        for n in nodes:
            try:
                n.report_stats(time.monotonic(), force=True, final=True)
            except Exception:  # noqa: BLE001 - shutting down
                pass
        for n in nodes:
            try:
                n._stats_pub.wait_for_all_acked(Duration(seconds=1))
            except Exception:  # noqa: BLE001
                pass
        if recorder is not None:
            try:
                recorder.drain_all()
            except Exception:  # noqa: BLE001 - the context may be gone; what was taken is written below
                pass
            recorder.finalize()         # its counters go to the bag's metadata (``STATS_KEY``)
        for n in nodes + ([recorder] if recorder is not None else []):
            try:
                n.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        rclpy.try_shutdown()
    return code


def _mission_setup(args: Any, nodes: dict[str, Any], recorder: Any) -> None:
    """Checkpoints every ``--checkpoint-period-s`` into the bag; with ``--resume-from``, the old bag's part up
    to its checkpoint copied into the new one and the nodes set to the checkpoint's state (mission.py)."""
    from ...core.params import load_params
    from . import mission

    plant = nodes["plant"]
    params = load_params(args.config)
    ck = mission.Checkpointer(args.record, int(round(args.checkpoint_period_s / plant.dt)), nodes, recorder,
                              {"fingerprint": args.fingerprint, "params": mission._param_map(params)})
    plant.on_advance = ck.on_advance
    if args.resume_from:
        meta, arrays = mission.load_checkpoint(args.resume_from)
        mission.copy_prefix(args.resume_from, recorder, meta["counts"])
        mission.restore(nodes, recorder, meta, arrays)
        ck.save(int(meta["step"]))      # the new bag holds the checkpoint it resumed from
        plant.get_logger().info(f"resumed at step {meta['step']} (t = {meta['step'] * plant.dt:.0f} s)")


# ---------------------------------------------------------------------- supervisor side
def launch(opt: Any) -> Any:
    """``magsat launch``: the composed graph for ``opt.composed``, else the separate-process one."""
    return (ComposedSupervisor if opt.composed else Supervisor)(opt).run()


class ComposedSupervisor(Supervisor):
    """``launch`` with ``opt.composed``: the one composed process (named ``plant``: its exit ends the run, as
    the plant's does) and the ground console on ``--script`` (a process of its own); statistics, progress,
    signals and the summary as ``Supervisor``'s; the recorder's counters from the finalized bag."""

    def __init__(self, opt: Any) -> None:
        check_composable(bool(opt.restart), opt.faults)
        self.resume_meta: dict[str, Any] | None = None
        self.interrupted: Path | None = None
        self._script_tmp: str | None = None
        if getattr(opt, "mission", False):
            _mission_options(opt)
        elif getattr(opt, "resume", None):
            raise MagsatError("--resume BAG: only for the mission (magsat launch --composed --mission --resume BAG)")
        if getattr(opt, "resume", None):
            if opt.record and Path(opt.record).resolve() != Path(opt.resume).resolve():
                raise MagsatError(f"--resume {opt.resume} --record {opt.record}: a resumed run records into the "
                                  "bag it resumes (leave out --record)")
            opt.record = opt.resume
        elif opt.record and Path(opt.record).exists():
            from ...bag.errors import BagExistsError

            raise BagExistsError(f"{opt.record} exists already, not overwriting")
        super().__init__(opt)
        self.batch = False                  # one process: no wake-up preemption between nodes to avoid
        if getattr(opt, "mission", False):
            from ...sim.plant import run_length

            self.n_steps = run_length(self.params, self.n_steps)[0]     # the reentry ends the mission
            from . import mission

            self.fingerprint = mission.fingerprint(self.params, self._fingerprint_text())
            if opt.resume:
                self.resume_meta = mission.prepare_resume(opt.resume, self.params, self._fingerprint_text())

    def _span(self) -> str:
        dt = float(self.params["control_period_s"])
        if getattr(self.opt, "mission", False) and self.n_steps * dt < float(self.opt.days) * 86400.0:
            return f"the mission to the reentry, {self.n_steps * dt / 86400.0:.2f} d"
        return f"{self.opt.days:g} d"

    def _fingerprint_text(self) -> str:
        opt = self.opt
        text = Path(opt.script).read_text(encoding="utf-8") if opt.script else ""
        return text + "\0" + json.dumps({str(k): str(v) for k, v in sorted(opt.ros_params.items())})

    def _mission_args(self) -> list[str]:
        """The composed process's checkpoint and resume arguments; on resume, BAG becomes BAG.interrupted."""
        from . import mission

        opt = self.opt
        if not (getattr(opt, "mission", False) and opt.record):
            return []
        period = float(self.params["mission_checkpoint_period_s"])
        extra = ["--checkpoint-period-s", repr(period), "--fingerprint", self.fingerprint]
        if self.resume_meta is not None:
            bag = Path(opt.record).resolve()
            self.interrupted = Path(str(bag) + mission.INTERRUPTED_SUFFIX)
            bag.rename(self.interrupted)
            extra += ["--resume-from", str(self.interrupted)]
        return extra

    def _ground_script(self) -> str:
        """The script file for the console: on resume only the lines from the checkpoint's time on."""
        opt = self.opt
        if self.resume_meta is None:
            return str(opt.script)
        import tempfile

        from . import mission

        t0 = int(self.resume_meta["step"]) * float(self.params["control_period_s"])
        fd, path = tempfile.mkstemp(prefix="magsat_mission_", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(mission.script_from(Path(opt.script).read_text(encoding="utf-8"), t0))
        self._script_tmp = path
        return path

    def spawn(self) -> None:
        opt = self.opt
        self.spawn_foxglove()
        common: dict[str, Any] = dict(opt.ros_params)
        if opt.faults:
            common["faults_file"] = str(Path(opt.faults).resolve())
        plant_p: dict[str, Any] = dict(lockstep=bool(opt.lockstep), real_time_factor=float(opt.rate),
                                       days=float(opt.days), wait_for_recorder=bool(opt.record))
        if opt.script:
            plant_p["start_paused"] = True
        cmd = node_command("plant", self.config, common)
        cmd[2] = "magsat_ros.ros.supervisor.composed"
        at = cmd.index("--ros-args")
        extra = (["--config", self.config] + (["--record", str(Path(opt.record).resolve())] if opt.record else [])
                 + self._mission_args())
        if getattr(opt, "profile", None):
            extra += ["--profile", str(Path(opt.profile).resolve())]
        cmd = cmd[:at] + extra + cmd[at:]
        for k, v in plant_p.items():        # node:key:=value sets the plant's parameter only
            cmd += ["-p", f"plant:{k}:={'true' if v is True else 'false' if v is False else v}"]
        self.node_params["plant"] = plant_p
        self.start("plant", cmd)
        if opt.script:
            gcmd = [sys.executable, "-m", "magsat_ros.ros.nodes.ground", "--script", self._ground_script(),
                    "--lockstep" if opt.lockstep else "--free-running", "--ros-args", "--params-file", self.config]
            self.start("ground", gcmd)
        if self.resume_meta is not None:
            k0 = int(self.resume_meta["step"])
            self.out.write(f"magsat launch: resuming {opt.record} at its checkpoint, step {k0} (day "
                           f"{k0 * float(self.params['control_period_s']) / 86400.0:.2f})\n")
        self.out.write(f"magsat launch: composed (plant, ir_scanner, gyro, fsw{', recorder' if opt.record else ''}"
                       f" in one process) ROS_DOMAIN_ID={self.domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
                       f"({'lockstep' if opt.lockstep else f'{opt.rate:g} x real time'}, {self._span()} = "
                       f"{self.n_steps} steps); console: ROS_DOMAIN_ID={self.domain} magsat-ground\n")
        self.out.flush()

    def run(self) -> Any:
        # the composed process finalizes its bag after SIGINT: give it the recorder's time
        if self.opt.record:
            self.opt.stop_timeout_s = max(float(self.opt.stop_timeout_s), 30.0)
        return super().run()

    def summary(self, result: Any, rec_stats: dict[str, Any] | None) -> Any:
        if self._script_tmp:
            Path(self._script_tmp).unlink(missing_ok=True)
        if self.opt.record:
            from ...bag.reader import BagReader
            from ..nodes.recorder import STATS_KEY

            try:
                rec_stats = json.loads(BagReader(self.opt.record).custom_data()[STATS_KEY])
            except Exception:  # noqa: BLE001 - a bag not finalized (killed): say so, it is repairable
                rec_stats = None
                result.code = result.code or 1
                result.message += "; the bag was not finalized (`magsat bag repair` recovers it)"
        if self.interrupted is not None and self.interrupted.exists():
            if result.code == 0 and rec_stats is not None:
                import shutil

                shutil.rmtree(self.interrupted)
                result.message += (f"; resumed at step {self.resume_meta['step'] if self.resume_meta else '?'}: "
                                   f"the interrupted recording's part after it was recomputed "
                                   f"({self.interrupted.name} removed)")
            else:
                result.message += f"; the interrupted recording is kept as {self.interrupted}"
        return super().summary(result, rec_stats)


if __name__ == "__main__":
    raise SystemExit(main())
