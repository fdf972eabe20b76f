"""Imports inside ``sim/`` flow one way: no module circle, and the subpackages in one order.

Every ``import`` of a ``sim`` module is an edge, also the ones under ``if TYPE_CHECKING:`` and inside
functions; a package's ``__init__`` is a module too (importing ``sim.wire`` runs it). The module graph
must be acyclic, and between the subpackages an import goes only downwards:
``process`` -> ``swarm`` -> ``vehicle`` -> ``wire`` (``sim.errors`` below them all)."""

from __future__ import annotations

import ast
from pathlib import Path

import sim

PACKAGE = Path(sim.__file__).parent
#: the subpackages from the bottom up: a module may import its own subpackage's and the ones before it
LAYERS = ("errors", "wire", "vehicle", "swarm", "process")


def _module_name(path: Path) -> str:
    parts = ("sim", *path.relative_to(PACKAGE).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _edges() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for m, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [f"{node.module}.{a.name}" for a in node.names] + [node.module]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                while t and t not in modules:  # a name imported from a module: the module
                    t = t.rpartition(".")[0]
                if t and t != m:
                    graph[m].add(t)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (found := visit(n)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def test_the_walker_finds_a_planted_circle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_sim_has_no_import_circle():
    graph = _edges()
    assert "sim.vehicle.commands" in graph["sim.vehicle.vehicle"]  # the walker sees real edges
    assert "sim.wire.modes" in graph["sim.vehicle.navigator"]  # ``from sim.wire import modes`` is the module
    cycle = _cycle(graph)
    assert cycle is None, "import circle in sim/: " + " -> ".join(cycle)


def test_subpackages_import_only_downwards():
    graph = _edges()
    upward = sorted(f"{m} -> {n}" for m, targets in graph.items() for n in targets
                    if _layer(m) is not None and _layer(n) is not None and _layer(n) > _layer(m))
    assert upward == []


def test_only_the_package_api_and_errors_sit_at_the_top():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert top == ["__init__.py", "errors.py"]
