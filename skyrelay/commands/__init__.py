"""Subcommands of ``skyrelay``: one module per command group.

Each module defines ``register(subparsers)`` that adds its parser(s) and sets ``func`` (a callable taking
the parsed ``argparse.Namespace`` and returning an exit code). ``skyrelay.cli`` finds them all, so a new
command group is a new module here and nothing else changes.
"""
