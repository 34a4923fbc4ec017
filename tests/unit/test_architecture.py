"""The package's import graph has no cycle: every ``import`` and ``from ... import`` of a module, at its
top and inside its functions, read from the source with ``ast`` (an import inside a function hides a
cycle from the interpreter, not from this test)."""

from __future__ import annotations

import ast
from pathlib import Path

import msrubber

PACKAGE = Path(msrubber.__file__).resolve().parent


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """module -> the package's modules that it imports (``from .x import name`` counts as importing the
    module ``x.name`` when that is a module, else ``x``), and the packages whose ``__init__`` that runs."""
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for mod, path in files.items():
        here = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    deps.add(sub if sub in files else target)
            elif isinstance(node, ast.Import):
                deps.update(alias.name for alias in node.names)
        # importing ``a.b.c`` runs ``a.b``'s ``__init__`` first: an edge to every package on the way, except
        # this module's own packages (which are running already when it is imported)
        for d in list(deps):
            parts = d.split(".")
            deps.update(".".join(parts[:i]) for i in range(2, len(parts)))
        graph[mod] = {d for d in deps if d in files and d != mod and not mod.startswith(d + ".")}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_has_no_cycle():
    graph = import_graph()
    assert "msrubber.simulation" in graph and "msrubber.materials.kernels" in graph["msrubber.materials.model"]
    assert cycles(graph) == []


def test_a_submodule_import_runs_its_packages_init():
    """``experiments.montecarlo`` imports ``scenario``, not ``study``: a cycle through a package's
    ``__init__`` (study -> pipeline -> experiments -> study.build) counts."""
    graph = import_graph()
    assert "msrubber.simulation" in graph["msrubber.scenario"]  # via msrubber.simulation.vehicle
    assert "msrubber.study" not in graph["msrubber.experiments.montecarlo"]


def test_the_cycle_finder_finds_cycles():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
