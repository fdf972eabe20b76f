"""JSON text read defensively: one error line naming the file for anything a hostile file can hold.

Every input file of skyrelay (worlds, instances, schedules, vehicle lists) goes through :func:`load_json`,
which turns what :func:`json.loads` would raise, and what the readers behind it would trip over, into the
reader's own error class (one with ``exit_code = 2``):

* bad JSON: the line and column;
* nesting deeper than :data:`MAX_DEPTH` levels. Python's parser raises RecursionError near 1,000 levels,
  and code that walks or prints a nested value can hit the same wall later; no skyrelay file needs more
  than 5 levels, so 64 leaves room for any future format;
* an integer longer than :data:`MAX_INT_DIGITS` digits becomes a float (``inf`` past 308 digits)
  instead of a ValueError from Python's 4,300-digit limit: the field readers then reject it as
  infinite or out of range, naming the field, which a parse error could not do.

NaN and Infinity tokens (which Python's parser accepts) are left for the field readers to reject by name.
"""

from __future__ import annotations

import json
import math
import reprlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

__all__ = ["load_json", "read_json", "show", "finite_number", "MAX_DEPTH", "MAX_INT_DIGITS"]

MAX_DEPTH = 64
MAX_INT_DIGITS = 18

_SHOW = reprlib.Repr()
_SHOW.maxlevel = 3
_SHOW.maxstring = 60
_SHOW.maxother = 60
_SHOW.maxlist = _SHOW.maxdict = 8


def show(value: Any) -> str:
    """A short repr of a value for an error message (bounded depth and length, whatever the value)."""
    return _SHOW.repr(value)


def finite_number(value: Any, where: str, error: type[Exception]) -> float:
    """A JSON number (not a bool) as a finite float, else ``error`` naming ``where``: the check every
    numeric field of every input file starts with (an integer too long for a float counts as infinite)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{where} must be a number, got {show(value)}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        beyond = " (beyond 1.8e308)" if math.isinf(v) else ""
        raise error(f"{where} must be finite, got {v}{beyond}")
    return v


def _parse_int(text: str) -> int | float:
    return int(text) if len(text.lstrip("-")) <= MAX_INT_DIGITS else float(text)


def load_json(text: str, source: str, error: type[Exception]) -> Any:
    """The value of JSON ``text`` from ``source`` (a file name); malformed text raises ``error``."""
    try:
        data = json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise error(f"{source}: bad JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise error(f"{source}: JSON nested deeper than {MAX_DEPTH} levels") from None
    if _depth(data) > MAX_DEPTH:
        raise error(f"{source}: JSON nested deeper than {MAX_DEPTH} levels")
    return data


def read_json(path: str | Path, error: type[Exception], what: str = "") -> Any:
    """:func:`load_json` of a UTF-8 file; ``what`` ("instance", ...) goes into the error messages.

    A missing or unreadable file raises :class:`OSError` (the command line reports it as one line).
    """
    raw = Path(path).read_bytes()
    label = f"{path}" + (f" ({what} file)" if what else "")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{label}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    return load_json(text, label, error)


def _depth(data: Any) -> int:
    """Nesting depth of lists and objects, iteratively (a recursive walk is what we guard against)."""
    deepest = 0
    stack = [(data, 1)]
    while stack:
        value, level = stack.pop()
        children: Iterable[Any]
        if isinstance(value, dict):
            children = value.values()
        elif isinstance(value, list):
            children = value
        else:
            continue
        deepest = max(deepest, level)
        if deepest > MAX_DEPTH:
            return deepest
        stack.extend((v, level + 1) for v in children)
    return deepest
