"""Campaign execution: members in batches through ``magsat_ros.sim.simulate``, locally or on a Dask cluster.

One batch = one ``simulate`` call (members step together in the fused kernel) = one Dask task. A member's
arrays depend only on its own seed and drawn inputs (``simulate`` runs members independently and a batch
member is bit-identical to a single run), so the batching, the scheduler and the worker do not change any
result: local run == Dask run == ``rerun_member`` bit for bit.

Per-member time series kept (leading member axis, one sample every ``record_every`` control steps, ``t_s``):
``SERIES`` below. Per-member metrics: ``SimResult.summary()``'s member figures plus the pitch-axis drift
figures (``pitch_axis_excursion_*``: angle between +y_B and the negative orbit normal NON).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..core.params import Params
from ..sim import SimResult, simulate
from ..sim.results import dcm_from_quat_np
from .errors import CampaignError
from .sampling import MemberDraw, draw_members, member_draw
from .spec import CampaignSpec
from .verify import verify_dispersions

__all__ = ["SERIES", "BatchOutput", "CampaignRun", "run_batch", "run_campaign", "rerun_member",
           "pitch_axis_excursion_rad", "connect"]

# name -> (unit, dtype) of each per-member time series kept in the results file
SERIES: dict[str, tuple[str, str]] = {
    "ra_rel_non_rad": ("rad", "float64"), "dec_rel_non_rad": ("rad", "float64"),
    "pitch_axis_excursion_rad": ("rad", "float64"),
    "yaw_rad": ("rad", "float64"), "roll_rad": ("rad", "float64"), "pitch_rad": ("rad", "float64"),
    "wheel_speed_rpm": ("rpm", "float64"), "boom_length_m": ("m", "float64"),
    "dump_active": ("bool", "bool"), "coil_firing_x": ("bool", "bool"), "coil_firing_y": ("bool", "bool"),
    "coil_firing_z": ("bool", "bool"),
}
_DEG = 180.0 / math.pi
_S_PER_DAY = 86400.0


def pitch_axis_excursion_rad(res: SimResult) -> np.ndarray:
    """(B, T) angle between the body pitch axis +y_B and NON = -h/|h| (h = r x v), atan2(|y x n|, y.n)."""
    y_b = dcm_from_quat_np(res.q_BN)[..., 1, :]                       # +y_B in N, (B, T, 3)
    h = np.cross(res.env["r_N_m"], res.env["v_N_m_s"])
    non = -h / np.linalg.norm(h, axis=-1, keepdims=True)              # (T, 3)
    cross = np.linalg.norm(np.cross(y_b, non[None]), axis=-1)
    dot = np.einsum("btk,tk->bt", y_b, non)
    return np.arctan2(cross, dot)


@dataclass
class BatchOutput:
    """One batch's (or a whole campaign's) members: every array has a leading member axis (except t_s)."""

    member: np.ndarray                       # (M,) int64
    sim_seed: np.ndarray                     # (M,) int64
    inputs: dict[str, np.ndarray]            # dispersed key -> (M,) drawn value
    metrics: dict[str, np.ndarray]           # metric name -> (M,)
    series: dict[str, np.ndarray]            # SERIES name -> (M, T)
    t_s: np.ndarray                          # (T,)

    @staticmethod
    def concat(parts: Sequence["BatchOutput"]) -> "BatchOutput":
        if not parts:
            raise CampaignError("no batches to combine")
        for p in parts[1:]:
            if not np.array_equal(p.t_s, parts[0].t_s):
                raise CampaignError("batches disagree on the time grid t_s")
        cat = np.concatenate
        out = BatchOutput(member=cat([p.member for p in parts]), sim_seed=cat([p.sim_seed for p in parts]),
                          inputs={k: cat([p.inputs[k] for p in parts]) for k in parts[0].inputs},
                          metrics={k: cat([p.metrics[k] for p in parts]) for k in parts[0].metrics},
                          series={k: cat([p.series[k] for p in parts]) for k in parts[0].series},
                          t_s=parts[0].t_s)
        order = np.argsort(out.member, kind="stable")
        return out.take(order)

    def take(self, idx: Any) -> "BatchOutput":
        return BatchOutput(member=self.member[idx], sim_seed=self.sim_seed[idx],
                           inputs={k: v[idx] for k, v in self.inputs.items()},
                           metrics={k: v[idx] for k, v in self.metrics.items()},
                           series={k: v[idx] for k, v in self.series.items()}, t_s=self.t_s)


def _metrics(res: SimResult, exc_rad: np.ndarray) -> dict[str, np.ndarray]:
    members = res.summary()["members"]
    names = [k for k in members[0] if k != "seed"]
    out = {k: np.array([m[k] for m in members]) for k in names}
    exc_deg = exc_rad * _DEG
    t_day = res.t_s / _S_PER_DAY
    out["pitch_axis_excursion_max_deg"] = np.max(exc_deg, axis=1)
    out["pitch_axis_excursion_final_deg"] = exc_deg[:, -1]
    # least-squares slope of the excursion over the run (deg/day): the drift rate. One 1-D dot product per
    # member (a batched matrix product may round differently with the batch shape; members must not depend on it)
    tc = t_day - t_day.mean()
    denom = float(np.dot(tc, tc))
    out["pitch_axis_drift_rate_deg_day"] = np.array(
        [float(np.dot(row - row.mean(), tc)) / denom if denom > 0 else 0.0 for row in exc_deg])
    return out


def _run_draws(params: Params, spec: CampaignSpec, draws: Sequence[MemberDraw]) -> BatchOutput:
    ov = {k: np.array([d.inputs[k] for d in draws]) for k in spec.keys}
    res = simulate(params, spec.days, seeds=[d.sim_seed for d in draws], member_overrides=ov,
                   record_every=spec.record_every, batch=len(draws))
    exc = pitch_axis_excursion_rad(res)
    e = res.euler_BO_rad
    series = {"ra_rel_non_rad": res.ra_rel_non_rad, "dec_rel_non_rad": res.dec_rel_non_rad,
              "pitch_axis_excursion_rad": exc, "yaw_rad": e[..., 0], "roll_rad": e[..., 1], "pitch_rad": e[..., 2],
              "wheel_speed_rpm": res.wheel_speed_rpm, "boom_length_m": res.boom_length_m,
              "dump_active": res.dump_active, "coil_firing_x": res.coil_firing[..., 0],
              "coil_firing_y": res.coil_firing[..., 1], "coil_firing_z": res.coil_firing[..., 2]}
    series = {k: np.ascontiguousarray(v, dtype=SERIES[k][1]) for k, v in series.items()}
    return BatchOutput(member=np.array([d.member for d in draws], dtype=np.int64),
                       sim_seed=np.array([d.sim_seed for d in draws], dtype=np.int64),
                       inputs={k: v.astype(np.float64) for k, v in ov.items()}, metrics=_metrics(res, exc),
                       series=series, t_s=np.asarray(res.t_s, dtype=np.float64))


def run_batch(params: Params, spec: CampaignSpec, members: Sequence[int]) -> BatchOutput:
    """Run the given members (one ``simulate`` call). Top-level and picklable: this is the Dask task."""
    return _run_draws(params, spec, draw_members(spec, members))


@dataclass
class CampaignRun:
    spec: CampaignSpec
    output: BatchOutput
    verification: dict[str, Any]
    scheduler: str                           # "local" or the Dask scheduler address
    wall_s: float
    n_batches: int
    meta: dict[str, Any] = field(default_factory=dict)


def connect(scheduler: Any, timeout_s: float) -> Any:
    """A ``distributed.Client`` for an address ``tcp://HOST:PORT`` (or pass a Client/LocalCluster through)."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - pinned in requirements.txt
        raise CampaignError(f"--scheduler needs the 'distributed' package ({exc})") from None
    if isinstance(scheduler, Client):
        return scheduler
    if not isinstance(scheduler, str) or "://" not in scheduler:
        if hasattr(scheduler, "scheduler_address"):
            return Client(scheduler)
        raise CampaignError(f"--scheduler: expected an address like tcp://HOST:PORT, got {scheduler!r}")
    try:
        return Client(scheduler, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as exc:
        raise CampaignError(f"--scheduler: cannot connect to the Dask scheduler at {scheduler} ({exc})") from None


def run_campaign(spec: CampaignSpec, scheduler: Any = None,
                 progress: Callable[[int, int], None] | None = None) -> CampaignRun:
    """Draw, verify and run every member; ``scheduler`` None = local batches, else a Dask address or Client."""
    t0 = time.perf_counter()
    params = spec.params()
    draws = draw_members(spec)
    verification = verify_dispersions(spec, params, draws)
    ids = list(range(spec.members))
    batches = [ids[i:i + spec.batch_size] for i in range(0, len(ids), spec.batch_size)]
    parts: list[BatchOutput] = []
    if scheduler is None:
        where = "local"
        for i, b in enumerate(batches):
            parts.append(_run_draws(params, spec, [draws[k] for k in b]))
            if progress is not None:
                progress(i + 1, len(batches))
    else:
        from distributed import as_completed

        client = connect(scheduler, float(params["campaign_dask_connect_timeout_s"]))
        where = str(client.scheduler.address)
        try:
            futures = [client.submit(run_batch, params, spec, b, pure=False) for b in batches]
            done = 0
            for fut in as_completed(futures):
                fut.result()                       # re-raises a worker's exception here
                done += 1
                if progress is not None:
                    progress(done, len(batches))
            parts = client.gather(futures)
        finally:
            if client is not scheduler:
                client.close()
    out = BatchOutput.concat(parts)
    return CampaignRun(spec=spec, output=out, verification=verification, scheduler=where,
                       wall_s=time.perf_counter() - t0, n_batches=len(batches))


def rerun_member(spec: CampaignSpec, member: int) -> BatchOutput:
    """Member ``member`` alone (a batch of one), from the spec and the campaign seed only."""
    return _run_draws(spec.params(), spec, [member_draw(spec, member)])
