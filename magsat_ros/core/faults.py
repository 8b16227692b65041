"""Fault injection: the catalogue, scheduled faults from a scenario YAML, and their effect on the per-member
vectors of the engine (ROS-free; numpy only). Documentation: docs/FAULTS.md.

A fault is ``{at: s, for: s (optional: until the end), fault: NAME, <parameters>}``; the catalogue and every
parameter's range are in config/schema.yaml (``fault_parameters``). A fault starts at the first control step
k with k dt >= at and ends at the first step with k dt >= at + for (start and end steps are where the
simulator splits its kernel segments, so an inactive fault costs nothing in the hot loop).

How each fault reaches the engine (applied between control steps, from the nominal vectors plus every
active fault, so overlapping faults of different kinds compose and every effect vanishes at its end):
- ``coil_stuck_off`` (axis): that axis' dipole limit ``P_MMAX`` = 0, so the delivered dipole is the residual.
- ``coil_stuck_on`` (axis, dipole_A_m2): limit 0 and the stuck dipole added to the residual: the delivered
  dipole on that axis is residual + dipole whatever the logic commands (torque m x B, magnetics Eq.).
- ``gyro_bias_step`` (step_deg_s): added to the gyro bias.  ``gyro_drift`` (rate_deg_s_per_s): bias ramp
  rate * (t - t_start) inside the sensor kernel.
- ``ir_bias`` (roll_deg, pitch_deg): added to the IR biases.
- ``ir_interference`` (roll_deg, pitch_deg, shape): a Sun/Moon spike added to the sensed roll/pitch over the
  fault window, peak * f(u), u = (t - at) / for, f = 1 (square), 1 - |2u - 1| (triangle), sin(pi u) (half_sine).
- ``dropout`` (sensor: ir | gyro | tach): the sensor delivers NaN; the flight logic holds the last valid value
  (and the roll-yaw coil does not fire on an IR gap).
- ``wheel_friction_rise`` (viscous_Nm_s, coulomb_Nm): added to the wheel friction coefficients.
- ``wheel_stuck``: the wheel locks to the body at the start (an internal impulse: total angular momentum
  H = I w + a h kept, relative wheel speed set to 0) and stays locked (dynamics ``P_STUCK``); motor commands
  have no effect; at the end the wheel is free again (relative speed 0 at that instant).
- ``boom_jam``: the trim-boom rate is 0, the boom stays at its length whatever the command.
- ``command_loss``: ground commands due in the window never reach the spacecraft; ``command_delay``
  (delay_s): they arrive delay_s later (``filter_commands``).
- ``node_restart`` (node: fsw | ir_scanner | gyro): ROS graph only. The named node SIGKILLs itself at the first
  step >= at, before answering it (``ros/runtime/restart.py``); ``magsat launch --restart`` respawns it and the run
  goes on, without ``--restart`` the launcher names it and stops. Headless (``simulate``, ``sim.Plant``): no
  effect on the state, only its start (and end) event; ``sim.restart.reference_run`` is the headless
  loop with the graph's fsw restart semantics. ``plant`` and ``ground`` are refused with their reason.
"""
from __future__ import annotations

import math
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
import yaml

from .schema import check_choice, check_number, fault_catalogue, fault_time_max_s
from .errors import MagsatError
from .yamlfile import read_yaml

__all__ = ["FaultError", "Fault", "FaultSchedule", "FAULT_NAMES", "catalogue", "parse_fault", "parse_faults",
           "parse_fault_spec", "load_faults", "filter_commands", "VectorFaults"]

AXES = ("x", "y", "z")
DROPOUT_BITS = {"ir": 1, "gyro": 2, "tach": 4}
SHAPES = ("square", "triangle", "half_sine")
# faults that may not overlap another of the same name (one kernel slot each)
EXCLUSIVE = ("gyro_drift", "ir_interference", "wheel_stuck")
SENSOR_FAULTS = ("gyro_bias_step", "gyro_drift", "ir_bias", "ir_interference", "dropout")
PLANT_FAULTS = ("coil_stuck_on", "coil_stuck_off", "wheel_friction_rise", "wheel_stuck", "boom_jam")
# faults that need a duration
NEED_FOR = ("ir_interference",)


class FaultError(MagsatError):
    """A fault entry or spec that is not valid (names the entry and the valid range)."""


def catalogue() -> dict[str, dict[str, Any]]:
    """Fault name -> {parameter: [min, max] or [choices...]} from config/schema.yaml ``fault_parameters``."""
    return fault_catalogue()


def _time_max() -> float:
    return fault_time_max_s()


FAULT_NAMES = ("coil_stuck_on", "coil_stuck_off", "gyro_bias_step", "gyro_drift", "ir_bias", "dropout",
               "ir_interference", "wheel_friction_rise", "wheel_stuck", "boom_jam", "command_loss",
               "command_delay", "node_restart")
# in the catalogue, refused with the reason until the mechanism exists (never accepted and silently ignored)
NOT_IMPLEMENTED: dict[str, str] = {}
# node_restart: the nodes that cannot be restarted, with the reason (docs/ROBUSTNESS.md)
NOT_RESTARTABLE = {"plant": "the plant owns the simulation state and the lockstep clock; `magsat launch --restart` "
                            "does not respawn it (a dead plant stops the run, named, with a finalized bag)",
                   "ground": "the ground console is not a lockstep node; a console script is not restarted"}
RESTARTABLE_NODES = ("fsw", "ir_scanner", "gyro")
# parameters that may be left out (value used instead); all others are required
DEFAULTS = {"ir_bias": {"roll_deg": 0.0, "pitch_deg": 0.0}, "ir_interference": {"roll_deg": 0.0, "shape": "half_sine"},
            "wheel_friction_rise": {"viscous_Nm_s": 0.0, "coulomb_Nm": 0.0}, "dropout": {"sensor": "ir"}}


@dataclass(frozen=True)
class Fault:
    """One scheduled fault: ``at_s`` start, ``for_s`` duration (None = until the end), ``params``."""

    name: str
    at_s: float
    for_s: float | None
    params: dict[str, Any] = field(default_factory=dict)
    label: str = field(default="", compare=False)

    def start_step(self, dt: float) -> int:
        return max(0, int(math.ceil(self.at_s / dt - 1e-9)))

    def end_step(self, dt: float) -> float:
        """First step without the fault (math.inf if it lasts to the end)."""
        if self.for_s is None:
            return math.inf
        return max(self.start_step(dt), int(math.ceil((self.at_s + self.for_s) / dt - 1e-9)))

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"fault": self.name, "at": self.at_s}
        if self.for_s is not None:
            d["for"] = self.for_s
        d.update(self.params)
        return d

    def spec(self) -> str:
        """One-line spec (``parse_fault_spec`` reads it back)."""
        return " ".join([self.name] + [f"{k}={v}" for k, v in self.as_dict().items() if k != "fault"])


def _number(label: str, key: str, v: Any, lo: float, hi: float) -> float:
    return float(check_number(label, v, lo, hi, error=FaultError, name=key))


def parse_fault(entry: Any, label: str = "fault") -> Fault:
    """Validate one entry (mapping with at, for, fault and the fault's parameters) -> Fault."""
    if not isinstance(entry, dict):
        raise FaultError(f"{label}: expected a mapping with at, for, fault and parameters, got {entry!r}")
    cat = catalogue()
    e = dict(entry)
    name = e.pop("fault", None)
    if not isinstance(name, str) or name not in cat:
        raise FaultError(f"{label}: unknown fault {name!r}; valid: {', '.join(sorted(cat))}")
    label = f"{label} ({name})"
    if name in NOT_IMPLEMENTED:
        raise FaultError(f"{label}: {NOT_IMPLEMENTED[name]}")
    tmax = _time_max()
    if "at" not in e:
        raise FaultError(f"{label}: 'at' (start, s) is required; valid range [0.0, {tmax}]")
    at = _number(label, "at", e.pop("at"), 0.0, tmax)
    dur = e.pop("for", None)
    if dur is not None:
        if isinstance(dur, (int, float)) and not isinstance(dur, bool) and dur < 0:
            raise FaultError(f"{label}: negative duration for = {dur!r}; valid range [0.0, {tmax}] s (or leave "
                             f"it out: until the end)")
        dur = _number(label, "for", dur, 0.0, tmax)
    elif name in NEED_FOR:
        raise FaultError(f"{label}: 'for' (duration, s) is required; valid range [0.0, {tmax}]")
    spec = cat[name]
    params: dict[str, Any] = dict(DEFAULTS.get(name, {}))
    for k, v in e.items():
        if k not in spec:
            valid = ", ".join(["at", "for"] + list(spec))
            raise FaultError(f"{label}: unknown parameter {k!r}; valid: {valid}")
        rng = spec[k]
        if all(isinstance(r, str) for r in rng):
            params[k] = check_choice(label, v, rng, error=FaultError, name=k)
        else:
            params[k] = _number(label, k, v, float(rng[0]), float(rng[1]))
    missing = [k for k in spec if k not in params]
    if missing:
        k = missing[0]
        raise FaultError(f"{label}: parameter {k!r} is required; valid {'range' if len(spec[k]) == 2 and not isinstance(spec[k][0], str) else 'values'} {spec[k]}")
    ordered = {k: params[k] for k in spec}
    if name == "node_restart" and ordered.get("node") in NOT_RESTARTABLE:
        raise FaultError(f"{label}: node = {ordered['node']!r} cannot be restarted: {NOT_RESTARTABLE[ordered['node']]}; "
                         f"valid: {', '.join(RESTARTABLE_NODES)}")
    return Fault(name, at, dur, ordered, label)


def parse_faults(doc: Any, source: str = "faults") -> "FaultSchedule":
    """A scenario document: a list of entries, or a mapping with a ``faults:`` list -> FaultSchedule."""
    if isinstance(doc, dict) and "faults" in doc:
        doc = doc["faults"]
    if doc is None:
        doc = []
    if isinstance(doc, (list, tuple)) and all(isinstance(f, Fault) for f in doc):
        return FaultSchedule(tuple(doc))
    if not isinstance(doc, (list, tuple)):
        raise FaultError(f"{source}: expected a list of faults (or 'faults:' with a list), got {type(doc).__name__}")
    faults = tuple(parse_fault(e, f"{source}: entry {i + 1}") for i, e in enumerate(doc))
    return FaultSchedule(faults)


def load_faults(path: str | Path) -> "FaultSchedule":
    """Read a scenario YAML (``faults:`` list of entries) -> validated FaultSchedule."""
    return parse_faults(read_yaml(path, FaultError, "fault file"), str(path))


def parse_fault_spec(line: str, now_s: float = 0.0) -> Fault:
    """One-line spec ``NAME key=value ... [at=S] [for=S]`` (``at`` defaults to ``now_s``) -> Fault."""
    try:
        words = shlex.split(line)
    except ValueError as exc:
        raise FaultError(f"fault spec {line!r}: {exc}") from None
    if not words:
        raise FaultError("fault spec: empty; expected 'NAME key=value ... [at=S] [for=S]'")
    entry: dict[str, Any] = {"fault": words[0], "at": now_s}
    for w in words[1:]:
        if "=" not in w:
            raise FaultError(f"fault spec {line!r}: {w!r} is not key=value")
        k, v = w.split("=", 1)
        try:
            entry[k] = yaml.safe_load(v) if v else v
        except yaml.YAMLError:
            entry[k] = v            # not a YAML scalar: kept as text (the range check names it)
    return parse_fault(entry, f"fault spec {line!r}")


class FaultSchedule:
    """Validated faults in start order; the control steps where the active set changes."""

    def __init__(self, faults: Sequence[Fault] = ()) -> None:
        self.faults = tuple(sorted(faults, key=lambda f: f.at_s))
        for i, a in enumerate(self.faults):
            for b in self.faults[i + 1:]:
                if a.name == b.name and a.name in EXCLUSIVE and (a.for_s is None or b.at_s < a.at_s + a.for_s):
                    raise FaultError(f"{b.label or b.name}: overlaps {a.label or a.name}; one {a.name} at a time")

    def __len__(self) -> int:
        return len(self.faults)

    def __bool__(self) -> bool:
        return bool(self.faults)

    def add(self, fault: Fault) -> "FaultSchedule":
        return FaultSchedule(self.faults + (fault,))

    def events(self, dt: float) -> list[tuple[int, str, int, Fault]]:
        """(step, phase 'start'|'end', index, fault), ordered by step (ends before starts at one step)."""
        ev = []
        for i, f in enumerate(self.faults):
            ev.append((f.start_step(dt), 1, i, f))
            e = f.end_step(dt)
            if e != math.inf:
                ev.append((int(e), 0, i, f))
        ev.sort(key=lambda t: (t[0], t[1], t[2]))
        return [(k, "start" if ph else "end", i, f) for k, ph, i, f in ev]

    def boundaries(self, dt: float) -> list[int]:
        return sorted({k for k, _, _, _ in self.events(dt)})

    def active(self, k: int, dt: float) -> list[Fault]:
        return [f for f in self.faults if f.start_step(dt) <= k < f.end_step(dt)]


def filter_commands(commands: Iterable[tuple[float, str, Any]], schedule: FaultSchedule | None, dt: float
                    ) -> tuple[list[tuple[float, str, Any]], list[dict[str, Any]]]:
    """Ground commands after the uplink faults: lost ones removed (returned as verdict dicts), delayed ones
    shifted by delay_s. A command is affected by a window when its due step is inside it."""
    cmds = list(commands)
    if not schedule:
        return cmds, []
    out, lost = [], []
    for t, name, value in cmds:
        k = max(0, int(math.ceil(t / dt - 1e-9)))
        act = schedule.active(k, dt)
        if any(f.name == "command_loss" for f in act):
            lost.append({"t_s": float(t), "name": name, "value": value, "accepted": False,
                         "reason": "lost in the uplink (fault command_loss)"})
            continue
        delay = sum(f.params["delay_s"] for f in act if f.name == "command_delay")
        out.append((float(t) + delay, name, value))
    return out, lost


class VectorFaults:
    """Applies the active faults to one run's per-member vectors (shared by ``simulate`` and ``Plant``).

    ``pv (B, NPV)``, ``sp (B, NSP)``, ``mats (B, 3, 3, 3)`` are modified in place at each boundary step from
    copies of their nominal values; ``x (B, NX)`` gets the wheel-lock impulse at a ``wheel_stuck`` start.
    """

    def __init__(self, schedule: FaultSchedule, pv: np.ndarray | None, sp: np.ndarray | None,
                 mats: np.ndarray | None, dt: float, start_step: int = 0) -> None:
        self.schedule = schedule
        self.dt = float(dt)
        # None: that part is not handled here (the ROS sensor nodes hold only sp, the plant only pv/mats)
        self.pv0 = None if pv is None else pv.copy()
        self.sp0 = None if sp is None else sp.copy()
        self.mats0 = None if mats is None else mats.copy()
        self.events = schedule.events(self.dt)
        self.i = 0
        while self.i < len(self.events) and self.events[self.i][0] < start_step:
            self.i += 1
        self.log: list[dict[str, Any]] = []

    @property
    def next_step(self) -> float:
        return self.events[self.i][0] if self.i < len(self.events) else math.inf

    def replace_schedule(self, schedule: FaultSchedule, k: int) -> None:
        """A new schedule (runtime fault added) from step k on; events before k are not replayed."""
        self.schedule = schedule
        self.events = schedule.events(self.dt)
        self.i = 0
        while self.i < len(self.events) and self.events[self.i][0] < k:
            self.i += 1

    def apply(self, k: int, x: np.ndarray, pv: np.ndarray, sp: np.ndarray, mats: np.ndarray) -> list[dict]:
        """Process every event due at step <= k; returns the events (dicts) that happened."""
        from .dynamics import IH, IW, P_BOOMRATE, P_FCOUL, P_FVISC, P_JW, P_MMAX, P_MRES, P_STUCK
        from .sensors import S_DROP, S_GB, S_GDR, S_GK0, S_PITCHB, S_ROLLB, S_SPK0, S_SPKN, S_SPKP, S_SPKR, S_SPKSH

        happened = []
        starting = []
        while self.i < len(self.events) and self.events[self.i][0] <= k:
            step, phase, idx, f = self.events[self.i]
            ev = {"t_s": step * self.dt, "step": step, "fault": f.name, "phase": phase, "index": idx,
                  "start_s": f.start_step(self.dt) * self.dt,
                  "end_s": None if f.end_step(self.dt) == math.inf else f.end_step(self.dt) * self.dt,
                  "params": dict(f.params), "spec": f.spec()}
            happened.append(ev)
            if phase == "start":
                starting.append(f)
            self.i += 1
        if not happened:
            return happened
        d2r = math.pi / 180.0
        has_pv, has_sp = self.pv0 is not None, self.sp0 is not None
        if has_pv:
            was_stuck = pv[:, P_STUCK].copy()
            pv[:] = self.pv0
            mats[:] = self.mats0
        if has_sp:
            sp[:] = self.sp0
        for f in self.schedule.active(k, self.dt):
            p = f.params
            k0 = f.start_step(self.dt)
            if f.name in SENSOR_FAULTS and not has_sp or f.name in PLANT_FAULTS and not has_pv:
                continue
            if f.name in ("coil_stuck_on", "coil_stuck_off"):
                a = AXES.index(p["axis"])
                pv[:, P_MMAX + a] = 0.0
                if f.name == "coil_stuck_on":
                    pv[:, P_MRES + a] = self.pv0[:, P_MRES + a] + p["dipole_A_m2"]
            elif f.name == "gyro_bias_step":
                sp[:, S_GB] += p["step_deg_s"] * d2r
            elif f.name == "gyro_drift":
                sp[:, S_GDR] = p["rate_deg_s_per_s"] * d2r * self.dt
                sp[:, S_GK0] = float(k0)
            elif f.name == "ir_bias":
                sp[:, S_ROLLB] += p["roll_deg"] * d2r
                sp[:, S_PITCHB] += p["pitch_deg"] * d2r
            elif f.name == "ir_interference":
                n = f.end_step(self.dt) - k0
                if n > 0:
                    sp[:, S_SPKR] = p["roll_deg"] * d2r
                    sp[:, S_SPKP] = p["pitch_deg"] * d2r
                    sp[:, S_SPK0] = float(k0)
                    sp[:, S_SPKN] = float(n)
                    sp[:, S_SPKSH] = float(SHAPES.index(p["shape"]))
            elif f.name == "dropout":
                sp[:, S_DROP] = float(int(sp[0, S_DROP]) | DROPOUT_BITS[p["sensor"]])
            elif f.name == "wheel_friction_rise":
                pv[:, P_FVISC] += p["viscous_Nm_s"]
                pv[:, P_FCOUL] += p["coulomb_Nm"]
            elif f.name == "wheel_stuck":
                pv[:, P_STUCK] = 1.0
                for b in range(pv.shape[0]):
                    ilock = self.mats0[b, 0].copy()
                    ilock[1, 1] += pv[b, P_JW]
                    mats[b, 1] = np.linalg.inv(ilock)
                    if was_stuck[b] < 0.5:
                        # lock impulse: H_B = I w + a h (a = -y_B) kept; w' = I'^-1 H_B, h' = -J_w w'_y
                        hb = self.mats0[b, 0] @ x[b, IW:IW + 3]
                        hb[1] -= x[b, IH]
                        w = mats[b, 1] @ hb
                        x[b, IW:IW + 3] = w
                        x[b, IH] = -pv[b, P_JW] * w[1]
            elif f.name == "boom_jam":
                pv[:, P_BOOMRATE] = 0.0
        self.log.extend(happened)
        return happened
