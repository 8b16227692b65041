"""``magsat bag info``: what a bag holds (topics, types, counts, rates, duration, loss counters, readability)."""
from __future__ import annotations

import json
import os
from typing import Any

from .digest import bag_digest
from .reader import BagReader

__all__ = ["bag_info", "format_info", "recorder_stats"]

STATS_KEY = "magsat_recorder"


def recorder_stats(reader: BagReader) -> dict[str, Any] | None:
    """The recorder's counters stored in the bag (MCAP metadata record, else metadata.yaml custom_data)."""
    raw = reader.mcap_metadata.get(STATS_KEY, {}).get("value") or reader.custom_data().get(STATS_KEY)
    if not raw:
        return None
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return None


def bag_info(path: str | os.PathLike[str], digest: bool = False, digest_exclude: str | None = None) -> dict[str, Any]:
    """Summary dict of a bag (JSON-ready). Rates are messages per second of log (simulation) time."""
    r = BagReader(path)
    r.compute_topic_times()
    stats = recorder_stats(r) or {}
    st_topics = stats.get("topics", {})
    topics = []
    for name in sorted(r.topics):
        t = r.topics[name]
        span = ((t.last_log_time_ns or 0) - (t.first_log_time_ns or 0)) / 1e9
        qos = t.offered_qos_profiles
        rel = "best_effort" if "best_effort" in qos else ("reliable" if "reliable" in qos else "")
        row: dict[str, Any] = {"name": name, "type": t.type, "count": t.count,
                               "rate_hz": (t.count - 1) / span if t.count > 1 and span > 0 else 0.0,
                               "reliability": rel}
        if name in st_topics:
            s = st_topics[name]
            row.update({k: s.get(k) for k in ("received", "written", "lost", "lost_seq_gaps", "lost_rmw_events",
                                               "missed_before_subscribe")})
        topics.append(row)
    out: dict[str, Any] = {
        "path": str(r.path),
        "storage": "mcap",
        "files": [{"path": os.path.basename(s.path), "size_bytes": s.size_bytes, "complete": s.complete,
                   "chunks": s.chunks, "unreadable_tail_bytes": s.unreadable_tail_bytes, "error": s.error}
                  for s in r.status],
        "truncated": r.truncated,
        "message_count": r.message_count,
        "start_ns": r.start_ns,
        "end_ns": r.end_ns,
        "duration_s": (r.end_ns - r.start_ns) / 1e9,
        "topics": topics,
        "recorder": {k: v for k, v in stats.items() if k != "topics"} if stats else None,
    }
    if digest:
        out["digest"] = bag_digest(r, exclude_regex=digest_exclude)
    return out


def format_info(info: dict[str, Any]) -> str:
    lines = [f"Bag:        {info['path']}",
             "Files:      " + ", ".join(f"{f['path']} ({f['size_bytes']} B{'' if f['complete'] else ', INCOMPLETE'})"
                                       for f in info["files"]),
             f"Messages:   {info['message_count']}",
             f"Duration:   {info['duration_s']:.3f} s (log time)",
             f"Start/end:  {info['start_ns']} .. {info['end_ns']} ns"]
    if info["truncated"]:
        lost = sum(f["unreadable_tail_bytes"] for f in info["files"])
        lines.append(f"TRUNCATED:  writer did not close the bag; {lost} B unreadable tail "
                     "(run `magsat bag repair`)")
    rec = info.get("recorder")
    if rec:
        lines.append(f"Recorder:   received {rec.get('received')}, written {rec.get('written')}, "
                     f"lost {rec.get('lost')}, missed before subscription {rec.get('missed_before_subscribe', 0)} "
                     f"(clock: {rec.get('clock')})")
    w = max([len(t["name"]) for t in info["topics"]] + [5])
    lines.append(f"Topics ({len(info['topics'])}):")
    for t in info["topics"]:
        extra = f"  lost {t['lost']}" if t.get("lost") is not None else ""
        if t.get("missed_before_subscribe"):
            extra += f", missed {t['missed_before_subscribe']} before subscription"
        lines.append(f"  {t['name']:<{w}}  {t['type']:<40} {t['count']:>9}  {t['rate_hz']:10.3f} Hz"
                     f"  {t['reliability']}{extra}")
    if "digest" in info:
        lines.append(f"Digest:     sha256 {info['digest']['sha256']}"
                     f" (excluded: {', '.join(info['digest']['excluded']) or 'none'})")
    return "\n".join(lines)
