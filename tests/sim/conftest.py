"""Fixtures of the simulator tests (helpers in ``sim_harness``)."""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink's mavutil is imported anywhere

import pytest  # noqa: E402
from sim_harness import open_swarm  # noqa: E402

from sim import Swarm  # noqa: E402


@pytest.fixture
def swarms():
    """``make(vehicles, **options)`` opens (not starts) a swarm; all are stopped at the end."""
    made: list[Swarm] = []

    def make(vehicles: int = 1, **options) -> Swarm:
        s = open_swarm(vehicles, **options)
        made.append(s)
        return s

    yield make
    for s in made:
        s.stop()
