"""List the import cycles between walker_mj's modules, at module level and counting imports inside functions.

    .venv/bin/python scripts/import_cycles.py            # exit 1 when there is a cycle
    .venv/bin/python scripts/import_cycles.py --module   # module-level imports only

A cycle is a strongly connected set of modules (each imports, directly or not, every other one);
``from walker_mj.x import y`` counts as an import of ``walker_mj.x.y`` when that is a module, else of
``walker_mj.x``; a package's ``__init__`` counts as the package.  Imports under ``if TYPE_CHECKING:``
are left out (they never run).
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "walker_mj"


def module_names(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the package by dotted name."""
    out = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, name: str, modules: dict, module_level: bool):
    """(imported module, line) of every walker_mj import in ``tree``."""
    package = name if modules[name].name == "__init__.py" else name.rpartition(".")[0]
    stack = [(n, False) for n in ast.iter_child_nodes(tree)]
    while stack:
        node, nested = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node):
            continue
        inner = nested or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
        if not (module_level and inner):
            if isinstance(node, ast.Import):
                yield from ((a.name, node.lineno) for a in node.names if a.name.startswith("walker_mj"))
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + [base]).strip(".")
                if base.startswith("walker_mj"):
                    for a in node.names:
                        sub = f"{base}.{a.name}"
                        yield (sub if sub in modules else base), node.lineno
        stack.extend((n, inner) for n in ast.iter_child_nodes(node))


def graph(module_level: bool) -> dict[str, set[str]]:
    """module -> the walker_mj modules it imports (a package's import counts for its ``__init__``)."""
    modules = module_names()
    g: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        for target, _ in _imports(ast.parse(path.read_text()), name, modules, module_level):
            while target not in modules and "." in target:
                target = target.rpartition(".")[0]
            if target != name and target in modules:
                g[name].add(target)
    return g


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(g):
        if v not in index:
            visit(v)
    return sorted(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--module", action="store_true", help="module-level imports only")
    args = p.parse_args(argv)
    found = cycles(graph(args.module))
    for comp in found:
        print(f"cycle of {len(comp)}: {', '.join(comp)}")
    print(f"{len(found)} cycle(s) ({'module level' if args.module else 'module and function level'})")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
