"""Parameters: the full model, read from the files generated from ``config/schema.yaml`` (core/schema.py).

``config/magsat.yaml`` (the nodes' ROS 2 parameter file, one section per node plus the shared ``/**``) and
``config/tools.yaml`` (settings no node uses) together hold every key of the schema. The core, the batch
simulator, the diagnoser, campaigns and the paper read both through ``load_params``; a node declares only its
own keys (ros/runtime/node.py) and gets the rest of the model from the same files. Keys carry their unit
(``mass_kg``); the schema gives each key's unit, range and source. ``load_params`` checks every key's type and
range (``schema.check``) and names the bad key, so a typo or an out-of-range value never reaches the physics.
"""
from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import yaml

from .errors import MagsatError, ParameterError
from .schema import check, config_dir, load_schema, parse_utc
from .yamlfile import read_yaml

__all__ = ["Params", "load_params", "config_dir", "default_config_path", "tools_config_path", "validate_value",
           "parse_utc", "read_param_file", "parse_overrides"]

TOOLS_FILE = "tools.yaml"


def default_config_path() -> Path:
    return config_dir() / "magsat.yaml"


def tools_config_path() -> Path:
    return config_dir() / TOOLS_FILE


def validate_value(key: str, value: Any) -> Any:
    """Check one parameter against the schema; return it normalized (float/int/bool/str/tuple).

    Raises ParameterError naming the key, what was given and the valid range with its unit (``schema.check``).
    """
    return check(key, value)


class Params(Mapping[str, Any]):
    """An immutable, validated set of parameters. ``p["mass_kg"]``; ``p.replace(mass_kg=170.0)``."""

    def __init__(self, values: Mapping[str, Any], source: str = "<dict>") -> None:
        self._values = dict(values)
        self.source = source

    def __getitem__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise ParameterError(f"unknown parameter {key!r}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def replace(self, **overrides: Any) -> "Params":
        new = dict(self._values)
        for k, v in overrides.items():
            if k not in new:
                raise ParameterError(f"unknown parameter {k!r}")
            new[k] = validate_value(k, v)
        _check_consistency(new)
        return Params(new, self.source)

    def as_dict(self) -> dict[str, Any]:
        """Plain values (tuples as lists), e.g. for JSON or ROS parameter declaration."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self._values.items()}

    @property
    def epoch(self) -> datetime:
        return parse_utc(self._values["epoch_utc"])


def _check_consistency(v: Mapping[str, Any]) -> None:
    if v["orbit_apogee_altitude_km"] < v["orbit_perigee_altitude_km"]:
        raise ParameterError(
            f"orbit_apogee_altitude_km ({v['orbit_apogee_altitude_km']}) must be >= "
            f"orbit_perigee_altitude_km ({v['orbit_perigee_altitude_km']})")
    if v["trim_boom_length_initial_m"] > v["trim_boom_length_max_m"]:
        raise ParameterError(
            f"trim_boom_length_initial_m ({v['trim_boom_length_initial_m']}) must be <= trim_boom_length_max_m "
            f"({v['trim_boom_length_max_m']})")


def load_params(path: str | os.PathLike[str] | None = None, overrides: Mapping[str, Any] | None = None) -> Params:
    """The full model: config/magsat.yaml and config/tools.yaml, then ``path`` (a ROS 2 parameter file, any
    sections: ``/**`` and ``/<node>`` alike), then ``overrides``; every key validated against the schema.

    A key missing from ``path`` keeps the default files' value, so a scenario file may hold only what it
    changes. Raises ParameterError naming the bad key.
    """
    schema = load_schema()
    default = default_config_path()
    base = read_param_file(default)
    base.update(read_param_file(tools_config_path()))
    src = str(default)
    if path is not None and Path(path).resolve() != default.resolve():
        extra = read_param_file(Path(path))
        for k in extra:
            if k not in schema:
                raise ParameterError(f"{path}: unknown parameter {k!r} (not in config/schema.yaml)")
        base.update(extra)
        src = str(path)
    for k, val in (overrides or {}).items():
        if k not in schema:
            raise ParameterError(f"unknown parameter {k!r} (not in config/schema.yaml)")
        base[k] = val
    for k in base:
        if k not in schema:
            raise ParameterError(f"{src}: unknown parameter {k!r} (not in config/schema.yaml)")
    missing = [k for k in schema if k not in base]
    if missing:
        raise ParameterError(f"{src}: missing parameters {missing} (run `magsat params --write`)")
    values = {k: check(k, base[k]) for k in schema}
    _check_consistency(values)
    return Params(values, src)


def read_param_file(path: Path) -> dict[str, Any]:
    """The keys of a ROS 2 parameter file, all sections merged (``/**``, ``/plant``, ...); a key given twice
    with different values is an error (the model has one value per key)."""
    doc = read_yaml(path, ParameterError, "parameter file")
    form = "expected a ROS 2 parameter file ('/**: ros__parameters: ...', or '/<node>: ros__parameters: ...')"
    if not isinstance(doc, dict) or not doc:
        raise ParameterError(f"{path}: {form}")
    out: dict[str, Any] = {}
    where: dict[str, str] = {}
    for section, body in doc.items():
        if not isinstance(body, dict) or "ros__parameters" not in body:
            raise ParameterError(f"{path}: section {section!r}: {form}")
        values = body["ros__parameters"]
        if values is None:
            continue
        if not isinstance(values, dict):
            raise ParameterError(f"{path}: section {section!r}: 'ros__parameters' must be a mapping")
        for k, v in values.items():
            if k in out and out[k] != v:
                raise ParameterError(f"{path}: {k} is set twice, under {where[k]!r} ({out[k]!r}) and under "
                                     f"{section!r} ({v!r}); the model has one value per key")
            out[k] = v
            where[k] = str(section)
    return out


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """['key=value', ...] -> {key: YAML-parsed value} (for --param)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise MagsatError(f"--param {item!r}: expected KEY=VALUE")
        out[key.strip()] = yaml.safe_load(value)
    return out
