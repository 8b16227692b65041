"""``magsat bag repair BAG [-o OUT]``: rewrite a damaged bag whole (index, summary, metadata.yaml).

Everything the tolerant reader can read (all complete chunks) is copied message by message, with its schema,
channel metadata (QoS, type hash), times and sequence numbers, into a fresh bag. With ``-o OUT`` the result is
a new bag at OUT (refused if OUT exists). Without it the bag is repaired in place: the new MCAP file takes the
old file's name and the damaged file is kept beside it as ``<name>.damaged`` (not an .mcap, so readers skip it).
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import yaml

from .errors import BagError, BagExistsError
from .reader import BagReader
from .writer import BagWriter

__all__ = ["repair_bag"]


def _qos_list(text: str) -> list[dict[str, Any]]:
    if not text:
        return []
    try:
        v = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return [dict(x) for x in v] if isinstance(v, list) else []


def _copy(reader: BagReader, out: Path, mcap_name: str | None) -> dict[str, Any]:
    custom = reader.custom_data()
    report = {"source": str(reader.path), "was_truncated": reader.truncated,
              "unreadable_tail_bytes": sum(s.unreadable_tail_bytes for s in reader.status),
              "messages": reader.message_count}
    custom["magsat_repair"] = json.dumps(report, sort_keys=True)
    with BagWriter(out, custom_data=custom, mcap_name=mcap_name) as w:
        infos = {}
        for name, t in reader.topics.items():
            infos[name] = w.add_topic(name, t.type, qos_profiles=_qos_list(t.offered_qos_profiles),
                                      type_hash=t.type_hash, definition=(t.schema_encoding, t.schema_text))
        for m in reader.messages():
            w.write(infos[m.topic], m.log_time_ns, m.data, m.receive_time_ns, m.sequence)
    return report


def repair_bag(path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """Repair ``path`` into ``out`` (or in place); returns a report dict."""
    reader = BagReader(path)
    src = Path(path)
    if out is not None:
        if Path(out).exists():
            raise BagExistsError(f"{out} exists already, not overwriting")
        report = _copy(reader, Path(out), None)
        report["output"] = str(out)
        return report
    if src.is_file():
        raise BagError(f"{src} is a single .mcap file: give -o OUT for the repaired bag directory")
    if len(reader.files) != 1:
        raise BagError(f"{src} has {len(reader.files)} .mcap files; in-place repair handles one, give -o OUT")
    old = reader.files[0]
    tmp = src.parent / f".{src.name}.repair-tmp"
    if tmp.exists():
        shutil.rmtree(tmp)
    report = _copy(reader, tmp, old.name)
    damaged = old.with_name(old.name + ".damaged")
    os.replace(old, damaged)
    os.replace(tmp / old.name, old)
    os.replace(tmp / "metadata.yaml", src / "metadata.yaml")
    tmp.rmdir()
    report["output"] = str(src)
    report["damaged_copy"] = str(damaged)
    return report
