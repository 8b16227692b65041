"""rosbag2 bag writer: a directory with ``metadata.yaml`` and one MCAP file (profile ``ros2``).

Layout (rosbag2 Jazzy, metadata version 9), so ``ros2 bag info``, ``ros2 bag play``, Foxglove and ``rosbags``
open it:

* ``<bag>/<bag>_0.mcap`` written with the ``mcap`` library: ``ros2msg`` schemas with full definitions
  (see msgdef.py), ``cdr`` channels whose metadata carries ``offered_qos_profiles`` (YAML) and
  ``topic_type_hash``, zstd-compressed chunks, message indexes, summary and a ``rosbag2`` metadata record.
* ``<bag>/metadata.yaml`` in rosbag2's ``rosbag2_bagfile_information`` form. It is written when the bag
  opens, rewritten on every new topic and at each periodic flush (atomically: temp file + rename), and
  finally at close with the exact counts.

Times per message: ``log_time`` is the time chosen by the caller (the recorder passes simulation time from
``/clock``), ``publish_time`` carries the wall-clock receive time (ns since the Unix epoch) and ``sequence``
the publisher's sequence number modulo 2**32. Crash safety: the MCAP stream is written straight to the OS (no
user-space buffer), chunks are closed when they reach ``chunk_size_bytes`` or at ``flush()``, so a SIGKILL loses
at most the chunk being filled; ``flush(fsync=True)`` also survives power loss.
"""
from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml
from mcap.writer import CompressionType, Writer

from .errors import BagExistsError, BagError
from .msgdef import message_definition, type_hash_rihs01

__all__ = ["BagWriter", "TopicInfo", "qos_dicts_to_yaml", "ROSBAG2_VERSION"]

# libyaml's C emitter when PyYAML has it (about 10x faster: metadata.yaml is rewritten at every flush and new
# topic while a recorder runs); the same YAML document either way
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _yaml_dump(data: Any, **kw: Any) -> str:
    return yaml.dump(data, Dumper=_DUMPER, **kw)

ROSBAG2_VERSION = 9
LIBRARY = "magsat_ros.bag (mcap python writer)"


class _DirectFile:
    """File object for the MCAP writer that hands every write to the OS at once (no user-space buffer)."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        n = 0
        while n < len(view):
            n += os.write(self._fd, view[n:])
        self._pos += n
        return n

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def fsync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


@dataclass
class TopicInfo:
    """One topic (MCAP channel) of a bag."""

    name: str
    type: str
    channel_id: int
    qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_hash: str = ""
    count: int = 0


def qos_dicts_to_yaml(profiles: Sequence[Mapping[str, Any]]) -> str:
    """The ``offered_qos_profiles`` YAML string rosbag2 stores in each MCAP channel's metadata."""
    return yaml.safe_dump([dict(p) for p in profiles], default_flow_style=False, sort_keys=False).strip() if profiles else ""


class BagWriter:
    """Write a rosbag2 MCAP bag. Refuses an existing path. Use as a context manager or call close()."""

    def __init__(self, path: str | os.PathLike[str], *, chunk_size_bytes: int = 1 << 20,
                 compression: str = "zstd", custom_data: Mapping[str, str] | None = None,
                 mcap_name: str | None = None) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagExistsError(f"{self.path} exists already, not overwriting")
        try:
            self.path.mkdir(parents=True)
        except OSError as exc:
            raise BagError(f"cannot create bag directory {self.path}: {exc.strerror}") from None
        self.mcap_name = mcap_name or f"{self.path.name}_0.mcap"
        self._file = _DirectFile(self.path / self.mcap_name)
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in comp:
            raise BagError(f"chunk compression {compression!r} unknown; choose zstd, lz4 or none")
        self._mcap = Writer(self._file, chunk_size=int(chunk_size_bytes), compression=comp[compression])  # type: ignore[arg-type]
        self._mcap.start(profile="ros2", library=LIBRARY)
        self.topics: dict[str, TopicInfo] = {}
        self._schemas: dict[str, int] = {}
        self.custom_data: dict[str, str] = dict(custom_data or {})
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.message_count = 0
        self._closed = False
        self._fsync_thread: threading.Thread | None = None
        self.write_metadata_yaml()

    # ------------------------------------------------------------------ topics and messages
    def add_topic(self, name: str, type_name: str, *, qos_profiles: Sequence[Mapping[str, Any]] = (),
                  type_hash: str = "", definition: tuple[str, str] | None = None) -> TopicInfo:
        """Register a topic (MCAP channel) of ``type_name``; ``definition`` = (encoding, text) overrides lookup."""
        if name in self.topics:
            raise BagError(f"topic {name!r} is already in bag {self.path}")
        if type_name not in self._schemas:
            enc, text = definition if definition is not None else message_definition(type_name)
            self._schemas[type_name] = self._mcap.register_schema(type_name, enc, text.encode("utf-8"))
        type_hash = type_hash or type_hash_rihs01(type_name)
        meta = {"offered_qos_profiles": qos_dicts_to_yaml(qos_profiles), "topic_type_hash": type_hash}
        cid = self._mcap.register_channel(name, "cdr", self._schemas[type_name], meta)
        info = TopicInfo(name, type_name, cid, [dict(p) for p in qos_profiles], type_hash)
        self.topics[name] = info
        self.write_metadata_yaml()
        return info

    def write(self, topic: TopicInfo, log_time_ns: int, data: bytes, receive_time_ns: int = 0,
              sequence: int = 0) -> None:
        """Append one serialized (CDR) message."""
        self._mcap.add_message(topic.channel_id, log_time_ns, data, receive_time_ns, sequence & 0xFFFFFFFF)
        topic.count += 1
        self.message_count += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        if self.end_ns is None or log_time_ns > self.end_ns:
            self.end_ns = log_time_ns

    def flush(self, fsync: bool = False) -> None:
        """Close the chunk being filled (if it holds messages) and hand it to the OS; fsync if asked.

        The fsync runs in a background thread (it releases the GIL), so a slow disk does not stall the caller.
        """
        self._mcap.flush()
        if fsync and (self._fsync_thread is None or not self._fsync_thread.is_alive()):
            self._fsync_thread = threading.Thread(target=self._file.fsync, name="bag-fsync", daemon=True)
            self._fsync_thread.start()

    # ------------------------------------------------------------------ metadata
    def metadata(self) -> dict[str, Any]:
        start = self.start_ns or 0
        duration = max(0, (self.end_ns or 0) - start)
        return {"rosbag2_bagfile_information": {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                    "offered_qos_profiles": t.qos_profiles, "type_description_hash": t.type_hash},
                 "message_count": t.count}
                for t in self.topics.values()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.mcap_name],
            "files": [{"path": self.mcap_name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": self.message_count}],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": "jazzy",
        }}

    def write_metadata_yaml(self) -> None:
        """(Re)write metadata.yaml atomically."""
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(_yaml_dump(self.metadata(), default_flow_style=False, sort_keys=False), encoding="utf-8")
        os.replace(tmp, self.path / "metadata.yaml")

    # ------------------------------------------------------------------ close
    def close(self) -> None:
        """Finish the MCAP file (last chunk, indexes, summary, rosbag2 metadata record) and metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        self._mcap.flush()
        info = self.metadata()["rosbag2_bagfile_information"]
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": _yaml_dump(info, sort_keys=False)})
        for key, value in self.custom_data.items():   # e.g. the recorder's counters, also in metadata.yaml
            self._mcap.add_metadata(key, {"value": value})
        self._mcap.finish()
        if self._fsync_thread is not None:
            self._fsync_thread.join()
        self._file.fsync()
        self._file.close()
        self.write_metadata_yaml()

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def now_ns() -> int:
    return time.time_ns()
