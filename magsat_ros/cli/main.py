"""`magsat` entry point. Subcommands are discovered from `magsat_ros.cli.cmd_*` modules.

Each module defines ``register(subparsers)`` which adds one (or more) subparsers and sets
``func=callable(args) -> int`` on them. The logic lives in plain functions the tests call; argparse stays here
at the edge. Any MagsatError becomes one line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
from pathlib import Path
from typing import Any, Sequence

from ..core.errors import MagsatError

__all__ = ["main", "build_parser", "emit"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad argument as one line, exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="magsat", description="Magsat flight-software-in-the-loop emulator")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    import magsat_ros.cli as pkg

    for mod in sorted(m.name for m in pkgutil.iter_modules(pkg.__path__) if m.name.startswith("cmd_")):
        importlib.import_module(f"magsat_ros.cli.{mod}").register(sub)
    return parser


def figure_dir(path: str, option: str) -> Path:
    """The directory a command writes its PNG figures to (``option``: the flag that named it), created if need
    be; a path that is a file, or cannot be created, is one line naming it."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise MagsatError(f"{option} {path!r} exists and is not a directory (give a directory for the PNG figures)")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MagsatError(f"{option} {path!r}: cannot create the directory ({exc.strerror})") from None
    return p


def emit(report: Any, as_json: bool, text: str | None = None) -> None:
    """Print a report as JSON (``--json``) or as its readable text."""
    if as_json:
        print(json.dumps(report, indent=2, default=_json_default))
    else:
        print(text if text is not None else json.dumps(report, indent=2, default=_json_default))


def _json_default(o: Any) -> Any:
    try:
        import numpy as np

        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
    except ImportError:  # pragma: no cover
        pass
    return str(o)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except MagsatError as exc:
        sys.stderr.write(f"magsat {args.command}: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"magsat {args.command}: interrupted\n")
        return 130
    except BrokenPipeError:
        # the reader went away (e.g. `magsat bag info B | head`): not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
