"""`magsat params`: the parameter schema (config/schema.yaml) and the files generated from it.

``--check`` (the default) exits 1 naming every generated file that differs from what the schema renders;
``--write`` renders them (config/magsat.yaml, config/tools.yaml, docs/PARAMETERS.md); ``--node NAME`` lists the
keys that node declares, with unit, range and source.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.errors import MagsatError


def _root() -> Path:
    from ..core.params import config_dir

    return config_dir().parent


def run(args: argparse.Namespace) -> int:
    from ..core import schema

    if args.node:
        if args.node not in schema.NODES:
            raise MagsatError(f"--node: {args.node!r} is not one of {', '.join(schema.NODES)}")
        for key in schema.node_keys(args.node):
            s = schema.load_schema()[key]
            print(f"{key} = {schema.format_value(s.default)}  [{s.unit}]  {s.range_text()}  ({s.source})")
        return 0
    root = _root()
    if args.write:
        changed = schema.write_files(root)
        print("magsat params: wrote " + (", ".join(changed) if changed else "nothing (all up to date)"))
        return 0
    stale = schema.stale_files(root)
    if stale:
        sys.stderr.write(f"magsat params: {', '.join(stale)} differ from config/schema.yaml; "
                         f"run `magsat params --write`\n")
        return 1
    print(f"magsat params: {', '.join(schema.GENERATED)} agree with config/schema.yaml")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("params", help="check or regenerate the files generated from config/schema.yaml",
                       description=__doc__.split("\n\n")[1] if __doc__ else None)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true", help="exit 1 if a generated file is stale (default)")
    g.add_argument("--write", action="store_true", help="render config/magsat.yaml, config/tools.yaml, "
                                                        "docs/PARAMETERS.md from the schema")
    g.add_argument("--node", default=None, metavar="NAME", help="list the keys NAME declares")
    p.set_defaults(func=run)
