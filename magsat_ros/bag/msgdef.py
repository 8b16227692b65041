"""Full message definitions (``ros2msg`` schema text, dependencies included) as rosbag2 writes them.

rosbag2's local message definition source reads ``share/<pkg>/msg/<Name>.msg`` from the ament index and appends
every dependency once, depth first, each after a separator line of 80 ``=`` and ``MSG: <pkg>/<Name>``. This
module does the same from the installed interface packages (``AMENT_PREFIX_PATH`` and this interpreter's
prefix), using the ``rosbags`` .msg parser to find the dependencies. A type with no .msg on disk falls back to
the ``rosbags`` Jazzy type store's generated definition; a type known to neither raises BagTypeError.
"""
from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .errors import BagTypeError

__all__ = ["message_definition", "SEPARATOR", "split_definition", "type_hash_rihs01"]

SEPARATOR = "=" * 80 + "\n"


def _prefixes() -> list[Path]:
    out: list[Path] = []
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if p:
            out.append(Path(p))
    out.append(Path(sys.prefix))
    return out


def _find_msg_file(type_name: str) -> Path | None:
    pkg, _, name = _split(type_name)
    for prefix in _prefixes():
        f = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if f.is_file():
            return f
    return None


def _split(type_name: str) -> tuple[str, str, str]:
    """'pkg/msg/Name' or 'pkg/Name' -> (pkg, 'msg', Name)."""
    parts = type_name.split("/")
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    raise BagTypeError(f"message type {type_name!r} is not of the form pkg/msg/Name")


def _dependencies(text: str, type_name: str) -> list[str]:
    """Direct dependencies (pkg/msg/Name) of one .msg text, in field order."""
    types = get_types_from_msg(text, type_name)
    deps: list[str] = []

    def walk(desc: tuple) -> None:  # (Nodetype, payload)
        kind = int(desc[0])
        if kind == 2:  # NAME
            if desc[1] not in deps:
                deps.append(desc[1])
        elif kind in (3, 4):  # ARRAY, SEQUENCE: ((Nodetype, ...), n)
            walk(desc[1][0])

    for _consts, fields in types.values():
        for _fname, desc in fields:
            walk(desc)
    return deps


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> tuple[str, str]:
    """Return ``(encoding, text)`` for the schema of ``type_name`` (e.g. ``std_msgs/msg/Float64``).

    ``encoding`` is ``"ros2msg"``; ``text`` is the top-level .msg followed by every dependency.
    """
    top = _find_msg_file(type_name)
    if top is None:
        store = get_typestore(Stores.ROS2_JAZZY)
        if type_name in store.types:
            return "ros2msg", store.generate_msgdef(type_name, ros_version=2)[0]
        raise BagTypeError(f"no message definition for type {type_name!r} (no .msg file in the ament prefixes, "
                           "not a standard Jazzy type)")
    text = top.read_text(encoding="utf-8")
    seen: set[str] = {type_name}
    order: list[tuple[str, str]] = []

    def visit(name: str, body: str) -> None:
        for dep in _dependencies(body, name):
            if dep in seen:
                continue
            seen.add(dep)
            f = _find_msg_file(dep)
            if f is None:
                store = get_typestore(Stores.ROS2_JAZZY)
                if dep not in store.types:
                    raise BagTypeError(f"no message definition for {dep!r}, a dependency of {type_name!r}")
                dep_body = store.generate_msgdef(dep, ros_version=2)[0].split(SEPARATOR)[0]
            else:
                dep_body = f.read_text(encoding="utf-8")
            order.append((dep, dep_body))
            visit(dep, dep_body)

    visit(type_name, text)
    out = text if text.endswith("\n") else text + "\n"
    for dep, body in order:
        pkg, _, name = _split(dep)
        out += SEPARATOR + f"MSG: {pkg}/{name}\n" + (body if body.endswith("\n") else body + "\n")
    return "ros2msg", out


def split_definition(type_name: str, text: str) -> dict[str, str]:
    """Inverse of the concatenation: ``{pkg/msg/Name: .msg text}`` for the top type and each dependency."""
    sections = text.split(SEPARATOR)
    out = {type_name: sections[0]}
    for sec in sections[1:]:
        head, _, body = sec.partition("\n")
        if not head.startswith("MSG: "):
            raise BagTypeError(f"schema of {type_name!r} has a section that is not MSG: {head[:40]!r}")
        pkg, _, name = _split(head[5:].strip())
        out[f"{pkg}/msg/{name}"] = body
    return out


@functools.lru_cache(maxsize=None)
def type_hash_rihs01(type_name: str) -> str:
    """RIHS01 type hash from the rosbags Jazzy store (used when no publisher reported one); '' if unknown."""
    store = get_typestore(Stores.ROS2_JAZZY)
    try:
        return str(store.hash_rihs01(type_name))
    except Exception:  # noqa: BLE001 - any store miss means "unknown"
        return ""
