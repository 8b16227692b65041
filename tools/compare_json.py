"""Compare two JSON reports (``magsat paper --json``, ``magsat validate-diagnosis --json``, ...) value by value.

``python tools/compare_json.py A.json B.json [--ignore KEY ...]``: prints every path whose values differ (NaN
equals NaN; keys named in ``--ignore``, default ``wall_s`` and ``figures``, are left out at any depth) and exits
1 if any does, 0 if the two are identical apart from the ignored keys.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any


def differences(a: Any, b: Any, ignore: set[str], path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out: list[str] = []
        for k in sorted(set(a) | set(b)):
            if k not in ignore:
                out += differences(a.get(k), b.get(k), ignore, f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (u, v) in enumerate(zip(a, b)) for d in differences(u, v, ignore, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    return [] if a == b else [f"{path or '.'}: {a!r} != {b!r}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--ignore", action="append", default=None, metavar="KEY")
    args = ap.parse_args(argv)
    ignore = set(args.ignore or ["wall_s", "figures"])
    with open(args.a, encoding="utf-8") as fa, open(args.b, encoding="utf-8") as fb:
        diffs = differences(json.load(fa), json.load(fb), ignore)
    for d in diffs:
        print(d)
    print(f"{len(diffs)} difference(s) (ignored keys: {', '.join(sorted(ignore))})")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
