"""``--digest``: a SHA-256 over every payload, topic by topic, in recorded order.

Definition (so two tools can agree): for each topic, sorted by name, excluding ``exclude``, a SHA-256 of
``name NUL type NUL`` then, for each message in file order, its byte length as 8 bytes little-endian and its
CDR bytes. The bag digest is the SHA-256 of the lines ``name type count topic_hexdigest\\n`` in name order.
Log and receive times are not hashed (only payloads), and the order across topics does not matter (only the
order within each topic), so two deterministic runs with the same seed give the same digest even though the
middleware interleaves topics differently. Excluded by default: ``/rosout`` and ``/parameter_events`` (wall-clock
stamps, node-specific events) and the graph's status streams ``/magsat/plant/status``, ``/magsat/fsw/status`` and
``/magsat/recorder/status``
(also sent on wall-clock seconds).

``collapse_repeats`` (default on): a message whose payload equals the previous one on the same topic counts
once. The lockstep graph re-sends the awaited step's messages byte for byte when a step is slow (retries), so
how many repeats a run holds depends on wall-clock timing; collapsing them keeps the digest a function of the
simulation alone. The only difference it cannot see is a different number of identical consecutive payloads.
"""
from __future__ import annotations

import hashlib
import os
import re
from typing import Any, Iterable

from .reader import BagReader

__all__ = ["bag_digest", "DEFAULT_DIGEST_EXCLUDE"]

# /rosout, /parameter_events: wall-clock stamps, node-specific events. The magsat graph's status streams
# (docs/ROS_INTERFACE.md) are also sent on wall-clock seconds, so their number and content vary between
# otherwise identical lockstep runs.
DEFAULT_DIGEST_EXCLUDE: tuple[str, ...] = ("/rosout", "/parameter_events", "/magsat/plant/status", "/magsat/fsw/status",
                                            "/magsat/recorder/status")


def bag_digest(path: str | os.PathLike[str] | BagReader, exclude: Iterable[str] = DEFAULT_DIGEST_EXCLUDE,
               collapse_repeats: bool = True, exclude_regex: str | None = None) -> dict[str, Any]:
    """Return ``{"sha256": hex, "topics": {name: {"sha256", "count", "repeats"}}, "excluded": [...]}``."""
    reader = path if isinstance(path, BagReader) else BagReader(path)
    skip = set(exclude)
    if exclude_regex:
        rx = re.compile(exclude_regex)
        skip |= {n for n in reader.topics if rx.search(n)}
    names = sorted(n for n in reader.topics if n not in skip)
    hashers = {}
    counts = {n: 0 for n in names}
    repeats = {n: 0 for n in names}
    last: dict[str, bytes] = {}
    for n in names:
        h = hashlib.sha256()
        h.update(n.encode() + b"\0" + reader.topics[n].type.encode() + b"\0")
        hashers[n] = h
    for m in reader.messages(names):
        if collapse_repeats:
            if last.get(m.topic) == m.data:
                repeats[m.topic] += 1
                continue
            last[m.topic] = m.data
        h = hashers[m.topic]
        h.update(len(m.data).to_bytes(8, "little"))
        h.update(m.data)
        counts[m.topic] += 1
    total = hashlib.sha256()
    per: dict[str, dict[str, Any]] = {}
    for n in names:
        hx = hashers[n].hexdigest()
        per[n] = {"sha256": hx, "count": counts[n], "repeats": repeats[n]}
        total.update(f"{n} {reader.topics[n].type} {counts[n]} {hx}\n".encode())
    return {"sha256": total.hexdigest(), "topics": per, "excluded": sorted(skip & set(reader.topics)),
            "collapse_repeats": collapse_repeats}
