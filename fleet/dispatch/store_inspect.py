"""Before a dispatch database is opened to be written: is it one (issue 16).

:func:`inspect_file` opens the file read-only and raises :class:`StoreError`, without writing a byte,
for a file that is not SQLite, is corrupt, holds other tables than a run's, or whose ``meta`` rows do
not parse as JSON.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from fleet.errors import FleetError

__all__ = ["StoreError", "inspect_file", "TABLES"]

#: the tables of a run (``sqlite_sequence``: SQLite's own, for the events' AUTOINCREMENT)
TABLES = {"meta", "jobs", "operations", "vehicles", "custody", "track", "events", "sqlite_sequence"}


class StoreError(FleetError):
    """A dispatch database that cannot be opened or does not hold a run."""


def inspect_file(path: Path) -> None:
    """Read-only checks before anything is written: SQLite, sound, our tables, parseable meta."""
    try:
        con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise StoreError(f"{path}: cannot be opened ({exc})") from None
    try:
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not tables:
            raise StoreError(f"{path}: not a dispatch database (no tables)")
        foreign = sorted(tables - TABLES)
        if foreign or "meta" not in tables:
            raise StoreError(f"{path}: not a dispatch database (it holds table(s) "
                             f"{', '.join(foreign) or 'without meta'}); nothing was written to it")
        check = con.execute("PRAGMA quick_check").fetchone()[0]
        if check != "ok":
            first = " ".join(str(check).split())[:160]
            raise StoreError(f"{path}: the database is corrupt ({first})")
        for key, value in con.execute("SELECT key, value FROM meta"):
            try:
                json.loads(value)
            except (TypeError, ValueError):
                raise StoreError(f"{path}: meta row {key!r} is not valid JSON") from None
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{path}: not a dispatch database ({exc})") from None
    finally:
        con.close()

