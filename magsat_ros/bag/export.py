"""``magsat bag export BAG --topics ... --format csv [-o DIR]``: one CSV per topic from load_bag."""
from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .errors import BagError, BagExistsError
from .load import load_bag

__all__ = ["export_csv", "csv_name"]


def csv_name(topic: str) -> str:
    """'/fsw/actuators' -> 'fsw__actuators.csv'."""
    return topic.strip("/").replace("/", "__") + ".csv"


def _expand(name: str, col: np.ndarray) -> tuple[list[str], list[list[Any]]]:
    """Column headers and per-row values; a 2-D column becomes name[0], name[1], ..."""
    if col.ndim == 2:
        return [f"{name}[{i}]" for i in range(col.shape[1])], col.tolist()
    if col.dtype == object:
        return [name], [[" ".join(map(str, np.asarray(v).ravel().tolist())) if v is not None else ""] for v in col]
    return [name], [[v] for v in col.tolist()]


def export_csv(path: str | os.PathLike[str], topics: Iterable[str] | None, out_dir: str | os.PathLike[str],
               fmt: str = "csv") -> list[str]:
    """Write ``out_dir/<topic>.csv`` for each topic; refuses to overwrite a file. Returns the files written."""
    if fmt != "csv":
        raise BagError(f"--format {fmt!r} is not supported; the only export format is csv")
    data = load_bag(path, list(topics) if topics else None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for topic, cols in data.items():
        f = out / csv_name(topic)
        if f.exists():
            raise BagExistsError(f"{f} exists already, not overwriting")
        headers: list[str] = []
        parts: list[list[list[Any]]] = []
        for name, col in cols.items():
            h, rows = _expand(name, col)
            headers += h
            parts.append(rows)
        n = len(cols["log_time_ns"])
        with open(f, "x", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(headers)
            for i in range(n):
                w.writerow([v for p in parts for v in p[i]])
        written.append(str(f))
    return written
