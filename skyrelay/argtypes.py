"""argparse ``type=`` functions for numeric options: a bad value is argparse's one-line error and exit 2.

``float()`` alone takes ``nan``, ``inf`` and ``1e308``; every option here is finite and inside a range
that means something, so ``--speedup nan`` or ``--jobs 0`` stops at the command line instead of deep in
a run (or, for ``--jobs 0``, with exit 1).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["int_in", "float_in", "SEED", "utc_time", "operator_id"]


def int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An integer option in ``[lo, hi]``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} is outside {lo}..{hi}")
        return v

    parse.__name__ = "integer"
    return parse


def float_in(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
    """A finite number option in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v) or not (v > lo if lo_open else v >= lo) or v > hi:
            bound = f"> {lo:g}" if lo_open else f">= {lo:g}"
            raise argparse.ArgumentTypeError(f"{text} is not a finite number {bound} and <= {hi:g}")
        return v

    parse.__name__ = "number"
    return parse


def utc_time(text: str) -> float:
    """An RFC 3339 date-time with its time zone (``2027-06-05T10:00:00Z``) as Unix seconds UTC."""
    from planner.time_windows import parse_rfc3339

    return parse_rfc3339(text, "the time", argparse.ArgumentTypeError)


utc_time.__name__ = "RFC 3339 time"

SEED = int_in(0, 2**64 - 1)
"""A random seed: numpy's generators take non-negative integers only (``--seed -1`` was a traceback)."""


def operator_id(text: str) -> str:
    """An OPEN_DRONE_ID_OPERATOR_ID: 1 to 20 printable ASCII characters (the message's ``char[20]``)."""
    if not 1 <= len(text) <= 20 or not all(" " < c <= "~" for c in text):
        raise argparse.ArgumentTypeError(f"an operator id is 1 to 20 printable ASCII characters without spaces, "
                                         f"got {text!r}")
    return text
