"""Following a mission: when it counts as finished, stale COMPLETE states, disarming early."""

from __future__ import annotations

import pytest

from missions.errors import MissionError
from missions.progress import MissionProgress, ProgressTracker


def test_a_complete_state_left_from_the_last_flight_does_not_end_a_new_follow():
    t = ProgressTracker(1)
    t.on_mission_current(4, 5, 5)  # the previous mission, complete
    seen = []
    fut = t.follow(seen.append)
    t.on_mission_current(4, 5, 5)
    assert not fut.done()
    t.on_mission_current(0, 5, 3)
    t.on_item_reached(0)
    t.on_mission_current(4, 5, 5)
    assert fut.result(timeout=0) == MissionProgress(4, 0, 5, 5)
    assert [p.state for p in seen] == [5, 3, 3, 5]


def test_without_mission_state_the_last_item_reached_finishes():
    t = ProgressTracker(1)
    fut = t.follow()
    t.on_mission_current(2, 3, 0)
    t.on_item_reached(1)
    assert not fut.done()
    t.on_item_reached(2)
    assert fut.result(timeout=0).finished


def test_disarming_before_the_end_fails_with_the_last_message():
    t = ProgressTracker(7)
    t.on_heartbeat(True)
    fut = t.follow()
    t.on_mission_current(1, 4, 3)
    t.on_text("Failsafe: battery")
    t.on_heartbeat(False)
    with pytest.raises(MissionError, match="system 7 disarmed at mission item 1 .*battery"):
        fut.result(timeout=0)
