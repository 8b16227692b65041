"""Parameters: `config/magsat.yaml` (ROS 2 parameter-file form) validated against `config/limits.yaml`.

The core, the batch simulator and every node read the same file. Keys carry their unit (``mass_kg``); the
YAML comment beside each value gives its source. ``load_params`` checks every key's type and range and names
the bad key, so a typo or an out-of-range value never reaches the physics.
"""
from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import yaml

from .errors import MagsatError, ParameterError

__all__ = ["Params", "load_params", "config_dir", "default_config_path", "validate_value", "load_limits",
           "parse_overrides"]

_ROS_KEYS = ("/**", "ros__parameters")


def config_dir() -> Path:
    """The directory holding magsat.yaml and limits.yaml: the source tree's config/, else <prefix>/share."""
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
        if (c / "magsat.yaml").is_file():
            return c
    raise ParameterError("config/magsat.yaml not found (looked in: " + ", ".join(map(str, candidates)) + ")")


def default_config_path() -> Path:
    return config_dir() / "magsat.yaml"


_LIMITS: dict[str, Any] | None = None


def load_limits() -> dict[str, Any]:
    global _LIMITS
    if _LIMITS is None:
        with open(config_dir() / "limits.yaml", encoding="utf-8") as f:
            _LIMITS = yaml.safe_load(f)
    return _LIMITS


def _is_number(v: Any) -> bool:
    """A finite-or-not real that converts to float (huge integers that overflow a float are not numbers)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        float(v)
    except OverflowError:
        return False
    return True


def validate_value(key: str, value: Any) -> Any:
    """Check one parameter against limits.yaml; return it normalized (float/int/bool/str/tuple).

    Raises ParameterError naming the key, what was given and the valid range.
    """
    lim = load_limits()
    if key in lim["numbers"]:
        lo, hi = lim["numbers"][key]
        if not _is_number(value) or not math.isfinite(float(value)):
            raise ParameterError(f"{key}: expected a finite number in [{lo}, {hi}], got {value!r}")
        if not lo <= float(value) <= hi:
            raise ParameterError(f"{key}: {value!r} is out of range [{lo}, {hi}]")
        return float(value)
    if key in lim["integers"]:
        lo, hi = lim["integers"][key]
        if not isinstance(value, int) or isinstance(value, bool):
            raise ParameterError(f"{key}: expected an integer in [{lo}, {hi}], got {value!r}")
        if not lo <= value <= hi:
            raise ParameterError(f"{key}: {value!r} is out of range [{lo}, {hi}]")
        return int(value)
    if key in lim["arrays"]:
        n, lo, hi = lim["arrays"][key]
        if not isinstance(value, (list, tuple)) or len(value) != n or not all(_is_number(x) for x in value):
            raise ParameterError(f"{key}: expected a list of {n} numbers in [{lo}, {hi}], got {value!r}")
        if not all(math.isfinite(float(x)) and lo <= float(x) <= hi for x in value):
            raise ParameterError(f"{key}: every element must be finite and in [{lo}, {hi}], got {value!r}")
        return tuple(float(x) for x in value)
    if key in lim["choices"]:
        choices = lim["choices"][key]
        if value not in choices:
            raise ParameterError(f"{key}: {value!r} is not one of {choices}")
        return str(value)
    if key in lim["booleans"]:
        if not isinstance(value, bool):
            raise ParameterError(f"{key}: expected true or false, got {value!r}")
        return value
    if key in lim["strings"]:
        if not isinstance(value, str):
            raise ParameterError(f"{key}: expected an ISO-8601 UTC time string, got {value!r}")
        try:
            parse_utc(value)
        except ValueError:
            raise ParameterError(f"{key}: {value!r} is not an ISO-8601 UTC time (e.g. 1979-10-30T14:16:00)") from None
        return value
    raise ParameterError(f"unknown parameter {key!r} (not in config/limits.yaml)")


def parse_utc(text: str) -> datetime:
    """ISO-8601 -> timezone-aware UTC datetime (naive input is taken as UTC)."""
    dt = datetime.fromisoformat(text.replace("Z", "+00:00"))
    return dt.replace(tzinfo=timezone.utc) if dt.tzinfo is None else dt.astimezone(timezone.utc)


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
    """Read a ROS 2 parameter file (``/**: ros__parameters:``), validate every key, apply overrides.

    A key missing from the file takes the default file's value, so a scenario file may hold only what it
    changes. Raises ParameterError naming the bad key.
    """
    default = default_config_path()
    base = _read_ros_params(default)
    src = str(default)
    if path is not None and Path(path).resolve() != default.resolve():
        extra = _read_ros_params(Path(path))
        for k in extra:
            if k not in base:
                raise ParameterError(f"{path}: unknown parameter {k!r} (not in config/magsat.yaml)")
        base.update(extra)
        src = str(path)
    for k, val in (overrides or {}).items():
        if k not in base:
            raise ParameterError(f"unknown parameter {k!r}")
        base[k] = val
    values = {k: validate_value(k, val) for k, val in base.items()}
    lim = load_limits()
    known = set(lim["numbers"]) | set(lim["integers"]) | set(lim["arrays"]) | set(lim["choices"]) | \
        set(lim["booleans"]) | set(lim["strings"])
    missing = sorted(known - set(values))
    if missing:
        raise ParameterError(f"{src}: missing parameters {missing}")
    _check_consistency(values)
    return Params(values, src)


def _read_ros_params(path: Path) -> dict[str, Any]:
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such parameter file") from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"{path}: expected a ROS 2 parameter file ('/**: ros__parameters: ...')")
    node = doc
    for key in _ROS_KEYS:
        if not isinstance(node, dict) or key not in node:
            # accept any node name as the top key, as ROS does
            if key == "/**" and isinstance(node, dict) and len(node) == 1:
                node = next(iter(node.values()))
                continue
            raise ParameterError(f"{path}: expected a ROS 2 parameter file ('/**: ros__parameters: ...')")
        node = node[key]
    if not isinstance(node, dict):
        raise ParameterError(f"{path}: 'ros__parameters' must be a mapping")
    return dict(node)


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """['key=value', ...] -> {key: YAML-parsed value} (for --param)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise MagsatError(f"--param {item!r}: expected KEY=VALUE")
        out[key.strip()] = yaml.safe_load(value)
    return out
