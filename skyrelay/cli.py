"""The ``skyrelay`` command line.

Errors: any exception with an ``exit_code`` attribute (``WorldError``, ``PlanningError``, the missions and
fleet errors) is printed as one line ``skyrelay: error: ...`` on stderr and its code is returned; so are
files that cannot be read. Warnings (for instance an obstacle clipped to the bounds) are one line each.

Start-up: a run builds in full only the parser of the command it names (``skyrelay plan ...``: the plan
command's options, whose defaults come from :mod:`planner`); every other command is listed by its
``SUMMARY`` alone. The command modules import nothing heavy at module scope (each handler imports what
it drives), so ``skyrelay --version`` and ``skyrelay --help`` import neither numpy nor any of our
packages, and ``skyrelay plan`` imports the planner but not the fleet, the missions or the simulator
(``tests/skyrelay/test_cli_startup.py``; ``bench/startup.py`` times them).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import re
import sys
import warnings
from collections.abc import Collection, Sequence

from skyrelay import __version__, commands

__all__ = ["main", "build_parser"]


def build_parser(full: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The ``skyrelay`` parser. ``full``: the commands whose parsers are built with all their options
    (``None``: every command); the others are listed by name and ``SUMMARY`` only, so building the
    parser imports no more than those commands need."""
    parser = argparse.ArgumentParser(
        prog="skyrelay",
        description="Plan, schedule and fly parcel relays for drone fleets over MAVLink.",
    )
    parser.add_argument("--version", action="version", version=f"skyrelay {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is None:
            continue
        if full is None or info.name in full:
            register(sub)
        else:
            sub.add_parser(info.name, help=module.SUMMARY)
    _plain_help(parser)
    return parser


def _named_command(argv: Sequence[str]) -> str | None:
    """The command an argument list names: its first word that is not an option (the top-level options,
    ``--version`` and ``--help``, take no value), or None."""
    return next((word for word in argv if not word.startswith("-")), None)


_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")


def _plain(text: str | None) -> str | None:
    """Help text without reStructuredText markup: command docstrings double as ``--help`` descriptions,
    and ``:mod:`x``` or double backticks are noise on a terminal."""
    return None if text is None else _ROLE.sub(r"\1", text).replace("``", "")


def _plain_help(parser: argparse.ArgumentParser) -> None:
    parser.description = _plain(parser.description)
    parser.epilog = _plain(parser.epilog)
    for action in parser._actions:
        action.help = _plain(action.help) if isinstance(action.help, str) else action.help
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                choice.help = _plain(choice.help)
            for sub in {id(p): p for p in action.choices.values()}.values():
                _plain_help(sub)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"skyrelay: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    command = _named_command(argv)
    parser = build_parser(full=() if command is None else (command,))
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    warnings.showwarning = _show_warning
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("skyrelay: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        name = getattr(exc, "filename", None)
        where = f"{name}: " if name else ""
        print(f"skyrelay: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - only errors that declare an exit code are the user's
        code = getattr(exc, "exit_code", None)
        if code is None:
            raise
        print(f"skyrelay: error: {exc}", file=sys.stderr)
        return int(code)


if __name__ == "__main__":
    sys.exit(main())
