"""QGC WPL 110 text files (Mission Planner, MAVProxy, QGC), read and written.

One header line ``QGC WPL 110``, then one item per line, 12 fields::

    INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT/X LON/Y ALT/Z AUTOCONTINUE

Home: ArduPilot (and QGC for 110 files) keep the home position as item 0 (frame 0, AMSL altitude). We
write it there and read it back out, so the mission items of :class:`WaypointFile` are numbered from 0
without it. ``home_at_zero=False`` reads a file whose line 0 is a real item (what PX4 tools write).

Choices: lat/lon written with 7 decimals (exact for degE7), every other number with Python's shortest
round-trip form (``nan`` for NaN), so round trips are lossless. Reading splits on any whitespace and skips
blank and ``#`` lines (pymavlink's tolerance); ``QGC WPL 120`` (old QGC, no home line) is read too. The
format has no fence or rally section. Errors name the file and line.

>>> from missions.items import MissionItem
>>> f = WaypointFile((MissionItem.at(0, 16, 47.3985, 8.5465, 30.0, current=1),), home=(47.3977420, 8.5455940, 488.0))
>>> text = dumps_wpl(f)
>>> text.splitlines()[1].split("\\t")[:4], loads_wpl(text).items[0].matches(f.items[0])
(['0', '1', '0', '16'], True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionFileError
from missions.items import GLOBAL_FRAMES, LOCAL_FRAMES, MAX_PLAN_ITEMS, MissionItem, local_xy, renumber
from planner.geo import from_e7, to_e7

__all__ = ["WaypointFile", "read_wpl", "write_wpl", "loads_wpl", "dumps_wpl"]

HEADER = "QGC WPL 110"


@dataclass(frozen=True)
class WaypointFile:
    """Mission items (seq from 0) and the home line, ``(lat deg, lon deg, alt m AMSL)`` or None."""

    items: tuple[MissionItem, ...]
    home: tuple[float, float, float] | None = None


def _fmt(v: float) -> str:
    if math.isnan(v):
        return "nan"
    return str(int(v)) if float(v).is_integer() and abs(v) < 2**53 else repr(float(v))


def _line(index: int, item: MissionItem) -> str:
    if item.frame in GLOBAL_FRAMES:
        x, y = f"{from_e7(item.x):.7f}", f"{from_e7(item.y):.7f}"
    elif item.frame in LOCAL_FRAMES:
        x, y = _fmt(item.x / 1e4), _fmt(item.y / 1e4)
    else:
        x, y = str(item.x), str(item.y)
    fields = [str(index), str(item.current), str(item.frame), str(item.command),
              *(_fmt(p) for p in item.params), x, y, _fmt(item.z), str(item.autocontinue)]
    return "\t".join(fields)


def dumps_wpl(wp: WaypointFile) -> str:
    """The WPL 110 text: home line 0 (the first global item's position at 0 m if no home), then items."""
    home = wp.home
    if home is None:
        first = next((i for i in wp.items if i.is_global), None)
        home = (first.lat, first.lon, 0.0) if first is not None else (0.0, 0.0, 0.0)
    home_item = MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, home[0], home[1], home[2],
                               frame=mavlink.MAV_FRAME_GLOBAL, current=1)
    lines = [HEADER, _line(0, home_item)]
    lines += [_line(i + 1, it.with_seq(i + 1, current=0)) for i, it in enumerate(wp.items)]
    return "\n".join(lines) + "\n"


def write_wpl(wp: WaypointFile, path: str | Path) -> None:
    Path(path).write_text(dumps_wpl(wp))


def read_wpl(path: str | Path, home_at_zero: bool = True) -> WaypointFile:
    p = Path(path)
    data = p.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MissionFileError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    return loads_wpl(text, source=str(p), home_at_zero=home_at_zero)


def loads_wpl(text: str, source: str = "<wpl>", home_at_zero: bool = True) -> WaypointFile:
    """Parse WPL text; with ``home_at_zero`` line 0 is the home, not an item."""
    lines = text.splitlines()
    if not lines or lines[0].strip() not in ("QGC WPL 110", "QGC WPL 120"):
        first = lines[0].strip() if lines else ""
        raise MissionFileError(f"{source}: line 1: expected 'QGC WPL 110', got {first[:40]!r}")
    if lines[0].strip() == "QGC WPL 120":
        home_at_zero = False
    rows = sum(1 for raw in lines[1:] if raw.strip() and not raw.lstrip().startswith("#"))
    if rows - int(home_at_zero) > MAX_PLAN_ITEMS:  # before building any item
        raise MissionFileError(f"{source}: {rows - int(home_at_zero)} items; a MAVLink plan holds at most "
                               f"{MAX_PLAN_ITEMS} (MISSION_COUNT is a uint16)")
    items: list[MissionItem] = []
    for n, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        items.append(_parse_line(line, f"{source}: line {n}", len(items)))
    home = None
    if home_at_zero and items:
        h = items.pop(0)
        home = (h.lat, h.lon, h.z) if h.is_global else None
    return WaypointFile(renumber(items, 0), home)


def _parse_line(line: str, where: str, expected_index: int) -> MissionItem:
    f = line.split()
    if len(f) != 12:
        raise MissionFileError(f"{where}: expected 12 fields, got {len(f)}")
    try:
        index, current, frame, command = (int(v) for v in f[:4])
        auto = int(float(f[11]))
    except (ValueError, OverflowError):
        raise MissionFileError(f"{where}: index, current, frame, command and autocontinue must be integers") from None
    if index != expected_index:
        raise MissionFileError(f"{where}: index {index}, expected {expected_index}")
    try:
        p = [float(v) for v in f[4:11]]
    except ValueError:
        raise MissionFileError(f"{where}: a parameter is not a number") from None
    names = ("param1", "param2", "param3", "param4", "x", "y", "z")
    for name, value in zip(names, p, strict=True):
        if math.isinf(value) or (math.isnan(value) and name in ("x", "y")):
            raise MissionFileError(f"{where}: {name} = {value} is not a finite number")
    try:
        if frame in GLOBAL_FRAMES:
            if not (-90 <= p[4] <= 90 and -180 <= p[5] <= 180):
                raise MissionFileError(f"{where}: latitude/longitude out of range: {f[8]} {f[9]}")
            x, y = to_e7(p[4]), to_e7(p[5])
        elif frame in LOCAL_FRAMES:
            x, y = local_xy(p[4], "x"), local_xy(p[5], "y")
        else:  # MAV_FRAME_MISSION and unknown frames: raw integers
            x, y = int(round(p[4])), int(round(p[5]))
        return MissionItem(index, frame, command, *p[:4], x, y, p[6], auto, current)
    except MissionFileError:
        raise
    except ValueError as exc:
        raise MissionFileError(f"{where}: {str(exc).replace(f'mission item {index}: ', '')}") from None
