"""``load_bag(path, topics=None)``: a bag's messages as per-topic, per-field numpy arrays.

The analyses and the gap diagnoser read flight data only through this function. Messages are decoded with the
``rosbags`` CDR deserializer from the definitions stored in the bag itself (so the interface packages need not
be installed), and flattened: nested fields get dotted names (``header.stamp.sec``, ``vector.x``), a fixed-size
numeric array becomes a 2-D array ``(n, k)``, a variable sequence becomes ``(n, k)`` when every message has the
same length and an object array otherwise, strings become ``str`` arrays. Every topic also has ``log_time_ns``
(simulation time as recorded), ``receive_time_ns`` (wall-clock receive time) and ``sequence`` (publisher
sequence number), all int64, and ``t_s`` = ``log_time_ns / 1e9``.
"""
from __future__ import annotations

import operator
import os
from typing import Any, Callable, Iterable, Mapping

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .errors import BagTypeError
from .msgdef import split_definition
from .reader import BagReader, TopicMeta

__all__ = ["load_bag", "typestore_for", "flatten_message", "decoder_for"]


def typestore_for(topics: Iterable[TopicMeta]) -> Any:
    """A rosbags Typestore holding every type whose definition is stored in the bag's schemas."""
    store = get_typestore(Stores.EMPTY)
    types: dict[str, Any] = {}
    for t in topics:
        if t.schema_encoding != "ros2msg" or not t.schema_text:
            continue
        try:
            for name, text in split_definition(t.type, t.schema_text).items():
                types.update(get_types_from_msg(text, name))
        except Exception as exc:  # noqa: BLE001 - rosbags raises its own parse errors
            raise BagTypeError(f"topic {t.name}: cannot parse the stored definition of {t.type} ({exc})") from None
    store.register(types)
    return store


def decoder_for(store: Any, meta: TopicMeta) -> Callable[[bytes], Any]:
    if meta.type not in store.types:
        raise BagTypeError(f"topic {meta.name}: type {meta.type!r} has no stored ros2msg definition in the bag")
    typ = meta.type
    de = store.deserialize_cdr

    def decode(data: bytes) -> Any:
        try:
            return de(data, typ)
        except Exception as exc:  # noqa: BLE001 - rosbags raises SerdeError and struct/index errors
            raise BagTypeError(f"topic {meta.name}: a {typ} message ({len(data)} bytes) does not decode with the "
                               f"bag's definition ({exc})") from None

    return decode


def _field_names(store: Any, typ: str) -> list[str]:
    names = _FIELDS.get((id(store), typ))
    if names is None:
        names = [f for f, _desc in store.fielddefs[typ][1]]
        _FIELDS[(id(store), typ)] = names
    return names


_FIELDS: dict[tuple[int, str], list[str]] = {}


def flatten_message(msg: Any, store: Any, prefix: str = "", out: dict[str, Any] | None = None) -> dict[str, Any]:
    """{dotted field name: value} of one message deserialized by ``store`` (constants are not fields)."""
    if out is None:
        out = {}
    for name in _field_names(store, msg.__msgtype__):
        v = getattr(msg, name)
        key = prefix + name
        if hasattr(v, "__dataclass_fields__") and hasattr(v, "__msgtype__"):
            flatten_message(v, store, key + ".", out)
        else:
            out[key] = v
    return out


def _column(values: list[Any]) -> np.ndarray:
    first = values[0] if values else None
    if isinstance(first, np.ndarray):
        if first.dtype != object and all(isinstance(v, np.ndarray) and v.shape == first.shape for v in values):
            return np.stack(values) if values else np.zeros((0,))
        return _objects(values)
    if isinstance(first, (list, tuple)):
        return _objects(values)
    if isinstance(first, str):
        return np.array(values, dtype=str)
    try:
        return np.asarray(values)
    except (ValueError, TypeError):
        return _objects(values)


def _objects(values: list[Any]) -> np.ndarray:
    arr = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):
        arr[i] = v
    return arr


def load_bag(path: str | os.PathLike[str] | BagReader,
             topics: Iterable[str] | Mapping[str, str] | None = None) -> dict[str, dict[str, np.ndarray]]:
    """Load a bag into ``{topic: {field: array}}`` (see the module docstring).

    ``topics``: names to load (default all), or a mapping ``{name: expected type}``; an unknown topic raises
    UnknownTopicError, a type that differs from the expected one raises BagTypeError.
    """
    reader = path if isinstance(path, BagReader) else BagReader(path)
    expected: Mapping[str, str] = topics if isinstance(topics, Mapping) else {}
    names = reader.check_topics(list(topics) if topics is not None else None)
    names = names if names is not None else sorted(reader.topics)
    for name, typ in expected.items():
        if reader.topics[name].type != typ:
            raise BagTypeError(f"topic {name} in {reader.path} is {reader.topics[name].type}, not {typ}")
    metas = [reader.topics[n] for n in names]
    store = typestore_for(metas)
    decoders = {m.name: decoder_for(store, m) for m in metas}
    fields = {m.name: _empty_fields(store, m.type) for m in metas}
    getters = {n: _row_getter(f) for n, f in fields.items()}
    rows: dict[str, list[tuple[Any, ...]]] = {n: [] for n in names}
    times: dict[str, list[tuple[int, int, int]]] = {n: [] for n in names}
    for m in reader.messages(names):
        rows[m.topic].append(getters[m.topic](decoders[m.topic](m.data)))
        times[m.topic].append((m.log_time_ns, m.receive_time_ns, m.sequence))
    out: dict[str, dict[str, np.ndarray]] = {}
    for n in names:
        tt = np.array(times[n], dtype=np.int64).reshape(-1, 3)
        cols: dict[str, np.ndarray] = {"log_time_ns": tt[:, 0], "receive_time_ns": tt[:, 1], "sequence": tt[:, 2],
                                       "t_s": tt[:, 0] / 1e9}
        if rows[n]:
            for key, values in zip(fields[n], zip(*rows[n])):
                cols[key] = _column(list(values))
        else:
            cols.update({k: np.zeros((0,)) for k in fields[n]})
        out[n] = cols
    return out


def _row_getter(paths: list[str]) -> Callable[[Any], tuple[Any, ...]]:
    """One C-level call per message: operator.attrgetter over every dotted leaf path."""
    if not paths:
        return lambda _msg: ()
    get = operator.attrgetter(*paths)
    if len(paths) == 1:
        return lambda msg: (get(msg),)
    return get  # type: ignore[return-value]


def _empty_fields(store: Any, typ: str, prefix: str = "") -> list[str]:
    """Dotted field names of a type without any message (so an empty topic still lists its fields)."""
    names: list[str] = []
    _consts, fields = store.fielddefs[typ]
    for fname, desc in fields:
        if int(desc[0]) == 2:  # NAME: nested message
            names += _empty_fields(store, desc[1], prefix + fname + ".")
        else:
            names.append(prefix + fname)
    return names
