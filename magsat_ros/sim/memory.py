"""The batch size a run can hold: members x recorded samples against the memory this machine has available.

``check_batch(n, n_rec)`` raises ``ParameterError`` (one line naming the limit) before anything starts when a
batch of ``n`` members is not a positive integer or would not fit: the recorded arrays (state, measurements,
actuators, flags per sample), the noise block, the fsw state and the structure-of-arrays copies per member,
against ``MemAvailable`` (/proc/meminfo) times ``MEMORY_FRACTION``.
"""
from __future__ import annotations

from typing import Any

from ..core.errors import ParameterError

__all__ = ["check_batch", "bytes_per_member", "available_bytes", "MEMORY_FRACTION"]

MEMORY_FRACTION = 0.8       # share of the available memory a run may plan to use
_NOISE_BLOCK = 4096         # batch.NOISE_BLOCK
_NFS = 620                  # flight_logic.NFS


def bytes_per_member(n_rec: int) -> int:
    """Bytes one member needs: recorded samples (9 state + 4 measurements + 5 actuators + 5 flags + derived
    records, counted twice for the result's copies) plus the noise block (twice, transposed) and the fsw state."""
    per_sample = (9 + 4 + 5 + 5) * 8 * 2 + 16 * 8
    return int(n_rec) * per_sample + _NOISE_BLOCK * 3 * 8 * 2 + _NFS * 8 * 3 + 4096


def available_bytes() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_batch(n: Any, n_rec: int, what: str = "batch") -> int:
    """``n`` as an int if it is a batch size that fits; else ParameterError naming the valid range."""
    avail = available_bytes()
    per = bytes_per_member(n_rec)
    n_max = None if avail is None else max(0, int(avail * MEMORY_FRACTION // per))
    rng = f"[1, {n_max}]" if n_max is not None else "[1, ...)"
    if isinstance(n, bool) or not isinstance(n, int) and not hasattr(n, "__index__"):
        raise ParameterError(f"{what}: {n!r} is not an integer number of members; valid range {rng}")
    n = int(n)
    if n < 1:
        raise ParameterError(f"{what}: {n} members is out of range {rng} (at least one member)")
    if n_max is not None and avail is not None and n > n_max:
        fit = (f"valid range {rng} at this recording length" if n_max >= 1 else
               "not even one member fits at this recording length (record fewer samples)")
        raise ParameterError(f"{what}: {n} members x {n_rec} recorded samples need {n * per / 1e9:.1f} GB, more "
                             f"than {MEMORY_FRACTION:.0%} of the {avail / 1e9:.1f} GB available; {fit}")
    return n
