"""Structure check: import cycles, the longest function and the longest module of the magsat_ros package.

``python tools/check_structure.py [--max-function-lines N] [--max-module-lines N] [--allow PATH ...]``

- Import cycles, from the source (``ast``), every import counted wherever it is written (module level,
  inside a function, under ``TYPE_CHECKING``): at module level (``a.b`` imports ``a.c``) and at package level
  (a module of package ``p`` imports one of package ``q``: the top-level parts ``magsat_ros.X`` and, one level
  down, the sub-packages of each part). ``from pkg import name`` counts as importing ``pkg.name`` when that is
  a module, else ``pkg`` itself.
- Lengths: a function's lines from its ``def`` (decorators included) to its last line; a module's lines.
- ``--allow PATH``: a module (path relative to the repository) whose length violations are reported but do not
  fail the check.

Prints each count and every violation; exits 1 on a violation (outside ``--allow``), 0 otherwise.
"""
from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "magsat_ros"


def module_files(root: Path = ROOT) -> dict[str, Path]:
    """{dotted module name: file} of every module of the package (a package is its ``__init__``)."""
    out: dict[str, Path] = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_package(name: str, files: dict[str, Path]) -> bool:
    return files[name].name == "__init__.py"


def imports_of(name: str, files: dict[str, Path]) -> set[str]:
    """Every module of the package that ``name`` imports, anywhere in its source."""
    tree = ast.parse(files[name].read_text(encoding="utf-8"), str(files[name]))
    base = name.split(".") if _is_package(name, files) else name.split(".")[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    found.add(_nearest_module(alias.name, files))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[:len(base) - (node.level - 1)]
                src = ".".join(anchor + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            if src.split(".")[0] != PACKAGE:
                continue
            for alias in node.names:
                sub = f"{src}.{alias.name}"
                found.add(sub if sub in files else _nearest_module(src, files))
    found.discard(name)
    return {m for m in found if m}


def _nearest_module(dotted: str, files: dict[str, Path]) -> str:
    parts = dotted.split(".")
    while parts and ".".join(parts) not in files:
        parts.pop()
    return ".".join(parts)


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one member (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(max(10000, sys.getrecursionlimit()))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def group_of(module: str, depth: int, files: dict[str, Path]) -> str | None:
    """The package ``module`` belongs to at ``depth`` (1: magsat_ros.X; 2: magsat_ros.X.Y), None if the module
    is not inside a package that deep."""
    parts = module.split(".")
    if len(parts) <= depth:
        return None
    group = ".".join(parts[:depth + 1])
    return group if group in files and _is_package(group, files) else None


def package_graph(graph: dict[str, set[str]], depth: int, files: dict[str, Path]) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for mod, deps in graph.items():
        g = group_of(mod, depth, files)
        if g is None:
            continue
        for d in deps:
            h = group_of(d, depth, files)
            if h is not None and h != g and (depth == 1 or h.rsplit(".", 1)[0] == g.rsplit(".", 1)[0]):
                out.setdefault(g, set()).add(h)
        out.setdefault(g, set())
    return out


def function_lengths(path: Path) -> list[tuple[int, str, int]]:
    """(lines, qualified name, first line) of every function and method in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    out: list[tuple[int, str, int]] = []

    def walk(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = min([child.lineno] + [d.lineno for d in child.decorator_list])
                out.append((child.end_lineno - first + 1, prefix + child.name, first))
                walk(child, prefix + child.name + ".")
            elif isinstance(child, ast.ClassDef):
                walk(child, prefix + child.name + ".")
            else:
                walk(child, prefix)

    walk(tree, "")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--max-function-lines", type=int, default=120)
    ap.add_argument("--max-module-lines", type=int, default=600)
    ap.add_argument("--allow", action="append", default=[], metavar="PATH",
                    help="module whose length violations are reported but do not fail the check")
    args = ap.parse_args(argv)
    files = module_files()
    graph = {m: imports_of(m, files) for m in files}
    failed = False

    module_cycles = find_cycles(graph)
    package_cycles = find_cycles(package_graph(graph, 1, files)) + find_cycles(package_graph(graph, 2, files))
    print(f"import cycles between modules: {len(module_cycles)}")
    for c in module_cycles:
        print("  " + " <-> ".join(c))
    print(f"import cycles between packages: {len(package_cycles)}")
    for c in package_cycles:
        print("  " + " <-> ".join(c))
    failed |= bool(module_cycles or package_cycles)

    allowed = {str(Path(a)) for a in args.allow}
    funcs = [(n, f"{files[m].relative_to(ROOT)}:{line} {q}") for m in files
             for n, q, line in function_lengths(files[m])]
    mods = [(len(files[m].read_text(encoding="utf-8").splitlines()), str(files[m].relative_to(ROOT))) for m in files]
    longest_f = max(funcs)
    longest_m = max(mods)
    print(f"longest function: {longest_f[0]} lines ({longest_f[1]}); limit {args.max_function_lines}")
    print(f"longest module: {longest_m[0]} lines ({longest_m[1]}); limit {args.max_module_lines}")
    for n, where in sorted(funcs, reverse=True):
        if n > args.max_function_lines:
            ok = where.split(":", 1)[0] in allowed
            failed |= not ok
            print(f"  function over the limit{' (allowed)' if ok else ''}: {n} lines, {where}")
    for n, where in sorted(mods, reverse=True):
        if n > args.max_module_lines:
            ok = where in allowed
            failed |= not ok
            print(f"  module over the limit{' (allowed)' if ok else ''}: {n} lines, {where}")
    print("structure check: " + ("FAILED" if failed else "passed"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
