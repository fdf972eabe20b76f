"""Shared worlds for the planner tests (import with `from planner_fixtures import ...`)."""

from __future__ import annotations

from planner.geo import Origin
from planner.world import Bounds, Prism, World

ORIGIN = Origin(47.397742, 8.545594, 488.0)


def make_world(prisms=(), bounds=(0, 0, 0, 200, 200, 60), no_fly=()) -> World:
    return World(ORIGIN, Bounds(*bounds), tuple(prisms), tuple(no_fly))


def city_world() -> World:
    """A few buildings, one tall enough to reach the ceiling, a bridge and a no-fly zone."""
    return make_world([
        Prism.box(40, 40, 0, 70, 160, 60, id="tower"),          # reaches the ceiling
        Prism.box(100, 20, 0, 130, 90, 25, id="low"),
        Prism.box(100, 120, 30, 180, 130, 40, id="bridge"),
        Prism.polygon([(140, 140), (175, 145), (170, 180), (150, 175)], 0, 35, id="poly"),
    ], no_fly=[Prism.polygon([(10, 170), (30, 170), (30, 190), (10, 190)], 0, 1000, id="nfz")])


def walled_goal_world(gap: float = 0.0, size: float = 200.0) -> World:
    """A goal at (150, 150) inside four walls up to the ceiling (a gap of ``gap`` metres in one wall)."""
    walls = [Prism.box(120, 120, 0, 180, 124, 60, id="s"), Prism.box(120, 176, 0, 180, 180, 60, id="n"),
             Prism.box(120, 120, 0, 124, 180, 60, id="w")]
    if gap > 0:
        walls += [Prism.box(176, 120, 0, 180, 150 - gap / 2, 60, id="e1"),
                  Prism.box(176, 150 + gap / 2, 0, 180, 180, 60, id="e2")]
    else:
        walls.append(Prism.box(176, 120, 0, 180, 180, 60, id="e"))
    return make_world(walls, bounds=(0, 0, 0, size, size, 60))
