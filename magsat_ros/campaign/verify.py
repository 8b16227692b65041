"""Proof, before a campaign runs, that every dispersion varies and really reaches the simulation.

A dispersion that is silently not applied is the classic Monte Carlo failure. Two checks per dispersed key:

1. *It varies*: the drawn values of the members are not all equal (any campaign of two or more members).
2. *It reaches the per-member simulation*: ``simulate`` takes the environment table (orbit, atmosphere
   model, field), the panel geometry and the time step from the FIRST member's parameters only, so a key
   that changes those cannot be dispersed (it would be applied to member 0 and dropped for the others).
   The key must leave them unchanged between its smallest and largest draw, AND a short probe run
   (``campaign_probe_duration_s``) with all other inputs nominal must differ bitwise between those two
   draws. A key the simulator ignores (or ignores with these switches, e.g. an SRP area with SRP off)
   fails the probe and is reported as an error, never dropped.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..core.dynamics import panel_geometry
from ..core.environment import build_environment
from ..core.params import Params
from ..sim import simulate
from ..sim.plant import SPECIAL_OVERRIDES, pack_environment
from .errors import DispersionNotAppliedError
from .sampling import MemberDraw
from .spec import CampaignSpec, nominal_value

__all__ = ["verify_dispersions", "nominal_value"]


def _shared_inputs(p: Params, t_s: np.ndarray) -> list[np.ndarray]:
    env = pack_environment(build_environment(p, t_s))
    geom = [np.atleast_1d(np.asarray(g, dtype=float)).ravel() for g in panel_geometry(p)]
    steps = np.array([p["control_period_s"], p["dynamics_substeps"]], dtype=float)
    return [env, steps, *geom]


def _same(a: Sequence[np.ndarray], b: Sequence[np.ndarray]) -> bool:
    return len(a) == len(b) and all(x.shape == y.shape and np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b))


def verify_dispersions(spec: CampaignSpec, params: Params, draws: Sequence[MemberDraw]) -> dict[str, Any]:
    """Run both checks for every dispersed key; return {key: {min, max, distinct}}; raise on the first failure."""
    keys = spec.keys
    report: dict[str, Any] = {}
    lo_hi: dict[str, tuple[float, float]] = {}
    for key in keys:
        vals = np.array([d.inputs[key] for d in draws])
        distinct = int(np.unique(vals).size)
        if len(draws) > 1 and distinct < 2:
            raise DispersionNotAppliedError(f"dispersions.{key}: all {len(draws)} members drew the same value "
                                            f"{vals[0]!r}; the dispersion does not vary")
        lo, hi = (float(vals.min()), float(vals.max())) if len(draws) > 1 else \
            (nominal_value(params, key), float(vals[0]))
        lo_hi[key] = (lo, hi)
        report[key] = {"min": float(vals.min()), "max": float(vals.max()), "distinct_values": distinct}

    probe_s = float(params["campaign_probe_duration_s"])
    dt = float(params["control_period_s"])
    t_probe = np.array([0.0, 0.5 * dt, probe_s])
    shared0 = _shared_inputs(params, t_probe)
    for key in keys:
        if key in SPECIAL_OVERRIDES:
            continue
        for v in lo_hi[key]:
            if not _same(_shared_inputs(params.replace(**{key: v}), t_probe), shared0):
                raise DispersionNotAppliedError(
                    f"dispersions.{key}: changes the environment table, panel geometry or time step, which "
                    f"simulate() shares across a batch (taken from the first member); it cannot be dispersed")

    # probe run: member 2i has key i at its smallest draw, member 2i+1 at its largest, all else nominal
    n = 2 * len(keys)
    ov = {k: np.full(n, nominal_value(params, k)) for k in keys}
    for i, k in enumerate(keys):
        ov[k][2 * i], ov[k][2 * i + 1] = lo_hi[k]
    n_steps = max(1, int(round(probe_s / dt)))
    res = simulate(params, n_steps * dt / 86400.0, seeds=[int(params["seed"])], member_overrides=ov,
                   record_every=n_steps, batch=n)
    arrays = res.arrays()
    per_member = [k for k, a in arrays.items() if isinstance(a, np.ndarray) and a.ndim >= 1 and a.shape[0] == n
                  and k not in ("seeds", "t_s") and not k.startswith("env_")]
    for i, k in enumerate(keys):
        a = [np.asarray(arrays[name][2 * i]) for name in per_member]
        b = [np.asarray(arrays[name][2 * i + 1]) for name in per_member]
        if _same(a, b):
            raise DispersionNotAppliedError(
                f"dispersions.{k}: a {probe_s:g} s run is bit-identical at {lo_hi[k][0]!r} and {lo_hi[k][1]!r}; "
                f"the simulator ignores this key with these settings")
        report[k]["probe_changes_run"] = True
    return report
