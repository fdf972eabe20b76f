"""Imports flow one way with the command line on top, and the service reads no live state of the core.

Every ``import`` is an edge, also the ones inside functions and under ``if TYPE_CHECKING:``:

* nothing under ``skyrelay/`` but ``cli.py`` and ``commands/`` imports ``skyrelay.cli`` or
  ``skyrelay.commands`` (``skyrelay/service/demo.py`` once imported ``serve_until_interrupted`` from
  the ``serve`` command);
* ``skyrelay/study/`` and ``skyrelay/service/`` import nothing of ``skyrelay.demo`` but the demo's city
  (``study/fly.py`` once took the fleet's homes from the demo);
* ``planner``, ``missions``, ``fleet`` and ``sim`` import nothing of ``skyrelay``;
* ``skyrelay/service/`` never reads an attribute named ``core`` (the dispatch core's live state): it
  reads the read model the loop publishes (:mod:`fleet.dispatch.read_model`) and the store.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    """(module imported, names taken from it) for every import statement of ``path``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out.extend((a.name, []) for a in node.names)
    return out


def _sources(*parts: str) -> list[Path]:
    return sorted((ROOT.joinpath(*parts)).rglob("*.py"))


def _under(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def test_the_walker_sees_imports_inside_functions(tmp_path):
    planted = tmp_path / "m.py"
    planted.write_text("def f():\n    from skyrelay.commands.serve import x\n", encoding="utf-8")
    assert _imports(planted) == [("skyrelay.commands.serve", ["x"])]


def test_only_the_command_line_imports_the_command_line():
    wrong = []
    for path in _sources("skyrelay"):
        rel = path.relative_to(ROOT)
        if rel.as_posix() == "skyrelay/cli.py" or rel.parts[:2] == ("skyrelay", "commands"):
            continue
        wrong += [f"{rel}: {m}" for m, _ in _imports(path)
                  if _under(m, "skyrelay.cli") or _under(m, "skyrelay.commands")]
    assert not wrong


@pytest.mark.parametrize("package", ["study", "service"])
def test_study_and_service_take_only_the_city_from_the_demo(package):
    wrong = []
    for path in _sources("skyrelay", package):
        for module, names in _imports(path):
            if module == "skyrelay.demo" and set(names) - {"HELSINKI", "demo_instance"}:
                wrong.append(f"{path.relative_to(ROOT)}: {sorted(names)}")
    assert not wrong


@pytest.mark.parametrize("package", ["planner", "missions", "fleet", "sim"])
def test_the_packages_do_not_import_the_composition_root(package):
    wrong = [f"{p.relative_to(ROOT)}: {m}" for p in _sources(package) for m, _ in _imports(p) if _under(m, "skyrelay")]
    assert not wrong


def test_the_service_reads_no_attribute_named_core():
    reads = []
    for path in _sources("skyrelay", "service"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr == "core":
                reads.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not reads
