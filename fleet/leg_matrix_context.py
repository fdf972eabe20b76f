"""The planning context a leg matrix shares with its workers: one roadmap per world, built once, here.

``planner.plan`` keeps a world's inflated copy, collision checker, enclosure proof and roadmap per
:class:`~planner.world.World` *object* (:mod:`planner.roadmap.cache`). A copy of a
:class:`~fleet.legs.PathLegs` sent to a worker holds a new World object, so every worker would build
all of that again; on the 50,000-building city that is ~14 CPU-s for the checker and ~190 CPU-s and
1.6 GB for the roadmap (675,560 vertices, 6.4 million edges), against tens of milliseconds a leg.

:func:`prepare` builds the context once in this process and adds to the roadmap, in ascending order,
the planes the legs' heights need (a query at a height with no plane adds one, and the graph after two
such additions depends on their order: adding them up front makes every process hold the same graph,
so a leg's answer does not depend on which worker planned it after which other leg). :class:`SharedLegs`
carries the leg source and that context in one object (one pickle, so the context's world *is* the
source's world on the other side); unpickling it registers the context for that world
(:func:`adopt`), so the worker's ``plan()`` finds it and builds nothing. Shared through the Ray object
store once, each worker deserialises it once (about 120 MB pickled for the 50,000-building city; the
world, the collision checker and the enclosure proof pack their polygons as arrays and WKB blobs,
which took the dump from 1.9 s to 0.45 s and the load from 2.0 s to 0.6 s, see their ``__getstate__``).

:func:`adopt` registers it with ``planner.roadmap.cache.adopt``; should ``plan()`` still not find it,
the worker warns and builds its own context, which gives the same answers, only slower.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

from fleet.legs import CachedLegSource, PathLegs

__all__ = ["SharedLegs", "prepare", "adopt", "leg_heights"]

Point3 = tuple[float, float, float]


class SharedLegs:
    """A leg source and its planning context (a ``planner.roadmap.cache.Context`` or None), pickled
    together; unpickling registers the context for the source's world (module docstring)."""

    def __init__(self, source: CachedLegSource, context: Any = None) -> None:
        self.source = source
        self.context = context

    def __getstate__(self) -> dict[str, Any]:
        return {"source": self.source, "context": self.context}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.source = state["source"]
        self.context = state["context"]
        if self.context is not None and not adopt(self.context):
            warnings.warn("the shared roadmap could not be registered in this worker; it builds its own",
                          RuntimeWarning, stacklevel=2)


def leg_heights(source: PathLegs, pairs: Sequence[tuple[Point3, Point3]]) -> list[float]:
    """The heights (ENU metres) at which ``source`` plans the legs ``pairs``, ascending: each end point
    lifted to ``altitude_m`` (untimed legs), or ``cruise_alt_m`` above it (timed legs)."""
    if source.kinematics is not None:
        lift = source.cruise_alt_m
        hs = {float(p[2]) + lift for ab in pairs for p in ab}
    elif source.altitude_m is not None:
        hs = {max(float(p[2]), float(source.altitude_m)) for ab in pairs for p in ab}
    else:
        hs = {float(p[2]) for ab in pairs for p in ab}
    return sorted(hs)


def prepare(source: CachedLegSource, pairs: Sequence[tuple[Point3, Point3]]) -> Any:
    """Build ``source``'s planning context in this process (module docstring) and return it; None for
    a source that does not plan (straight legs) or whose margins ``plan()`` would refuse anyway."""
    if not isinstance(source, PathLegs):
        return None
    from planner.problem import DEFAULT_CLEARANCE_M, DEFAULT_DRONE_RADIUS_M
    from planner.roadmap import options_context
    from planner.world import World

    opts = source.plan_options
    clearance = opts.get("clearance", DEFAULT_CLEARANCE_M)
    radius = opts.get("drone_radius", DEFAULT_DRONE_RADIUS_M)
    ok = all(isinstance(v, int | float) and math.isfinite(v) and v >= 0 for v in (clearance, radius))
    if not ok or not isinstance(source.world, World):
        return None
    ctx = options_context(source.world, float(clearance), float(radius), opts)
    ctx.enclosures  # noqa: B018 - built here so that no worker builds it
    if opts.get("algorithm", "auto") in ("auto", "roadmap") and opts.get("roadmap", True):
        roadmap = ctx.roadmap
        for h in leg_heights(source, pairs):
            roadmap.add_layer(h)
        ctx.save_if_grown()
    return ctx


def adopt(ctx: Any) -> bool:
    """Register ``ctx`` as the planning context of ``ctx.world`` in this process
    (``planner.roadmap.cache.adopt``); whether ``plan()`` now finds it."""
    from planner import roadmap

    roadmap.adopt(ctx)
    s = ctx.settings
    return roadmap.context(ctx.world, s.clearance_m, s.drone_radius_m, s.layers, ctx.disk) is ctx
