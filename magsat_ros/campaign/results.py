"""The campaign results file: ONE Parquet file (pyarrow), one row per member.

Why Parquet rather than NetCDF: the per-member record is a mix of scalars (seed, drawn inputs, metrics) and
equal-length time series; Parquet holds both in one table (list columns), is read by pandas, polars, DuckDB
and Arrow in any language, and pyarrow is a single wheel (NetCDF needs netCDF4/HDF5 or xarray+h5netcdf).

Columns (``<x>`` is a key or name):

- ``member`` (int64, 0-based), ``sim_seed`` (int64: the seed of the member's sensor noise);
- ``input.<key>`` (float64): the drawn value of each dispersed key, in the key's unit;
- ``metric.<name>`` (float64 or int64): per-member summary figures (unit in the name);
- ``series.t_s`` (list<float64>): the sample times, s since the epoch (the same in every row);
- ``series.<name>`` (list<float64> or list<bool>): the member's time series (``run.SERIES``), one element per
  ``series.t_s`` sample (every ``record_every``-th control step).

The schema metadata key ``magsat.campaign`` holds JSON: ``format`` (``FORMAT``), the spec (as YAML mapping),
the dispersion verification report, the series units, scheduler, batches and wall time.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ResultsError
from .run import SERIES, BatchOutput, CampaignRun
from .spec import CampaignSpec, spec_from_dict

__all__ = ["FORMAT", "META_KEY", "write_results", "read_results", "CampaignResults"]

FORMAT = "magsat-campaign-1"
META_KEY = b"magsat.campaign"


def write_results(run: CampaignRun, path: str | Path) -> Path:
    """Write the campaign's members to one Parquet file at ``path`` (parent directories are made)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    o = run.output
    m = len(o.member)
    cols: dict[str, Any] = {"member": pa.array(o.member, pa.int64()), "sim_seed": pa.array(o.sim_seed, pa.int64())}
    for k, v in o.inputs.items():
        cols[f"input.{k}"] = pa.array(v, pa.float64())
    for k, v in o.metrics.items():
        cols[f"metric.{k}"] = pa.array(v)
    t = o.t_s.size
    cols["series.t_s"] = pa.FixedSizeListArray.from_arrays(pa.array(np.tile(o.t_s, m), pa.float64()), t)
    for k, v in o.series.items():
        flat = pa.array(np.ascontiguousarray(v).reshape(-1), pa.from_numpy_dtype(v.dtype))
        cols[f"series.{k}"] = pa.FixedSizeListArray.from_arrays(flat, t)
    meta = {"format": FORMAT, "spec": run.spec.as_dict(), "verification": run.verification,
            "series_units": {k: u for k, (u, _) in SERIES.items()}, "scheduler": run.scheduler,
            "batches": run.n_batches, "wall_s": run.wall_s}
    table = pa.table(cols).replace_schema_metadata({META_KEY: json.dumps(meta).encode()})
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, p, compression="zstd")
    return p


class CampaignResults:
    """A results file read back: ``.output`` (BatchOutput with every member), ``.meta``, ``.spec``."""

    def __init__(self, output: BatchOutput, meta: dict[str, Any]) -> None:
        self.output = output
        self.meta = meta

    @property
    def spec(self) -> CampaignSpec:
        return spec_from_dict(self.meta["spec"])

    def member(self, k: int) -> BatchOutput:
        idx = np.nonzero(self.output.member == k)[0]
        if idx.size != 1:
            raise ResultsError(f"member {k} is not in the results file (members 0..{len(self.output.member) - 1})")
        return self.output.take(idx)


def read_results(path: str | Path) -> CampaignResults:
    """Read a file written by ``write_results``; ResultsError (one line) if missing or not a campaign file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = Path(path)
    if not p.is_file():
        raise ResultsError(f"{path}: no such results file")
    try:
        table = pq.read_table(p)
    except (pa.ArrowInvalid, OSError) as exc:
        raise ResultsError(f"{path}: not a Parquet file ({str(exc).splitlines()[0]})") from None
    raw = (table.schema.metadata or {}).get(META_KEY)
    meta = json.loads(raw) if raw else {}
    if meta.get("format") != FORMAT:
        raise ResultsError(f"{path}: not a magsat campaign results file (format {meta.get('format')!r}, "
                           f"expected {FORMAT!r})")

    def col(name: str) -> np.ndarray:
        return table.column(name).combine_chunks().to_numpy(zero_copy_only=False)

    def series(name: str) -> np.ndarray:
        c = table.column(name).combine_chunks()
        return c.flatten().to_numpy(zero_copy_only=False).reshape(len(c), c.type.list_size)

    names = table.column_names
    out = BatchOutput(
        member=col("member"), sim_seed=col("sim_seed"),
        inputs={n[6:]: col(n) for n in names if n.startswith("input.")},
        metrics={n[7:]: col(n) for n in names if n.startswith("metric.")},
        series={n[7:]: series(n) for n in names if n.startswith("series.") and n != "series.t_s"},
        t_s=series("series.t_s")[0] if table.num_rows else np.zeros(0))
    return CampaignResults(out, meta)
