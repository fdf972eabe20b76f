"""Weekly schedules of UAS geographical zones (ED-269 ``schedule`` / ED-318 ``DailyPeriod``) expanded
into concrete time windows (:mod:`planner.time_windows`: (start, end) Unix seconds UTC).

A daily period is ``{"day": ["MON", "FRI"], "startTime": "17:00:00.00Z", "endTime": "23:59:59.00Z"}``:
on each listed day (``ANY``: every day) the zone is in force from ``startTime`` to ``endTime``. Choices,
with reasons:

* **Expanded, not kept as a rule.** The world format holds concrete windows, which the dispatcher and
  any other reader can apply without knowing ED-269; the rule is expanded over a bounded **horizon**
  (``horizon_start`` .. ``horizon_end``, the importer's ``--from`` and ``--days``, default 7 days).
* **Outside the horizon the zone is in force at all times** (the safe side): the part of the period
  before the horizon and the part after it become one window each, so a world used after its horizon
  still keeps out of the zone (at worst too often) rather than losing it.
* Times carry their time zone (``Z`` or ``+hh:mm``, the form ``hh:mm[:ss[.ff]]S`` of ED-269); a time
  without one is refused, as it would mean another instant in every local time. The day of a period is
  the calendar day in that time zone.
* ``endTime`` not after ``startTime`` is a period across midnight (it ends on the next day); ``24:00``
  is accepted as an ``endTime`` (the end of the day).
* Each window is cut to the period's ``startDateTime`` .. ``endDateTime``; overlapping or touching
  windows are merged.

Examples
--------
>>> from planner.time_windows import parse_rfc3339, rfc3339
>>> h0 = parse_rfc3339("2027-06-04T00:00:00Z", "h")   # a Friday
>>> periods = [DailyPeriod(("SAT",), time_of_day("17:00Z", "s"), time_of_day("23:00Z", "e"))]
>>> ws = expand_schedule(periods, -float("inf"), float("inf"), h0, h0 + 7 * 86400)
>>> [(rfc3339(a) if a > -1e300 else "-inf", rfc3339(b) if b < 1e300 else "inf") for a, b in ws]
[('-inf', '2027-06-04T00:00:00Z'), ('2027-06-05T17:00:00Z', '2027-06-05T23:00:00Z'), ('2027-06-11T00:00:00Z', 'inf')]
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from datetime import datetime, timedelta, timezone
from typing import Any, NamedTuple

from planner.errors import WorldError
from planner.json_input import show
from planner.time_windows import Window

__all__ = ["WEEKDAYS", "TimeOfDay", "DailyPeriod", "time_of_day", "expand_schedule", "merge_windows"]

WEEKDAYS = ("MON", "TUE", "WED", "THU", "FRI", "SAT", "SUN")
"""ED-269 ``WeekDateType`` in :meth:`datetime.weekday` order; ``ANY`` stands for all of them."""

_TIME = re.compile(r"^(\d{2}):(\d{2})(?::(\d{2})(\.\d+)?)?([Zz]|[+-]\d{2}:\d{2})$")


class TimeOfDay(NamedTuple):
    """A time of day: seconds after midnight (0..86400) and the UTC offset it is given in, seconds."""

    seconds: float
    offset_s: int


class DailyPeriod(NamedTuple):
    """The days (``WEEKDAYS`` names) and the times of one daily period."""

    days: tuple[str, ...]
    start: TimeOfDay
    end: TimeOfDay


def time_of_day(text: Any, where: str, allow_24: bool = False) -> TimeOfDay:
    """``hh:mm[:ss[.ff]]`` with ``Z`` or ``+hh:mm``, else a :class:`WorldError` naming ``where``."""
    m = _TIME.match(text) if isinstance(text, str) else None
    if m is None:
        raise WorldError(f"{where} must be a time of day with its time zone (17:00:00.00Z or 17:00+02:00), "
                         f"got {show(text)}")
    hh, mm, ss = int(m.group(1)), int(m.group(2)), int(m.group(3) or 0)
    frac = float(m.group(4)) if m.group(4) else 0.0
    seconds = hh * 3600 + mm * 60 + ss + frac
    if not (hh < 24 and mm < 60 and ss < 60) and not (allow_24 and seconds == 86400):
        raise WorldError(f"{where}: {text!r} is not a time of day")
    zone = m.group(5)
    offset = 0 if zone in "Zz" else (1 if zone[0] == "+" else -1) * (int(zone[1:3]) * 3600 + int(zone[4:6]) * 60)
    if abs(offset) >= 86400:
        raise WorldError(f"{where}: {text!r} has a time zone beyond a day")
    return TimeOfDay(seconds, offset)


def expand_schedule(periods: Sequence[DailyPeriod], start: float, end: float, horizon_start: float,
                    horizon_end: float) -> list[Window]:
    """The windows of ``periods`` within ``start`` .. ``end`` (Unix s, -inf/+inf for open sides), concrete
    over ``horizon_start`` .. ``horizon_end`` and in force at all times outside it (module docstring)."""
    out: list[Window] = []
    if start < horizon_start:
        out.append((start, min(end, horizon_start)))
    if end > horizon_end:
        out.append((max(start, horizon_end), end))
    lo, hi = max(start, horizon_start), min(end, horizon_end)
    for period in periods:
        if hi <= lo:
            break
        tz = timezone(timedelta(seconds=period.start.offset_s))
        day = datetime.fromtimestamp(lo, tz).replace(hour=0, minute=0, second=0, microsecond=0) - timedelta(days=1)
        last = datetime.fromtimestamp(hi, tz)
        while day <= last:
            if "ANY" in period.days or WEEKDAYS[day.weekday()] in period.days:
                a = day.timestamp() + period.start.seconds
                # the end's own time zone: 23:00+01:00 ends at 22:00Z whatever the start's zone
                b = day.timestamp() + period.end.seconds + period.start.offset_s - period.end.offset_s
                if b <= a:
                    b += 86400.0
                a, b = max(a, lo), min(b, hi)
                if b > a:
                    out.append((a, b))
            day += timedelta(days=1)
    return merge_windows(out)


def merge_windows(windows: Sequence[Window]) -> list[Window]:
    """``windows`` sorted by start, overlapping or touching ones merged."""
    merged: list[list[float]] = []
    for a, b in sorted(windows):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]

