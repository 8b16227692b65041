"""Headless reference for ``magsat launch --restart``: the closed loop as the graph runs it, with restarts.

``reference_run(params, n_steps, seed, commands, faults) -> dict`` steps ``sim.Plant`` (bit-identical to
``simulate``, test/sim/test_plant_equivalence.py) and ``FlightLogic`` from Python in the graph's order (sense
at t_k, logic, integrate), ground commands applied before the first step with t >= t_s (after the uplink
faults, ``core.faults.filter_commands``), and each ``node_restart`` of the fsw in ``faults`` as the graph
realizes it: at its start step the flight logic is powered up afresh (``FlightLogic(params)``) and given back
its ground-settable state the way the restarted fsw node gets it (the status values in operator units,
through ``apply_command``: ``nodes.restart.restore_fsw_state``). A sensor restart changes nothing here: the
restarted sensor node draws the noise rows of the step it is asked for (``NoiseStream`` chunks are a
function of the seed and the chunk index) and, at the default rates, samples every control step (see
docs/ROBUSTNESS.md for the limit). ROS-free (numpy only).

This is the "flight-logic reset" meaning of ``node_restart`` for the fsw; ``simulate(faults=...)`` itself
gives the fault no effect (its start event only).
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

import numpy as np

__all__ = ["reference_run", "fsw_restart_steps", "ground_state_of"]

# FlightLogic.status() key of each ground command's current value (as ros/runtime/restart.py STATUS_KEY)
_STATUS_KEY = {"boom_length_m": "boom_length_cmd_m", "fsw_mode": "mode"}
_COMMANDS = ("boom_length_m", "pitch_bias_deg", "rollyaw_error_bound_deg", "dump_band_rpm", "coils_enabled",
             "fsw_mode")


def fsw_restart_steps(faults: Any, dt: float) -> list[int]:
    """Start steps of the ``node_restart`` faults naming the fsw (a schedule, a list of entries or None)."""
    if not faults:
        return []
    from ..core.faults import FaultSchedule, parse_faults

    sched = faults if isinstance(faults, FaultSchedule) else parse_faults(list(faults))
    return sorted({f.start_step(dt) for f in sched.faults
                   if f.name == "node_restart" and f.params.get("node") == "fsw"})


def ground_state_of(logic: Any) -> dict[str, Any]:
    """The ground-settable values of member 0 as /magsat/fsw/status reports them (operator units)."""
    st = logic.status(0)
    return {name: st[_STATUS_KEY.get(name, name)] for name in _COMMANDS}


def reference_run(params: Any, n_steps: int, seed: int | None = None,
                  commands: Iterable[tuple[float, str, Any]] = (), faults: Sequence[Any] | Any = None
                  ) -> dict[str, np.ndarray]:
    """Run n_steps control steps; returns per step k = 0..n: ``q_BN`` (n+1, 4), ``omega_BN_B_rad_s`` (n+1, 3),
    ``boom_length_m`` (n+1,), ``h_wheel_Nms`` (n+1,); per step k = 0..n-1: ``meas`` (n, 4), ``act`` (n, 5);
    ``fsw_restart_steps``."""
    from ..core.faults import FaultSchedule, filter_commands, parse_faults
    from ..core.flight_logic import FlightLogic
    from .plant import Plant

    dt = float(params["control_period_s"])
    sched = None
    if faults:
        sched = faults if isinstance(faults, FaultSchedule) else parse_faults(list(faults))
    cmds, _lost = filter_commands(commands, sched, dt)
    queue = sorted(((max(0, int(math.ceil(t / dt - 1e-9))), name, value) for t, name, value in cmds),
                   key=lambda c: c[0])
    restarts = fsw_restart_steps(sched, dt)
    plant = Plant(params, seed=int(params["seed"]) if seed is None else int(seed), faults=sched)
    logic = FlightLogic(params)
    q = np.empty((n_steps + 1, 4))
    w = np.empty((n_steps + 1, 3))
    boom = np.empty(n_steps + 1)
    h = np.empty(n_steps + 1)
    meas = np.empty((n_steps, 4))
    act = np.empty((n_steps, 5))
    for k in range(n_steps + 1):
        tr = plant.truth()
        q[k], w[k], boom[k], h[k] = tr["q_BN"], tr["omega_BN_B_rad_s"], tr["boom_length_m"], tr["h_wheel_Nms"]
        if k == n_steps:
            break
        if k in restarts:
            state = ground_state_of(logic)
            logic = FlightLogic(params)
            for name in _COMMANDS:
                logic.apply_command(name, state[name])
        while queue and queue[0][0] <= k:
            _, name, value = queue.pop(0)
            logic.apply_command(name, value)
        meas[k] = plant.measure()
        act[k] = logic.step(k * dt, meas[k][None], plant.ephemeris()[None])[0]
        plant.step(act[k])
    return {"q_BN": q, "omega_BN_B_rad_s": w, "boom_length_m": boom, "h_wheel_Nms": h, "meas": meas, "act": act,
            "fsw_restart_steps": np.array(restarts, dtype=int)}
