"""Time windows of a no-fly zone: when it is in force, as UTC instants (Unix seconds, float).

A zone without windows is in force at all times (every world file before windows existed). A zone with
windows is in force from each window's ``start`` (inclusive) to its ``end`` (exclusive); a side left
out is unbounded (``start`` -inf, ``end`` +inf). In a world file (JSON version 1, optional field of a
``no_fly`` entry)::

    "windows": [{"start": "2027-06-05T17:00:00Z", "end": "2027-06-05T23:00:00Z"},
                {"start": "2027-06-12T17:00:00Z"}]

Times are RFC 3339 (ISO 8601 with a time zone: ``Z`` or ``+02:00``; one without a zone is refused, as it
would mean a different instant on every machine). They are written back in UTC (``Z``), whole seconds
without a fraction, else with microseconds, so loading then saving gives the same instants back.

Choices:

* A window list is never empty (an empty list would mean "never in force": leave the zone out instead),
  a window has at least one side, and ``end`` is after ``start``. Windows are kept in the order given
  (overlaps are allowed: a zone is in force when any window holds).
* Instants are floats of Unix seconds so that a prism's windows are plain numbers to compare with a
  clock; which clock (the vehicles' one runs at the simulator's speed-up) is the dispatcher's business
  (:mod:`fleet.dispatch.zone_windows`).

Examples
--------
>>> t = parse_rfc3339("2027-06-05T19:00:00+02:00", "w")
>>> rfc3339(t)
'2027-06-05T17:00:00Z'
>>> in_force(((t, t + 3600.0),), t + 10.0), in_force(((t, t + 3600.0),), t + 3600.0)
(True, False)
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from datetime import UTC, datetime
from typing import Any

from planner.errors import WorldError
from planner.json_input import show

__all__ = ["Window", "parse_rfc3339", "rfc3339", "parse_windows", "windows_to_json", "in_force"]

Window = tuple[float, float]
"""(start, end) in Unix seconds UTC; -inf / +inf for a side left open."""

# RFC 3339 section 5.6 date-time: a date, "T" (or "t" / a space, which the RFC allows), a time with
# optional fraction and a mandatory offset
_RFC3339 = re.compile(r"^\d{4}-\d{2}-\d{2}[Tt ]\d{2}:\d{2}:\d{2}(\.\d+)?([Zz]|[+-]\d{2}:\d{2})$")


def parse_rfc3339(text: Any, where: str, error: type[Exception] = WorldError) -> float:
    """An RFC 3339 date-time string with a time zone as Unix seconds UTC, else ``error`` naming ``where``."""
    if not isinstance(text, str) or not _RFC3339.match(text):
        raise error(f"{where} must be an RFC 3339 date-time with a time zone (2027-06-05T17:00:00Z), "
                    f"got {show(text)}")
    value = text[:-1] + "+00:00" if text[-1] in "Zz" else text
    frac = re.search(r"\.(\d+)", value)
    if frac and len(frac.group(1)) > 6:  # datetime reads at most microseconds
        value = value.replace(frac.group(0), "." + frac.group(1)[:6])
    try:
        moment = datetime.fromisoformat(value.replace("t", "T", 1).replace(" ", "T", 1))
    except ValueError as exc:
        raise error(f"{where}: {text!r} is not a valid date-time ({exc})") from None
    return moment.timestamp()


def rfc3339(unix_s: float) -> str:
    """Unix seconds -> RFC 3339 in UTC (``...Z``): whole seconds bare, else with microseconds."""
    moment = datetime.fromtimestamp(unix_s, UTC)
    if moment.microsecond == 0:
        return moment.strftime("%Y-%m-%dT%H:%M:%SZ")
    return moment.strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def parse_windows(value: Any, where: str) -> tuple[Window, ...]:
    """A world file's ``windows`` list (see the module docstring), else a :class:`WorldError` naming
    ``where`` and the window's index and field."""
    if not isinstance(value, list) or not value:
        raise WorldError(f"{where} must be a non-empty list of {{\"start\": .., \"end\": ..}} (leave it out "
                         f"for a zone in force at all times), got {show(value)}")
    out = []
    for i, w in enumerate(value):
        at = f"{where}[{i}]"
        if not isinstance(w, dict):
            raise WorldError(f"{at} must be an object with start and/or end, got {show(w)}")
        unknown = set(w) - {"start", "end"}
        if unknown:
            raise WorldError(f"{at}: unknown field(s) {show(sorted(unknown))}")
        if "start" not in w and "end" not in w:
            raise WorldError(f"{at} needs a start or an end")
        start = parse_rfc3339(w["start"], f"{at}.start") if "start" in w else -math.inf
        end = parse_rfc3339(w["end"], f"{at}.end") if "end" in w else math.inf
        if not end > start:
            raise WorldError(f"{at}: end {w['end']} is not after start {w['start']}")
        out.append((start, end))
    return tuple(out)


def windows_to_json(windows: Sequence[Window]) -> list[dict[str, str]]:
    """The ``windows`` list of a world file (open sides left out)."""
    out = []
    for start, end in windows:
        w = {}
        if math.isfinite(start):
            w["start"] = rfc3339(start)
        if math.isfinite(end):
            w["end"] = rfc3339(end)
        out.append(w)
    return out


def in_force(windows: Sequence[Window], unix_s: float) -> bool:
    """Whether a zone with ``windows`` is in force at ``unix_s`` (no windows: always)."""
    return not windows or any(start <= unix_s < end for start, end in windows)
