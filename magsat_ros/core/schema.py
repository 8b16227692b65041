"""The parameter schema: ``config/schema.yaml`` declares every parameter once.

Each key there carries its default, unit, valid range (or choices), source and the nodes and tools that use it.
Everything else follows from it:

- ``check`` is the one validation function: the parameter loader, ground commands, the nodes' set-parameters
  callback, fault scenarios, campaign specs and the diagnoser's effect library all call it, so a bad value is
  named the same way everywhere (key, value, valid range with its unit).
- The files users edit are rendered from it (``magsat params --write`` writes them, ``magsat params --check``
  and the test suite prove the committed ones equal the rendered ones): ``config/magsat.yaml``, the nodes' ROS 2
  parameter file namespaced per node (``/**`` holds the keys two or more nodes share: the spacecraft and
  environment model the plant and the flight software both build), ``config/tools.yaml`` (keys no node uses:
  paper, campaign, launcher, bag tooling, diagnosis) and ``docs/PARAMETERS.md``.
- A node declares exactly the keys whose ``users`` name it (``node_keys``).
"""
from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import yaml

from .errors import MagsatError, ParameterError

__all__ = ["Spec", "load_schema", "schema_doc", "check", "check_number", "check_choice", "node_keys", "NODES",
           "fault_catalogue", "fault_time_max_s", "member_override_ranges",
           "TOOLS", "SOURCES", "render_node_file", "render_tools_file", "render_docs", "GENERATED", "stale_files",
           "write_files", "format_value", "parse_utc", "config_dir"]

# the nodes of the graph (the recorder reads its keys through load_params and declares none; the ground console
# declares the ground-settable values it checks commands against)
NODES = ("plant", "fsw", "ir_scanner", "gyro", "recorder", "ground")
# the tools that read keys (a key of tools only lives in config/tools.yaml; foxglove = the Foxglove bridge node,
# which reads its keys through load_params and declares none)
TOOLS = ("launch", "replay", "substitute", "sim", "paper", "campaign", "diagnosis", "reconcile", "bench", "foxglove")
SOURCES = {
    "seed": "the seed paper (Eq. N = its equation N)",
    "reference": "the reference sheet of Magsat's published numbers",
    "derived": "derived by the reference sheet from seed or reference numbers",
    "assumed": "no published value: an engineering choice",
    "standard": "a published standard constant or record (WGS-84, IERS, IGRF-13, launch records)",
    "measured": "measured on this software (the command is in the note)",
    "setting": "a model switch or software setting, no physical source",
}
TYPES = ("number", "integer", "array", "choice", "bool", "utc")
SCHEMA_FILE = "schema.yaml"


def parse_utc(text: str) -> datetime:
    """ISO-8601 -> timezone-aware UTC datetime (naive input is taken as UTC)."""
    dt = datetime.fromisoformat(text.replace("Z", "+00:00"))
    return dt.replace(tzinfo=timezone.utc) if dt.tzinfo is None else dt.astimezone(timezone.utc)


def _is_number(v: Any) -> bool:
    """A real that converts to float (bools and integers too large for a float are not numbers)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        float(v)
    except OverflowError:
        return False
    return True


def _u(unit: str) -> str:
    return "" if unit in ("", "1", "-") else f" {unit}"


def check_number(where: str, value: Any, lo: float = -math.inf, hi: float = math.inf, unit: str = "",
                 integer: bool = False, open_lo: bool = False, error: type[MagsatError] = ParameterError,
                 name: str | None = None) -> Any:
    """A finite number (an integer if ``integer``) in [lo, hi] (``(lo, hi]`` if ``open_lo``), else ``error``
    naming ``where`` (and ``name = value`` if a name is given), the value and the valid range with its unit.
    Returns float(value) (int if integer)."""
    rng = f"{'(' if open_lo else '['}{lo}, {hi}]{_u(unit)}"
    kind = "an integer" if integer else "a finite number"
    if integer:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = _is_number(value) and math.isfinite(float(value))
    if not ok:
        if name:
            raise error(f"{where}: {name} = {value!r} is not {kind}; valid range {rng}")
        raise error(f"{where}: expected {kind} in {rng}, got {value!r}")
    inside = (lo < value if open_lo else lo <= value) and value <= hi
    if not inside:
        subject = f"{name} = {value!r}" if name else f"{value!r}"
        raise error(f"{where}: {subject}{_u(unit)} is out of range {rng}")
    return int(value) if integer else float(value)


def check_choice(where: str, value: Any, choices: Sequence[str], error: type[MagsatError] = ParameterError,
                 name: str | None = None) -> str:
    """``value`` if it is one of ``choices``, else ``error`` naming ``where`` (and ``name``) and the choices."""
    if not isinstance(value, str) or value not in choices:
        subject = f"{name} = {value!r}" if name else f"{value!r}"
        raise error(f"{where}: {subject} is not one of {list(choices)}")
    return value


def fault_catalogue() -> dict[str, dict[str, Any]]:
    """Fault name -> {parameter: [min, max] or [choices...]} (schema file, ``fault_parameters``)."""
    fp = schema_doc().get("fault_parameters") or {}
    return {k: dict(v or {}) for k, v in fp.items() if k != "fault_time_max_s"}


def fault_time_max_s() -> float:
    return float(schema_doc()["fault_parameters"]["fault_time_max_s"][1])


def member_override_ranges() -> dict[str, tuple[float, float]]:
    """simulate()'s non-config member overrides a campaign may disperse -> valid [min, max]."""
    return {k: (float(v[0]), float(v[1])) for k, v in (schema_doc().get("campaign_member_overrides") or {}).items()}


@dataclass(frozen=True)
class Spec:
    """One parameter of config/schema.yaml."""

    key: str
    type: str
    default: Any
    unit: str
    source: str
    note: str
    group: str
    users: tuple[str, ...]
    range: tuple[float, float] | None = None
    length: int | None = None
    choices: tuple[str, ...] | None = None

    def range_text(self) -> str:
        """The valid range in words, with the unit (as the error messages and the docs give it)."""
        if self.type in ("number", "integer"):
            assert self.range is not None
            return f"[{self.range[0]}, {self.range[1]}]{_u(self.unit)}"
        if self.type == "array":
            assert self.range is not None
            return f"{self.length} numbers, each in [{self.range[0]}, {self.range[1]}]{_u(self.unit)}"
        if self.type == "choice":
            return "one of " + ", ".join(self.choices or ())
        if self.type == "bool":
            return "true or false"
        return "an ISO-8601 UTC time, e.g. 1979-10-30T14:16:00"

    def check(self, value: Any, where: str | None = None) -> Any:
        """``value`` normalized (float, int, bool, str, tuple of floats), or ParameterError naming the key, the
        value and the valid range with its unit."""
        w = where or self.key
        if self.type in ("number", "integer"):
            assert self.range is not None
            return check_number(w, value, self.range[0], self.range[1], self.unit, integer=self.type == "integer")
        if self.type == "array":
            assert self.range is not None
            lo, hi = self.range
            if (not isinstance(value, (list, tuple)) or len(value) != self.length
                    or not all(_is_number(x) for x in value)):
                raise ParameterError(f"{w}: expected {self.range_text()}, got {value!r}")
            if not all(math.isfinite(float(x)) and lo <= float(x) <= hi for x in value):
                raise ParameterError(f"{w}: every element must be finite and in [{lo}, {hi}]{_u(self.unit)}, "
                                     f"got {value!r}")
            return tuple(float(x) for x in value)
        if self.type == "choice":
            return check_choice(w, value, self.choices or ())
        if self.type == "bool":
            if not isinstance(value, bool):
                raise ParameterError(f"{w}: expected true or false, got {value!r}")
            return value
        if not isinstance(value, str):
            raise ParameterError(f"{w}: expected {self.range_text()}, got {value!r}")
        try:
            parse_utc(value)
        except ValueError:
            raise ParameterError(f"{w}: {value!r} is not {self.range_text()}") from None
        return value


_DOC: dict[str, Any] | None = None
_SCHEMA: dict[str, Spec] | None = None


def config_dir() -> Path:
    """The directory holding schema.yaml, magsat.yaml and tools.yaml: the source tree's config/, else <prefix>/share."""
    env = os.environ.get("MAGSAT_CONFIG_DIR")
    candidates = [Path(env)] if env else []
    here = Path(__file__).resolve()
    candidates += [here.parents[2] / "config", Path(sys.prefix) / "share" / "magsat_ros" / "config"]
    # after `colcon build`: <prefix>/share/magsat_ros/config, found as ament_index finds packages (without
    # importing it: the core stays ROS-free), then by walking up from this file's install location
    candidates += [Path(pre) / "share" / "magsat_ros" / "config"
                   for pre in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if pre]
    candidates += [parent / "share" / "magsat_ros" / "config" for parent in here.parents[3:7]]
    for c in candidates:
        if (c / "schema.yaml").is_file():
            return c
    raise ParameterError("config/schema.yaml not found (looked in: " + ", ".join(map(str, candidates)) + ")")


def schema_path() -> Path:
    return config_dir() / SCHEMA_FILE


def schema_doc() -> dict[str, Any]:
    """The whole schema file (``parameters`` plus the fault catalogue and the campaign's member overrides)."""
    global _DOC
    if _DOC is None:
        path = schema_path()
        try:
            with open(path, encoding="utf-8") as f:
                _DOC = yaml.safe_load(f)
        except (OSError, yaml.YAMLError) as exc:
            raise ParameterError(f"{path}: cannot read the parameter schema ({str(exc).splitlines()[0]})") from None
    return _DOC


def _spec(key: str, e: Mapping[str, Any]) -> Spec:
    where = f"config/{SCHEMA_FILE}: {key}"
    t = e.get("type")
    if t not in TYPES:
        raise ParameterError(f"{where}: type {t!r} is not one of {', '.join(TYPES)}")
    if e.get("source") not in SOURCES:
        raise ParameterError(f"{where}: source {e.get('source')!r} is not one of {', '.join(SOURCES)}")
    users = tuple(e.get("users") or ())
    bad = [u for u in users if u not in NODES + TOOLS]
    if bad:
        raise ParameterError(f"{where}: users {bad} are not among {', '.join(NODES + TOOLS)}")
    rng = e.get("range")
    spec = Spec(key=key, type=t, default=e.get("default"), unit=str(e.get("unit", "1")), source=e["source"],
                note=str(e.get("note", "")), group=str(e.get("group", "")), users=users,
                range=(rng[0], rng[1]) if rng is not None else None, length=e.get("length"),
                choices=tuple(e["choices"]) if e.get("choices") is not None else None)
    spec.check(spec.default, where=f"{where}: default")
    return spec


def load_schema() -> dict[str, Spec]:
    """Key -> Spec, in the schema file's order (checked once: types, sources, users, defaults in range)."""
    global _SCHEMA
    if _SCHEMA is None:
        _SCHEMA = {k: _spec(k, e) for k, e in schema_doc()["parameters"].items()}
    return _SCHEMA


def check(key: str, value: Any, where: str | None = None) -> Any:
    """The one validation of a configuration value: ``value`` normalized, or ParameterError naming the key,
    the value and the valid range with its unit (an unknown key too)."""
    spec = load_schema().get(key)
    if spec is None:
        raise ParameterError(f"{where or key}: unknown parameter {key!r} (not in config/{SCHEMA_FILE})")
    return spec.check(value, where)


def node_keys(node: str) -> list[str]:
    """The keys ``node`` declares (its users entry names it), in schema order."""
    return [k for k, s in load_schema().items() if node in s.users]


def run_param_map(params: Mapping[str, Any]) -> dict[str, str]:
    """The parameters that shape a graph run (those a node declares: plant, flight logic, sensors, recorder,
    console), name -> repr of the value. Tool settings (bench, paper, Foxglove, ...) are left out, so a bag's
    record of them stays comparable when such a setting is added or changed."""
    keys = {k for n in NODES for k in node_keys(n)}
    return {str(k): repr(v) for k, v in sorted(params.items()) if k in keys}


def home(spec: Spec) -> str:
    """Where a key lives in the rendered files: ``/**`` (two or more nodes), ``/<node>`` (one), ``tools``."""
    nodes = [u for u in spec.users if u in NODES]
    if len(nodes) >= 2:
        return "/**"
    if nodes:
        return "/" + nodes[0]
    return "tools"


# ------------------------------------------------------------------ rendering
def format_value(v: Any) -> str:
    """A YAML literal that reads back as exactly ``v`` (floats keep a '.', so YAML does not take 1e-11 as text)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        s = repr(v)
        if "e" in s and "." not in s.split("e")[0]:
            m, e = s.split("e")
            s = f"{m}.0e{e}"
        if "e" in s and s.split("e")[1][0] not in "+-":
            m, e = s.split("e")
            s = f"{m}e+{e}"
        return s
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    raise TypeError(f"cannot render {v!r}")


_GEN = ("# Generated from config/schema.yaml by `magsat params --write`: change the schema, not this file\n"
        "# (the test suite checks that the two agree). Every key's unit, valid range, source and users are in\n"
        "# config/schema.yaml and docs/PARAMETERS.md; a scenario file holds only the keys it changes.\n")


def _section(out: list[str], name: str, specs: list[Spec]) -> None:
    out.append(f"{name}:")
    out.append("  ros__parameters:")
    group = None
    for s in specs:
        if s.group != group:
            group = s.group
            out.append(f"    # {'-' * 20} {group}")
        line = f"    {s.key}: {format_value(s.default)}"
        out.append(f"{line:<48}# {s.unit}; {s.source}" + (f": {s.note}" if s.note else ""))


def render_node_file(schema: Mapping[str, Spec] | None = None) -> str:
    """config/magsat.yaml: the nodes' ROS 2 parameter file, one section per node plus ``/**`` (shared keys)."""
    sc = load_schema() if schema is None else schema
    out = [_GEN.rstrip("\n"),
           "# ROS 2 parameter file for every node (`--ros-args --params-file config/magsat.yaml`); `/**` holds the",
           "# keys two or more nodes share, each `/<node>` section the keys only that node declares."]
    for name in ("/**",) + tuple("/" + n for n in NODES):
        specs = [s for s in sc.values() if home(s) == name]
        if specs:
            _section(out, name, specs)
    return "\n".join(out) + "\n"


def render_tools_file(schema: Mapping[str, Spec] | None = None) -> str:
    """config/tools.yaml: the keys no node declares (paper, campaign, launcher, bag tooling, diagnosis)."""
    sc = load_schema() if schema is None else schema
    out = [_GEN.rstrip("\n"),
           "# Settings of the tools (no node declares these): the launcher, bag tooling, paper, campaign, diagnosis.",
           "# Read with config/magsat.yaml by every command that loads the full model (core.params.load_params)."]
    _section(out, "/**", [s for s in sc.values() if home(s) == "tools"])
    return "\n".join(out) + "\n"


def _md(text: str) -> str:
    return text.replace("|", "\\|").replace("*", "\\*")


def render_docs(schema: Mapping[str, Spec] | None = None) -> str:
    """docs/PARAMETERS.md: one table row per key."""
    sc = load_schema() if schema is None else schema
    out = ["# Parameters",
           "",
           "Generated from `config/schema.yaml` by `magsat params --write` (do not edit; the test suite checks it).",
           "Every key is declared once in the schema with its default, unit, valid range, source and users. Keys",
           "that two or more nodes use sit under `/**` in `config/magsat.yaml`, keys of one node under `/<node>`,",
           "keys no node uses in `config/tools.yaml`. A node declares exactly the keys whose users name it and",
           "refuses a value outside its range (one line naming key, unit and range; nothing changes).",
           "",
           "Sources:",
           ""]
    out += [f"- **{k}**: {v}" for k, v in SOURCES.items()]
    group = None
    for s in sc.values():
        if s.group != group:
            group = s.group
            out += ["", f"## {group}", "", "| key | default | unit | valid range | source | users | file |",
                    "|---|---|---|---|---|---|---|"]
        where = "tools.yaml" if home(s) == "tools" else f"magsat.yaml `{home(s)}`"
        src = s.source + (f": {_md(s.note)}" if s.note else "")
        out.append(f"| `{s.key}` | `{format_value(s.default)}` | {_md(s.unit)} | {_md(s.range_text())} | {src} | "
                   f"{', '.join(s.users)} | {where} |")
    return "\n".join(out) + "\n"


GENERATED = {"config/magsat.yaml": render_node_file, "config/tools.yaml": render_tools_file,
             "docs/PARAMETERS.md": render_docs}


def stale_files(root: Path) -> list[str]:
    """The generated files under ``root`` that differ from what the schema renders."""
    out = []
    for rel, render in GENERATED.items():
        p = root / rel
        if not p.is_file() or p.read_text(encoding="utf-8") != render():
            out.append(rel)
    return out


def write_files(root: Path) -> list[str]:
    """Render every generated file under ``root``; returns those that changed."""
    changed = stale_files(root)
    for rel in changed:
        (root / rel).write_text(GENERATED[rel](), encoding="utf-8")
    return changed
