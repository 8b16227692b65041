"""One way to read a YAML file the user gave: a missing file or a YAML syntax error becomes one line naming the
file (the caller's error type, e.g. ParameterError), never a traceback."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

__all__ = ["read_yaml"]


def read_yaml(path: str | Path, error: type[Exception], what: str) -> Any:
    """The parsed document of ``path``; ``what`` names the file in the message ("no such <what>")."""
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.safe_load(f)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
