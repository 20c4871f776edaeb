"""Stairs that go one way: no file of the model or the planning core imports, even inside a
function, a file that imports it back (directly or around a loop)."""

from __future__ import annotations

import ast
from pathlib import Path

import planhrc

SRC = Path(planhrc.__file__).parent
PACKAGES = ("model", "planning")


def _module(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    files = [p for pkg in PACKAGES for p in (SRC / pkg).rglob("*.py")]
    names = {_module(p) for p in files}
    graph: dict[str, set[str]] = {}
    for path in files:
        here = _module(path)
        out: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                out |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Import):
                out |= {a.name for a in node.names}
        graph[here] = {m for m in out if m in names and m != here}
    return graph


def _loops(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_model_and_planning_files_import_without_loops() -> None:
    graph = _graph()
    assert "planhrc.model.step" in graph["planhrc.model.chain"]
    assert "planhrc.planning.targets" in graph["planhrc.planning.coupled"]
    assert _loops(graph) == []
