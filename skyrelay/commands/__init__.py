"""Subcommands of ``skyrelay``: one module per command group, named for its command.

Each module defines ``SUMMARY`` (its one line in ``skyrelay --help``) and ``register(subparsers)`` that
adds its parser(s) with ``help=SUMMARY`` and sets ``func`` (a callable taking the parsed
``argparse.Namespace`` and returning an exit code). ``skyrelay.cli`` finds them all, so a new command
group is a new module here and nothing else changes.

Start-up: a module imports only the standard library and :mod:`skyrelay.argtypes` at module scope; its
handlers import the packages they drive, and ``register`` may import the constants its options show
(``skyrelay.cli`` calls it only for the command being run). So listing the commands imports none of
them (``tests/skyrelay/test_cli_startup.py``).
"""
