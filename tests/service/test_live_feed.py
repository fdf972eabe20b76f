"""The WebSocket feed's frames, driven turn by turn (``LiveFeed._collect`` and ``_publish`` without the
loop's timer): a full frame first, then only the vehicles' changed fields, removals said, a vehicle at
rest or whose only change is its telemetry time not resent, and a subscriber that fell behind given the
whole fleet again."""

from __future__ import annotations

from skyrelay.service.live import LiveFeed, rounded, vehicle_changes


class _Fleet:
    """The three reads the feed makes of ``Operations``, from a dict the test changes."""

    def __init__(self) -> None:
        self.t_s = 0.0
        self.vehicles_now = {f"d{i}": {"id": f"d{i}", "x": 10.0 * i, "y": 5.0, "z": 0.0, "heading_deg": 90.0,
                                       "time_s": 0.0, "velocity_mps": [0.0, 0.0, 0.0], "mode": "LOITER",
                                       "parcel": None} for i in range(3)}

    def now_s(self) -> float:
        return self.t_s

    def vehicles(self):
        return [dict(v) for v in self.vehicles_now.values()]

    def events_after(self, seq: int):
        return []


def _turn(feed: LiveFeed, fleet: _Fleet, dt_s: float = 0.5) -> None:
    fleet.t_s += dt_s
    for v in fleet.vehicles_now.values():
        v["time_s"] = fleet.t_s
    feed._publish(*feed._collect())


def _drain(q) -> list[dict]:
    out = []
    while not q.empty():
        out.append(q.get_nowait())
    return out


def test_rounding_hides_jitter_and_the_telemetry_time_alone_is_no_change():
    before = {"d1": rounded({"id": "d1", "x": 1.01, "y": 2.0, "time_s": 3.0, "velocity_mps": [0.01, 0.0, 0.0]})}
    after = {"d1": rounded({"id": "d1", "x": 1.04, "y": 2.0, "time_s": 3.5, "velocity_mps": [0.03, 0.0, 0.0]})}
    assert vehicle_changes(before, after) == ([], [])
    moved = {"d1": rounded({"id": "d1", "x": 1.26, "y": 2.0, "time_s": 4.0, "velocity_mps": [0.5, 0.0, 0.0]})}
    assert vehicle_changes(before, moved) == ([{"id": "d1", "x": 1.3, "time_s": 4.0, "velocity_mps": [0.5, 0.0, 0.0]}],
                                              [])


def test_a_subscriber_gets_the_fleet_then_only_its_changes_and_removals():
    fleet = _Fleet()
    feed = LiveFeed(fleet)
    _turn(feed, fleet)
    q = feed.subscribe()
    first = _drain(q)
    assert [f["full"] for f in first] == [True] and len(first[0]["vehicles"]) == 3
    _turn(feed, fleet)
    assert _drain(q) == [{"type": "vehicles", "full": False, "t_s": 1.0, "vehicles": [], "removed": []}]
    fleet.vehicles_now["d1"]["x"] = 12.0
    fleet.vehicles_now["d2"]["parcel"] = "o7"
    del fleet.vehicles_now["d0"]
    _turn(feed, fleet)
    (frame,) = _drain(q)
    assert frame["vehicles"] == [{"id": "d1", "x": 12.0, "time_s": 1.5}, {"id": "d2", "parcel": "o7", "time_s": 1.5}]
    assert frame["removed"] == ["d0"] and not frame["full"]
    fleet.vehicles_now["d9"] = {"id": "d9", "x": 1.0, "y": 1.0}
    _turn(feed, fleet)
    assert _drain(q)[0]["vehicles"] == [{"id": "d9", "x": 1.0, "y": 1.0, "time_s": 2.0}]  # a new one in full


def test_a_subscriber_that_fell_behind_gets_the_whole_fleet_again():
    fleet = _Fleet()
    feed = LiveFeed(fleet, queue_frames=4)
    _turn(feed, fleet)
    q = feed.subscribe()
    for step in range(6):  # never read: its queue fills
        fleet.vehicles_now["d1"]["x"] = 20.0 + step
        _turn(feed, fleet)
    frames = _drain(q)
    full = [f for f in frames if f["full"]]
    assert full, frames
    last_full = max(i for i, f in enumerate(frames) if f["full"])
    state = {v["id"]: dict(v) for v in frames[last_full]["vehicles"]}
    for f in frames[last_full + 1:]:  # what the page does: merge the changes into its copy
        for change in f["vehicles"]:
            state.setdefault(change["id"], {}).update(change)
    assert state["d1"]["x"] == 25.0 and set(state) == {"d0", "d1", "d2"}
