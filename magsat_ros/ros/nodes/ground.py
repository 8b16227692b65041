"""``ground`` node: the operator's console (interactive, one-shot, or a timed script).

``magsat-ground`` (or ``ros2 run magsat_ros ground``) opens a prompt with help, tab completion and history
(readline, history in ~/.magsat_ground_history); ``magsat-ground boom 4.7`` sends one command and exits
(status 0 accepted, 1 rejected or unacknowledged, 2 malformed); ``magsat-ground --script FILE`` runs
"at <sim time s> <command>" lines ('#' starts a comment; status 0, 1 when run control failed, 3 when the script
ran to its end but some commands were refused or unacknowledged, e.g. lost in the uplink).

Commands (operator units; sent in SI on /magsat/ground/*, see conversions.GROUND_COMMANDS):
  boom <m>  pitch_bias <deg>  rollyaw_bound <deg>  dump_band <rpm>  coils on|off  mode mission|pitch_only|standby
Run control (plant services): pause, resume, step, run_until <t_s>, fault <spec> (docs/FAULTS.md); and status, help, quit.

Every command is checked for type and range (config/schema.yaml, the flight logic's own limits) before it is
sent; the console then waits for the fsw's acknowledgement in /magsat/fsw/status (``command_count`` moves on)
and prints accepted or rejected with the fsw's reason. In lockstep a script is deterministic: for each line
the console runs the plant until the line's time (run_until), sends the command while the plant waits, gets
the acknowledgement, and only then lets the plant go on; the command acts on the step at that time, as
``simulate(commands=[(t, name, value)])`` does.
"""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from typing import Any, Sequence

from ...core.errors import CommandError
from ...core.params import load_params

__all__ = ["parse_command", "parse_script", "Command", "GroundConsole", "main", "WORDS", "CONTROL_WORDS"]

from ...core.ground_commands import CONTROL_WORDS, WORDS, Command, parse_command, parse_script


class GroundConsole:
    """The console's ROS side: command publishers, fsw/plant status listeners, run-control clients."""

    def __init__(self, ack_timeout_s: float = 10.0, clock: bool = True) -> None:
        """``clock=False``: no /clock subscription (a lockstep script follows the plant's status, and /clock
        goes out every step: another process reading it costs the graph a delivery per step)."""
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rcl_interfaces.srv import SetParameters
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from std_srvs.srv import Trigger

        from ..runtime import conversions as cv
        from ..runtime.node import MagsatNode
        from ..runtime.qos import CLOCK, COMMAND, TELEMETRY

        self.cv = cv
        self.node = MagsatNode("ground")
        self.params = self.node.params
        self.ack_timeout_s = ack_timeout_s
        self.pubs = {name: self.node.create_publisher(mtype, topic, COMMAND)
                     for name, (topic, mtype, *_r) in cv.GROUND_COMMANDS.items()}
        self.fsw: dict[str, str] = {}
        self.plant: dict[str, str] = {}
        self.clock_s = 0.0
        self.cond = threading.Condition()
        self.node.create_subscription(DiagnosticArray, "/magsat/fsw/status", self._on_fsw, TELEMETRY)
        self.node.create_subscription(DiagnosticArray, "/magsat/plant/status", self._on_plant, TELEMETRY)
        if clock:
            self.node.create_subscription(Clock, "/clock", self._on_clock, CLOCK)
        else:                  # nor through the time source of its sim time (the console stamps nothing)
            from rclpy.parameter import Parameter

            self.node.set_parameters([Parameter("use_sim_time", value=False)])
        self.trig = {w: self.node.create_client(Trigger, f"/magsat/plant/{w}")
                     for w in ("pause", "resume", "step", "run_until", "fault")}
        self.set_params = self.node.create_client(SetParameters, "/plant/set_parameters")
        self.executor = SingleThreadedExecutor(context=self.node.context)
        self.executor.add_node(self.node)
        self._rclpy = rclpy
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while self.node.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except (ExternalShutdownException, Exception):  # noqa: BLE001 - context gone at shutdown
            pass

    def _on_fsw(self, msg: Any) -> None:
        with self.cond:
            self.fsw = self.cv.diagnostics_to_dict(msg)
            self.cond.notify_all()

    def _on_plant(self, msg: Any) -> None:
        with self.cond:
            self.plant = self.cv.diagnostics_to_dict(msg)
            self.cond.notify_all()

    def _on_clock(self, msg: Any) -> None:
        self.clock_s = msg.clock.sec + msg.clock.nanosec * 1e-9

    def wait_for(self, pred: Any, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while not pred():
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.cond.wait(min(left, 0.1))
        return True

    def send(self, cmd: Command) -> tuple[bool, str]:
        """Publish a checked command and wait for the fsw's verdict: (accepted, reason)."""
        if not self.wait_for(lambda: bool(self.fsw), self.ack_timeout_s):
            return False, f"no fsw status on /magsat/fsw/status within {self.ack_timeout_s:g} s (is the fsw up?)"
        with self.cond:
            count0 = int(self.fsw.get("command_count", "0"))
        from rclpy.duration import Duration

        from ..runtime.node import wait_for_reader

        pub = self.pubs[cmd.name]
        # the fsw's command reader must have matched this console's writer: a volatile sample sent before it
        # matched never reaches it (the status reader matching first says nothing about the command topic)
        if not wait_for_reader(pub, self.ack_timeout_s):
            return False, f"the fsw does not subscribe to {pub.topic_name} within {self.ack_timeout_s:g} s"
        pub.publish(self.cv.ground_to_msg(cmd.name, cmd.value))
        pub.wait_for_all_acked(Duration(nanoseconds=int(self.ack_timeout_s * 1e9)))
        ok = self.wait_for(lambda: int(self.fsw.get("command_count", "0")) > count0, self.ack_timeout_s)
        if not ok:
            return False, f"no acknowledgement from the fsw within {self.ack_timeout_s:g} s"
        with self.cond:
            accepted = self.fsw.get("last_verdict.accepted") == "true"
            reason = self.fsw.get("last_verdict.reason", "")
            at = self.fsw.get("last_command_t_s", "?")
        return accepted, f"{reason} (applied from t = {at} s)" if accepted else reason

    def trigger(self, word: str, run_until_s: Any = None) -> tuple[bool, str]:
        """Call /magsat/plant/<word>; run_until_s: run_until's time (s), or fault's one-line spec."""
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters
        from std_srvs.srv import Trigger

        def set_plant_param(name: str, value: ParameterValue) -> str | None:
            """Set one parameter of the plant; None, or why not."""
            if not self.set_params.wait_for_service(timeout_sec=self.ack_timeout_s):
                return "plant parameter service not available"
            res = self._call(self.set_params, SetParameters.Request(parameters=[Parameter(name=name, value=value)]))
            if res is None or not res.results[0].successful:
                return f"could not set the plant's {name}"
            return None

        why = None
        if word == "run_until":
            why = set_plant_param("run_until_s", ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                                double_value=float(run_until_s)))
        elif word == "fault":
            why = set_plant_param("fault_spec", ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                               string_value=str(run_until_s)))
        if why is not None:
            return False, why
        cli = self.trig[word]
        if not cli.wait_for_service(timeout_sec=self.ack_timeout_s):
            return False, f"/magsat/plant/{word} not available (is the plant up?)"
        res = self._call(cli, Trigger.Request())
        if res is None:
            return False, f"/magsat/plant/{word}: no response within {self.ack_timeout_s:g} s"
        return bool(res.success), str(res.message)

    def _call(self, client: Any, req: Any) -> Any:
        fut = client.call_async(req)
        deadline = time.monotonic() + self.ack_timeout_s
        while not fut.done() and time.monotonic() < deadline:
            time.sleep(0.005)
        return fut.result() if fut.done() else None

    def plant_time_paused(self) -> tuple[float, bool]:
        with self.cond:
            return float(self.plant.get("t_s", "0") or 0), self.plant.get("paused") == "true"

    def close(self) -> None:
        self._rclpy.try_shutdown()
        self.thread.join(1.0)


def execute(console: GroundConsole, cmd: Command, out: Any = sys.stdout) -> bool:
    """Run one parsed command; print the outcome; True if accepted/succeeded."""
    if cmd.word == "help":
        out.write(help_text())
        return True
    if cmd.word == "status":
        console.wait_for(lambda: bool(console.fsw), 3.0)      # the fsw reports at least once per wall second
        with console.cond:
            f = dict(console.fsw)
        out.write("\n".join(f"  {k} = {v}" for k, v in f.items()) + "\n" if f else "  no fsw status yet\n")
        return True
    if cmd.is_control:
        ok, msg = console.trigger(cmd.word, cmd.value)
    else:
        ok, msg = console.send(cmd)
        shown = ("on" if cmd.value else "off") if isinstance(cmd.value, bool) else cmd.value
        msg = f"{cmd.word} {shown}: {'accepted' if ok else 'REJECTED'}: {msg}"
    out.write(msg + "\n")
    out.flush()
    return ok


def help_text() -> str:
    lines = ["commands (checked, sent, acknowledged by the fsw):"]
    lines += [f"  {w} <{u}>".ljust(40) + h for w, (_, u, h) in WORDS.items()]
    lines += ["run control and console:"] + [f"  {w}".ljust(40) + h for w, h in CONTROL_WORDS.items()]
    return "\n".join(lines) + "\n"


SCRIPT_REFUSED = 3   # exit status: the script ran to its end but some commands were refused or unacknowledged


def _wait_reaching(console: GroundConsole, t: float, stall_s: float = 3600.0) -> bool:
    """Wait until the plant pauses at sim time >= t, as long as its time keeps moving (a mission's commands lie
    hours of wall time apart); False once it has not moved for ``stall_s``."""
    def there() -> bool:
        return console.plant.get("paused") == "true" and float(console.plant.get("t_s", 0)) >= t - 1e-9

    last = float(console.plant.get("t_s", 0))
    while not console.wait_for(there, stall_s):
        now = float(console.plant.get("t_s", 0))
        if now <= last:
            return False
        last = now
    return True


def run_script(console: GroundConsole, entries: list[tuple[float, Command]], out: Any = sys.stdout,
               lockstep: bool | None = None) -> int:
    """Timed script: lockstep -> run_until each time, command while paused, then resume; free-running -> wait."""
    # the plant's first status comes once its process has built its nodes (environment tables, kernels): on a
    # loaded host that can take more than a minute
    if not console.wait_for(lambda: bool(console.plant), 300.0):
        out.write("ground: no plant status within 300 s\n")
        return 1
    if lockstep is None:
        lockstep = console.plant.get("mode") == "lockstep"
    failures = 0
    for t, cmd in entries:
        if lockstep:
            t_now, paused = console.plant_time_paused()
            if t > t_now + 1e-9:
                ok, msg = console.trigger("run_until", t)
                if not ok:
                    out.write(f"at {t:g}: run_until failed: {msg}\n")
                    return 1
                console.wait_for(lambda t=t: console.plant.get("paused") == "false" or
                                 float(console.plant.get("t_s", 0)) >= t - 1e-9, 5.0)
            if not _wait_reaching(console, t):
                out.write(f"at {t:g}: the plant did not reach t = {t:g} s\n")
                return 1
        else:
            console.wait_for(lambda t=t: console.clock_s >= t, 1e9)
        out.write(f"at {t:g} s: ")
        failures += 0 if execute(console, cmd, out) else 1
    if lockstep:
        ok, msg = console.trigger("resume")
        out.write(f"script done; {msg}\n")
    return SCRIPT_REFUSED if failures else 0


def interactive(console: GroundConsole) -> int:
    try:
        import readline
    except ImportError:  # pragma: no cover - readline is part of CPython on Linux
        readline = None  # type: ignore[assignment]
    hist = os.path.expanduser("~/.magsat_ground_history")
    if readline is not None:
        words = sorted(list(WORDS) + list(CONTROL_WORDS))
        choices = {"coils": ["on", "off"], "mode": ["mission", "pitch_only", "standby"]}

        def complete(text: str, state: int) -> str | None:
            buf = readline.get_line_buffer().split()
            if len(buf) <= 1 and not readline.get_line_buffer().endswith(" "):
                opts = [w for w in words if w.startswith(text)]
            else:
                opts = [c for c in choices.get(buf[0], []) if c.startswith(text)]
            return opts[state] if state < len(opts) else None

        readline.set_completer(complete)
        readline.parse_and_bind("tab: complete")
        try:
            readline.read_history_file(hist)
        except OSError:
            pass
    sys.stdout.write("magsat ground console; 'help' lists the commands, Tab completes, Ctrl-D leaves.\n")
    try:
        while True:
            try:
                line = input("magsat> ")
            except EOFError:
                break
            try:
                cmd = parse_command(line, console.params)
            except CommandError as exc:
                sys.stdout.write(f"refused (not sent): {exc}\n")
                continue
            if cmd is None:
                continue
            if cmd.word == "quit":
                break
            execute(console, cmd)
    except KeyboardInterrupt:
        pass
    finally:
        if readline is not None:
            try:
                readline.write_history_file(hist)
            except OSError:
                pass
    return 0


def main(args: Sequence[str] | None = None) -> int:
    import rclpy
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if args is None else args)
    ap = argparse.ArgumentParser(prog="magsat-ground", description="Magsat ground console",
                                 epilog=help_text(), formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", nargs="*", help="one-shot command, e.g. boom 4.7")
    ap.add_argument("--script", default=None, help="file of 'at <sim time s> <command>' lines")
    ap.add_argument("--lockstep", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--free-running", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--timeout", type=float, default=10.0, help="acknowledgement timeout, wall s (default 10)")
    ns = ap.parse_args(remove_ros_args(argv)[1:])
    params = load_params()
    try:                                   # check before any ROS traffic: a bad line is never sent
        entries = parse_script(open(ns.script, encoding="utf-8").read(), params) if ns.script else []
        one = parse_command(" ".join(ns.command), params) if ns.command else None
    except (CommandError, OSError) as exc:
        sys.stderr.write(f"magsat-ground: {exc}\n")
        return 2
    rclpy.init(args=argv)
    console = GroundConsole(ack_timeout_s=ns.timeout, clock=not (ns.script and ns.lockstep))
    try:
        if ns.script:
            hint = True if ns.lockstep else (False if ns.free_running else None)
            try:
                return run_script(console, entries, lockstep=hint)
            except KeyboardInterrupt:          # the launcher stops the run: no traceback
                return 130
        if one is not None:
            return 0 if execute(console, one) else 1
        return interactive(console)
    finally:
        console.close()


if __name__ == "__main__":
    raise SystemExit(main())
