"""The suite's one way to wait for something: :func:`wait_until`.

A test that waits for a vehicle, a service or a file asks for the condition it needs, bounded in
time, instead of writing out a poll-until-deadline loop or sleeping for "long enough". The test then
asserts on what came back, in its own words: ``wait_until`` never raises on a timeout.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

__all__ = ["wait_until"]

T = TypeVar("T")


def wait_until(predicate: Callable[[], T], timeout_s: float, interval_s: float = 0.05) -> T:
    """Call ``predicate`` until it returns a truthy value, and return that value; after ``timeout_s``
    seconds (monotonic clock) return its last, falsy, value.

    ``predicate`` is called at least once, and once more at the end of the time if the last call
    came before it. Between calls the wait is ``interval_s`` seconds (clipped to the time left);
    ``interval_s=0`` for a predicate that blocks by itself (a ``recv_match(timeout=...)``). So the loop
    is bounded in time and, with ``interval_s > 0``, in count.
    """
    end = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        left = end - time.monotonic()
        if left <= 0:
            return value
        if interval_s > 0:
            time.sleep(min(interval_s, left))
