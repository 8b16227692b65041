"""The ground console's command language, ROS-free: console words, one command line, and timed scripts.

``boom <m>  pitch_bias <deg>  rollyaw_bound <deg>  dump_band <rpm>  coils on|off  mode mission|pitch_only|standby``
plus the run-control words (pause, resume, step, run_until <t_s>, fault <spec>, status, help, quit). A script is
"at <sim time s> <command>" lines ('#' starts a comment). Every value is checked for type and range
(config/schema.yaml, the flight logic's own limits). The console node (``ros/nodes/ground.py``) sends what this
module parses; the experiment design (``diagnosis/experiment.py``) writes and checks scripts with it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import CommandError, ParameterError
from .params import Params, validate_value

__all__ = ["parse_command", "parse_script", "Command", "WORDS", "CONTROL_WORDS"]

# console word -> (core command name, operator unit, help)
WORDS: dict[str, tuple[str, str, str]] = {
    "boom": ("boom_length_m", "m", "trim boom length command"),
    "pitch_bias": ("pitch_bias_deg", "deg", "pitch bias of the pitch loop"),
    "rollyaw_bound": ("rollyaw_error_bound_deg", "deg", "roll-yaw error bound for coil firing"),
    "dump_band": ("dump_band_rpm", "rpm", "momentum-dump band on wheel speed"),
    "coils": ("coils_enabled", "on|off", "enable or disable the magnetic coils"),
    "mode": ("fsw_mode", "mission|pitch_only|standby", "flight-logic mode"),
}
CONTROL_WORDS = {"pause": "pause the plant", "resume": "resume the plant", "step": "one control step (paused)",
                 "run_until": "run_until <t_s>: run, then pause at sim time t_s",
                 "fault": "fault NAME key=value ... [at=S] [for=S]: inject a plant fault (docs/FAULTS.md)",
                 "status": "show fsw status",
                 "help": "this list", "quit": "leave the console"}


@dataclass(frozen=True)
class Command:
    word: str            # console word
    name: str            # core command name, or the control word
    value: Any = None    # core units (deg, rpm, m, bool, str), or run_until's time (s)

    @property
    def is_control(self) -> bool:
        return self.word in CONTROL_WORDS


def _number(word: str, text: str, unit: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise CommandError(f"{word}: expected a number in {unit}, got {text!r}") from None
    if not math.isfinite(v):
        raise CommandError(f"{word}: expected a finite number in {unit}, got {text!r}")
    return v


def parse_command(line: str, params: Params) -> Command | None:
    """One console line -> Command (range and type checked); None for a blank line. Raises CommandError."""
    parts = line.split("#", 1)[0].split()
    if not parts:
        return None
    word, args = parts[0].lower(), parts[1:]
    if word in CONTROL_WORDS:
        if word == "run_until":
            if len(args) != 1:
                raise CommandError("run_until: expected one sim time in s, e.g. run_until 600")
            t = _number(word, args[0], "s")
            if t < 0:
                raise CommandError(f"run_until: {t!r} s must be >= 0")
            return Command(word, word, t)
        if word == "fault":
            from .faults import FaultError, parse_fault_spec

            spec = " ".join(args)
            try:
                parse_fault_spec(spec)          # checked here; the plant sets the start (default: next step)
            except FaultError as exc:
                raise CommandError(str(exc)) from None
            return Command(word, word, spec)
        if args:
            raise CommandError(f"{word}: takes no argument")
        return Command(word, word)
    if word not in WORDS:
        raise CommandError(f"unknown command {word!r} (valid: {', '.join(list(WORDS) + list(CONTROL_WORDS))})")
    name, unit, _ = WORDS[word]
    if len(args) != 1:
        raise CommandError(f"{word}: expected one value in {unit}")
    arg = args[0]
    try:
        if name == "coils_enabled":
            if arg.lower() not in ("on", "off", "true", "false", "1", "0"):
                raise CommandError(f"coils: expected on or off, got {arg!r}")
            value: Any = arg.lower() in ("on", "true", "1")
            validate_value(name, value)
        elif name == "fsw_mode":
            value = validate_value(name, arg)
        elif name == "boom_length_m":
            value = validate_value("trim_boom_length_initial_m", _number(word, arg, unit))
            bmax = float(params["trim_boom_length_max_m"])
            if value > bmax:
                raise CommandError(f"boom: {value!r} m is out of range [0.0, {bmax}] m")
        else:
            value = validate_value(name, _number(word, arg, unit))
    except ParameterError as exc:
        why = str(exc).split(": ", 1)[-1]          # the schema's line names the value's unit and range already
        raise CommandError(f"{word}: {why}" + (f" ({unit})" if unit and unit not in why.split() else "")) from None
    return Command(word, name, value)


def parse_script(text: str, params: Params) -> list[tuple[float, Command]]:
    """'at <t_s> <command>' lines -> [(t_s, Command)] sorted by time (stable). Raises CommandError naming the line."""
    out: list[tuple[float, Command]] = []
    for n, raw in enumerate(text.splitlines(), 1):
        body = raw.split("#", 1)[0].strip()
        if not body:
            continue
        parts = body.split(None, 2)
        if len(parts) < 3 or parts[0].lower() != "at":
            raise CommandError(f"script line {n}: expected 'at <sim time s> <command>', got {raw.strip()!r}")
        try:
            t = float(parts[1])
        except ValueError:
            raise CommandError(f"script line {n}: {parts[1]!r} is not a time in s") from None
        if not math.isfinite(t) or t < 0:
            raise CommandError(f"script line {n}: time {parts[1]!r} must be a finite number of s >= 0")
        try:
            cmd = parse_command(parts[2], params)
        except CommandError as exc:
            raise CommandError(f"script line {n}: {exc}") from None
        if cmd is not None:
            out.append((t, cmd))
    out.sort(key=lambda tc: tc[0])
    return out
