"""docs/cli.md lists every command and every option of ``skyrelay``, read from its own parser, and every
relative link in README.md and docs/ leads to a file that exists and, with a ``#fragment``, to one of
its headings."""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from skyrelay.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
CLI_DOC = ROOT / "docs" / "cli.md"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _commands(parser: argparse.ArgumentParser, path: tuple[str, ...]) -> Iterator[tuple[str, argparse.ArgumentParser]]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield " ".join((*path, name)), sub
                yield from _commands(sub, (*path, name))


def _sections(text: str) -> dict[str, str]:
    """The reference's ``### `skyrelay ...``` headings and the text under each."""
    parts = re.split(r"^### `(skyrelay[^`]*)`\n", text, flags=re.M)
    return {parts[i]: parts[i + 1].split("\n## ")[0] for i in range(1, len(parts) - 1, 2)}


COMMANDS = list(_commands(build_parser(), ("skyrelay",)))


def test_the_parser_has_the_commands_the_reference_walks():
    names = {name for name, _ in COMMANDS}
    assert {"skyrelay world info", "skyrelay mission fly", "skyrelay serve", "skyrelay sim"} <= names


@pytest.mark.parametrize("name, parser", COMMANDS, ids=[name for name, _ in COMMANDS])
def test_every_command_and_option_is_in_docs_cli(name: str, parser: argparse.ArgumentParser):
    sections = _sections(CLI_DOC.read_text())
    assert name in sections, f"docs/cli.md has no '### `{name}`' section"
    text = sections[name]
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        for option in action.option_strings:
            assert re.search(rf"`{re.escape(option)}[` ]", text), f"docs/cli.md, {name}: {option} is missing"


def _slug(heading: str) -> str:
    """A heading's anchor as the common Markdown renderers make it: lower case, punctuation dropped,
    spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.M | re.S)
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6} (.+)$", text, flags=re.M)}


LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=[p.relative_to(ROOT).as_posix() for p in PAGES])
def test_every_relative_link_resolves(page: Path):
    broken = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):
            continue  # an absolute URL: not ours to check offline
        path, _, fragment = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(f"{target}: no file {file.relative_to(ROOT) if file.is_relative_to(ROOT) else file}")
        elif fragment and file.suffix == ".md" and fragment not in _anchors(file):
            broken.append(f"{target}: no heading #{fragment} in {file.relative_to(ROOT)}")
    assert not broken, f"{page.relative_to(ROOT)}: " + "; ".join(broken)


def test_the_readme_is_a_first_page():
    lines = (ROOT / "README.md").read_text().count("\n")
    assert lines < 200, f"README.md has {lines} lines; the rest belongs in docs/"
