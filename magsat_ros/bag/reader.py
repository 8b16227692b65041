"""Tolerant rosbag2/MCAP reader: the one way the project reads bags (info, export, load_bag, replay, repair).

A complete file (closed by its writer) is opened from its summary section; a file without one (writer killed)
is scanned record by record. It accepts a rosbag2 directory (``metadata.yaml`` + ``.mcap`` files) or a single ``.mcap`` file and reads the
records sequentially with the ``mcap`` library, in file order (= the recorder's receive order). It does not need
the summary section, so a bag whose writer was killed (SIGKILL, power loss) still opens: reading stops at the
first record that is incomplete or fails its CRC, which loses at most the chunk the writer was filling. What was
lost is reported (``truncated``, ``unreadable_tail_bytes``); ``magsat bag repair`` rewrites such a bag whole.
"""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from .errors import NotABagError, UnknownTopicError

__all__ = ["BagReader", "BagMessage", "TopicMeta", "FileStatus", "open_bag"]

MCAP_MAGIC = b"\x89MCAP0\r\n"


class BagMessage(NamedTuple):
    """One message as stored: CDR bytes plus its times (ns) and publisher sequence number."""

    topic: str
    log_time_ns: int
    receive_time_ns: int
    sequence: int
    data: bytes


@dataclass
class TopicMeta:
    """A topic of the bag: its type, schema, QoS and the number of readable messages."""

    name: str
    type: str
    schema_encoding: str
    schema_text: str
    offered_qos_profiles: str = ""
    type_hash: str = ""
    count: int = 0
    first_log_time_ns: int | None = None
    last_log_time_ns: int | None = None


@dataclass
class FileStatus:
    """How much of one .mcap file could be read."""

    path: str
    size_bytes: int
    complete: bool = False          # footer reached: the writer closed the file
    readable_bytes: int = 0         # bytes up to the end of the last complete record
    chunks: int = 0
    error: str = ""

    @property
    def unreadable_tail_bytes(self) -> int:
        return self.size_bytes - self.readable_bytes


def _resolve_files(path: Path) -> tuple[list[Path], dict[str, Any] | None]:
    if not path.exists():
        raise NotABagError(f"{path}: no such bag (neither a directory nor an .mcap file)")
    if path.is_file():
        with open(path, "rb") as f:
            if f.read(8) != MCAP_MAGIC:
                raise NotABagError(f"{path}: not an MCAP file (bad magic); expected a rosbag2 directory or .mcap file")
        return [path], None
    meta: dict[str, Any] | None = None
    meta_path = path / "metadata.yaml"
    if meta_path.is_file():
        try:
            loaded = yaml.safe_load(meta_path.read_text(encoding="utf-8"))
            meta = loaded.get("rosbag2_bagfile_information") if isinstance(loaded, dict) else None
        except yaml.YAMLError:
            meta = None
        if meta is not None and meta.get("storage_identifier", "mcap") != "mcap":
            raise NotABagError(f"{path}: storage {meta.get('storage_identifier')!r} is not supported (only mcap)")
    files: list[Path] = []
    if meta and meta.get("relative_file_paths"):
        files = [path / p for p in meta["relative_file_paths"] if (path / p).is_file()]
    if not files:
        files = sorted(path.glob("*.mcap"))
    if not files:
        raise NotABagError(f"{path}: not a bag (no .mcap files in the directory)")
    for f in files:
        with open(f, "rb") as fh:
            if fh.read(8) != MCAP_MAGIC:
                raise NotABagError(f"{f}: not an MCAP file (bad magic)")
    return files, meta


class BagReader:
    """Read a bag. ``topics`` and ``files`` are known after construction (one scan of the records)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.files, self.rosbag2_metadata = _resolve_files(self.path)
        self.topics: dict[str, TopicMeta] = {}
        self.status: list[FileStatus] = []
        self.mcap_metadata: dict[str, dict[str, str]] = {}
        self._file_spans: list[tuple[int, int]] = []
        self._scan()

    # ------------------------------------------------------------------ properties
    @property
    def truncated(self) -> bool:
        return any(not s.complete for s in self.status)

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    @property
    def start_ns(self) -> int:
        ts = [t.first_log_time_ns for t in self.topics.values() if t.first_log_time_ns is not None]
        ts += [a for a, _b in self._file_spans]
        return min(ts) if ts else 0

    @property
    def end_ns(self) -> int:
        ts = [t.last_log_time_ns for t in self.topics.values() if t.last_log_time_ns is not None]
        ts += [b for _a, b in self._file_spans]
        return max(ts) if ts else 0

    def compute_topic_times(self) -> None:
        """Fill every topic's exact first/last log time (one pass; the summary path does not know them)."""
        if all(t.first_log_time_ns is not None or t.count == 0 for t in self.topics.values()):
            return
        for m in self.messages():
            t = self.topics[m.topic]
            if t.first_log_time_ns is None or m.log_time_ns < t.first_log_time_ns:
                t.first_log_time_ns = m.log_time_ns
            if t.last_log_time_ns is None or m.log_time_ns > t.last_log_time_ns:
                t.last_log_time_ns = m.log_time_ns

    def custom_data(self) -> dict[str, str]:
        cd = (self.rosbag2_metadata or {}).get("custom_data") or {}
        return {str(k): str(v) for k, v in cd.items()}

    # ------------------------------------------------------------------ scanning
    def _records(self, f: Path, status: FileStatus | None) -> Iterator[Any]:
        """Records of one file in order, chunks broken up; stops quietly at the first damaged record."""
        with open(f, "rb") as fh:
            reader = StreamReader(fh, emit_chunks=True, validate_crcs=True, record_size_limit=1 << 32)
            it = reader.records
            while True:
                try:
                    rec = next(it)
                    if isinstance(rec, Chunk):
                        inner = breakup_chunk(rec, validate_crc=True)
                except StopIteration:
                    if status is not None:
                        status.complete = True
                        status.readable_bytes = status.size_bytes
                    return
                except (McapError, struct.error, ValueError, EOFError, OSError, MemoryError) as exc:
                    # ValueError covers zstandard.ZstdError, CRC mismatch and UTF-8 decode errors
                    if status is not None:
                        status.error = f"{type(exc).__name__}: {exc}"[:200]
                    return
                if status is not None:
                    status.readable_bytes = fh.tell()  # end of the last complete record
                if isinstance(rec, Chunk):
                    if status is not None:
                        status.chunks += 1
                    yield from inner
                else:
                    if isinstance(rec, Footer) and status is not None:
                        status.complete = True
                    yield rec

    def _from_summary(self, f: Path) -> bool:
        """Complete file: topics and counts from its summary section (no pass over the messages)."""
        try:
            with open(f, "rb") as fh:
                reader = make_reader(fh)
                summary = reader.get_summary()
                if summary is None or summary.statistics is None:
                    return False
                meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
                chunks = len(summary.chunk_indexes)
        except (McapError, struct.error, ValueError, EOFError, OSError):
            return False
        for cid, ch in summary.channels.items():
            t = self._topic_for(ch, summary.schemas)
            t.count += summary.statistics.channel_message_counts.get(cid, 0)
        if summary.statistics.message_count:
            self._file_spans.append((summary.statistics.message_start_time, summary.statistics.message_end_time))
        self.mcap_metadata.update(meta)
        size = f.stat().st_size
        self.status.append(FileStatus(str(f), size, complete=True, readable_bytes=size, chunks=chunks))
        return True

    def _scan(self) -> None:
        for f in self.files:
            if self._from_summary(f):
                continue
            st = FileStatus(str(f), f.stat().st_size)
            schemas: dict[int, Schema] = {}
            chans: dict[int, TopicMeta] = {}
            for rec in self._records(f, st):
                if isinstance(rec, Message):
                    t = chans.get(rec.channel_id)
                    if t is None:
                        continue
                    t.count += 1
                    if t.first_log_time_ns is None or rec.log_time < t.first_log_time_ns:
                        t.first_log_time_ns = rec.log_time
                    if t.last_log_time_ns is None or rec.log_time > t.last_log_time_ns:
                        t.last_log_time_ns = rec.log_time
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    chans[rec.id] = self._topic_for(rec, schemas)
                elif isinstance(rec, Metadata):
                    self.mcap_metadata[rec.name] = dict(rec.metadata)
            self.status.append(st)

    def _topic_for(self, ch: Channel, schemas: dict[int, Schema]) -> TopicMeta:
        t = self.topics.get(ch.topic)
        if t is None:
            sc = schemas.get(ch.schema_id)
            t = TopicMeta(ch.topic, sc.name if sc else "", sc.encoding if sc else "",
                          sc.data.decode("utf-8", "replace") if sc else "",
                          ch.metadata.get("offered_qos_profiles", ""), ch.metadata.get("topic_type_hash", ""))
            self.topics[ch.topic] = t
        return t

    # ------------------------------------------------------------------ messages
    def check_topics(self, topics: Iterable[str] | None) -> list[str] | None:
        """Validate a topic selection; raise UnknownTopicError naming the bad topic and the bag's topics."""
        if topics is None:
            return None
        sel = list(topics)
        for t in sel:
            if t not in self.topics:
                raise UnknownTopicError(f"topic {t!r} is not in {self.path}; topics: {', '.join(sorted(self.topics))}")
        return sel

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Every readable message in file order (optionally only ``topics``)."""
        sel = self.check_topics(topics)
        wanted = None if sel is None else set(sel)
        for f in self.files:
            names: dict[int, str] = {}
            for rec in self._records(f, None):
                if isinstance(rec, Message):
                    name = names.get(rec.channel_id)
                    if name is not None and (wanted is None or name in wanted):
                        yield BagMessage(name, rec.log_time, rec.publish_time, rec.sequence, rec.data)
                elif isinstance(rec, Channel):
                    names[rec.id] = rec.topic


def open_bag(path: str | os.PathLike[str]) -> BagReader:
    """Open a bag for reading (raises NotABagError / BagCorruptError with one clear line)."""
    return BagReader(path)
