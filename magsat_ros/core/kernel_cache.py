"""Freshness of the engine's compiled-kernel cache (numba's *.nbi/*.nbc files in __pycache__); numpy- and
numba-free, so that the package's build step can use it too.

numba's on-disk cache checks only the source file of the cached function itself, not the functions it calls in
other modules. The engine's kernels call across core/ and sim/ (including the environment layer's torque
kernels), so a marker in core/__pycache__ records the state of every .py file of core/ and sim/ when the cache was
written; when any of them changes, the engine's cached machine code is dropped before it is loaded.

The marker holds a content hash of those files (``engine_sources_stamp``), so that it stays valid when the package
is copied (an install space keeps the contents, not always the modification times). A marker in the earlier form
(names, modification times in ns and sizes) is accepted while it still matches.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

MARKER = Path("core") / "__pycache__" / "engine_numba_deps.stamp"
SOURCE_DIRS = ("core", "sim")
#: the cached modules whose kernels call into other modules: (directory, module-name patterns)
ENGINE_CACHES = (("core", ("frames", "dynamics", "sensors", "flight_logic")), ("sim", ("*",)))
CACHE_SUFFIXES = (".nbi", ".nbc")


def _sources(pkg: Path) -> list[Path]:
    return [f for d in SOURCE_DIRS for f in sorted((pkg / d).glob("*.py"))]


def engine_sources_stamp(pkg: Path) -> str:
    """sha256 over the names and contents of core/*.py and sim/*.py under the package directory ``pkg``."""
    h = hashlib.sha256()
    for f in _sources(pkg):
        h.update(f"{f.parent.name}/{f.name}\0".encode())
        h.update(f.read_bytes())
        h.update(b"\0")
    return "sha256:" + h.hexdigest()


def _legacy_stamp(pkg: Path) -> str:
    return "|".join(f"{f.name}:{f.stat().st_mtime_ns}:{f.stat().st_size}" for f in _sources(pkg))


def cache_is_fresh(pkg: Path) -> bool:
    """True when the marker under ``pkg`` matches its core/ and sim/ sources (the engine caches may be loaded)."""
    marker = pkg / MARKER
    if not marker.is_file():
        return False
    text = marker.read_text()
    return text == (engine_sources_stamp(pkg) if text.startswith("sha256:") else _legacy_stamp(pkg))


def engine_cache_files(pkg: Path) -> list[Path]:
    out: list[Path] = []
    for d, names in ENGINE_CACHES:
        for n in names:
            out += [f for f in (pkg / d / "__pycache__").glob(f"{n}.*") if f.suffix in CACHE_SUFFIXES]
    return out


def write_marker(pkg: Path) -> None:
    marker = pkg / MARKER
    marker.parent.mkdir(parents=True, exist_ok=True)
    tmp = marker.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(engine_sources_stamp(pkg))
    tmp.replace(marker)


def invalidate_stale(pkg: Path) -> None:
    """Drop the engine's cached machine code under ``pkg`` unless the marker matches the sources, then mark them."""
    try:
        if cache_is_fresh(pkg):
            return
        for f in engine_cache_files(pkg):
            f.unlink(missing_ok=True)
        write_marker(pkg)
    except OSError:        # read-only install: the caches there cannot go stale either
        pass
