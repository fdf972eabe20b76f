"""Separation measured from tracks (fleet.dispatch.separation): losses, pairs, closest approach, with many
vehicles on the ground (only those airborne in a stretch of time are compared)."""

from __future__ import annotations

import numpy as np

from fleet.dispatch.separation import separation
from planner import World
from tests.fleet.dispatch.core_harness import WORLD


def _track(world: World, t: np.ndarray, xyz: np.ndarray) -> list[tuple[float, float, float, float]]:
    geo = world.to_geodetic(xyz)
    return [(float(ti), float(g[0]), float(g[1]), float(g[2])) for ti, g in zip(t, geo, strict=True)]


def _flight(t: np.ndarray, a: tuple[float, float], b: tuple[float, float], t_up: float, t_down: float,
            alt: float) -> np.ndarray:
    """On the ground at ``a`` until ``t_up``, at ``alt`` from ``a`` to ``b`` until ``t_down``, then down."""
    f = np.clip((t - t_up) / (t_down - t_up), 0.0, 1.0)[:, None]
    xy = np.asarray(a) + f * (np.asarray(b) - np.asarray(a))
    z = np.where((t > t_up) & (t < t_down), alt, 0.0)
    return np.column_stack([xy, z])


def test_two_crossing_flights_lose_separation_once_and_parked_vehicles_do_not_count():
    world = World.from_dict(WORLD)
    t = np.arange(0.0, 600.0, 0.5)
    tracks = {
        # cross at (200, 80) at t = 300 s, both at 40 m
        "a": _track(world, t, _flight(t, (100.0, 80.0), (300.0, 80.0), 200.0, 400.0, 40.0)),
        "b": _track(world, t, _flight(t, (200.0, -20.0), (200.0, 180.0), 200.0, 400.0, 40.0)),
        # the same crossing 20 m higher: separated vertically from both
        "c": _track(world, t, _flight(t, (200.0, -20.0), (200.0, 180.0), 200.0, 400.0, 60.0)),
    }
    for k in range(40):  # parked side by side, 1 m apart: on the ground, never a loss
        tracks[f"p{k}"] = _track(world, t, np.column_stack([np.full_like(t, 10.0 + k), np.zeros_like(t),
                                                            np.zeros_like(t)]))
    s = separation(world, tracks)
    assert s["losses"] == 1 and s["pairs"] == 1
    assert s["closest"]["vehicles"] == ["a", "b"] and abs(s["closest"]["t_s"] - 300.0) <= 0.5
    assert s["min_3d_m"] is not None and s["min_3d_m"] < 1.0


def test_a_loss_that_spans_chunks_of_time_counts_once():
    world = World.from_dict(WORLD)
    t = np.arange(0.0, 600.0, 0.5)
    # flying 6 m apart side by side for 300 s: more than one chunk (256 instants of 0.5 s)
    tracks = {"a": _track(world, t, _flight(t, (50.0, 70.0), (350.0, 70.0), 100.0, 400.0, 40.0)),
              "b": _track(world, t, _flight(t, (50.0, 76.0), (350.0, 76.0), 100.0, 400.0, 40.0))}
    s = separation(world, tracks)
    assert s["losses"] == 1 and s["pairs"] == 1
    assert abs(s["min_3d_m"] - 6.0) < 0.1
