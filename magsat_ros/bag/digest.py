"""``--digest``: a SHA-256 over every payload, topic by topic, in recorded order.

Definition (so two tools can agree): for each topic, sorted by name, excluding ``exclude``, a SHA-256 of
``name NUL type NUL`` then, for each message in file order, its byte length as 8 bytes little-endian and its
CDR bytes. The bag digest is the SHA-256 of the lines ``name type count topic_hexdigest\\n`` in name order.
Log and receive times are not hashed (only payloads), and the order across topics does not matter (only the
order within each topic), so two deterministic runs with the same seed give the same digest even though the
middleware interleaves topics differently. ``/rosout`` and ``/parameter_events`` are excluded by default:
they carry wall-clock stamps and node-specific events.
"""
from __future__ import annotations

import hashlib
import os
from typing import Any, Iterable

from .reader import BagReader

__all__ = ["bag_digest", "DEFAULT_DIGEST_EXCLUDE"]

DEFAULT_DIGEST_EXCLUDE: tuple[str, ...] = ("/rosout", "/parameter_events")


def bag_digest(path: str | os.PathLike[str] | BagReader,
               exclude: Iterable[str] = DEFAULT_DIGEST_EXCLUDE) -> dict[str, Any]:
    """Return ``{"sha256": hex, "topics": {name: {"sha256", "count"}}, "excluded": [...]}``."""
    reader = path if isinstance(path, BagReader) else BagReader(path)
    skip = set(exclude)
    names = sorted(n for n in reader.topics if n not in skip)
    hashers = {}
    counts = {n: 0 for n in names}
    for n in names:
        h = hashlib.sha256()
        h.update(n.encode() + b"\0" + reader.topics[n].type.encode() + b"\0")
        hashers[n] = h
    for m in reader.messages(names):
        h = hashers[m.topic]
        h.update(len(m.data).to_bytes(8, "little"))
        h.update(m.data)
        counts[m.topic] += 1
    total = hashlib.sha256()
    per: dict[str, dict[str, Any]] = {}
    for n in names:
        hx = hashers[n].hexdigest()
        per[n] = {"sha256": hx, "count": counts[n]}
        total.update(f"{n} {reader.topics[n].type} {counts[n]} {hx}\n".encode())
    return {"sha256": total.hexdigest(), "topics": per, "excluded": sorted(skip & set(reader.topics))}
