"""Where roadmaps live: one per world and settings in the process, and on disk beside the world file.

In the process, :func:`context` keeps the inflated world, its collision checker, its enclosure proof
(:class:`~planner.reachability.Enclosures`) and its roadmap for the last ``MAX_CONTEXTS`` (world,
margins, layer settings), keyed on the identity of the :class:`~planner.world.World` object (hashing a
city per call would cost more than a query; a world is immutable, and a changed one is a new object).
A world that is a live one plus no-fly zones (the dispatcher's, after ``add_no_fly``: same obstacles
object, the old zones first) gets its roadmap derived from that one (:mod:`planner.roadmap.derivation`)
instead of a new build, and is not written to disk.

On disk: ``<world file>.roadmap-<settings digest>.npz`` next to the world file the :class:`World` was
loaded from (``World.source``), arrays only (``numpy.load(allow_pickle=False)``: the graph and the labels
of its connected components, so a load labels nothing and imports no scipy.sparse) with a JSON header
holding the digest of the world's canonical JSON and the settings and a SHA-256 of the arrays. A file
whose digest differs (the world changed) is rebuilt; one that cannot be read, has the wrong arrays or a
wrong checksum is rebuilt with a :class:`RoadmapCacheWarning`; it is never trusted. A directory that
cannot be written is skipped silently: the cache is an optimisation.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
import weakref
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from planner.collision import CollisionChecker
from planner.reachability import Enclosures
from planner.roadmap.settings import FORMAT, RoadmapSettings
from planner.world import World

if TYPE_CHECKING:  # planner.roadmap.build (its compiled builders, numba) is imported where a roadmap is made
    from planner.roadmap.build import Roadmap

__all__ = ["Context", "context", "adopt", "RoadmapCacheWarning", "cache_path", "load_or_build", "world_digest",
           "MAX_CONTEXTS", "clear"]

MAX_CONTEXTS = 8
_ARRAYS = ("V", "layer", "heights", "indptr", "indices", "comp")


class RoadmapCacheWarning(UserWarning):
    """A roadmap cache file was unreadable or inconsistent and is being rebuilt."""


@dataclass
class Context:
    """Everything about one (world, margins, settings) that plan() reuses between calls."""

    world: World
    settings: RoadmapSettings
    checker: CollisionChecker
    disk: bool = True
    _enclosures: Enclosures | None = field(default=None, repr=False)
    _roadmap: Roadmap | None = field(default=None, repr=False)
    loaded_from: str | None = None
    #: the context of the same world before prisms were added, and how many prisms it had
    parent: Context | None = field(default=None, repr=False)
    parent_prisms: int = 0

    @property
    def enclosures(self) -> Enclosures:
        if self._enclosures is None:
            self._enclosures = Enclosures(self.checker)
        return self._enclosures

    @property
    def roadmap(self) -> Roadmap:
        if self._roadmap is None:
            if self.parent is not None and self.parent._roadmap is not None:
                from planner.roadmap.derivation import derive

                self._roadmap = derive(self.parent._roadmap, self.checker, self.parent_prisms)
                self.loaded_from = "derived"
            else:
                self._roadmap, self.loaded_from = load_or_build(self.world, self.checker, self.settings,
                                                                self.disk)
            self.parent = None
        return self._roadmap

    def save_if_grown(self) -> None:
        """Write the roadmap back when a query added a plane to it (disk cache only)."""
        r = self._roadmap
        if r is not None and r.dirty and self.disk and self.loaded_from != "derived":
            path = cache_path(self.world, self.settings)
            if path is not None:
                _save(path, r, world_digest(self.world), self.settings)
            r.dirty = False


_contexts: OrderedDict[tuple, tuple[weakref.ref, Context]] = OrderedDict()


def context(world: World, clearance_m: float, drone_radius_m: float, layers: tuple[float, ...] | None = None,
            disk: bool = True) -> Context:
    """The shared :class:`Context` of ``world`` with these margins (metres) and planes."""
    settings = RoadmapSettings(float(clearance_m), float(drone_radius_m),
                               None if layers is None else tuple(float(h) for h in layers))
    key = (id(world), settings, disk)
    hit = _contexts.get(key)
    if hit is not None and hit[0]() is world:
        _contexts.move_to_end(key)
        return hit[1]
    parent = _grown_from(world, settings, disk)
    if parent is not None:
        # the old inflated prisms are reused; only the new no-fly zones are inflated
        margin = drone_radius_m + clearance_m
        n_old = len(parent.world.no_fly)
        grown = World(world.origin, world.bounds, (), world.no_fly[n_old:]).inflated(margin).no_fly
        inflated = replace(parent.checker.world, no_fly=parent.checker.world.no_fly + grown)
        ctx = Context(world, settings, parent.checker.extended(inflated), disk, parent=parent,
                      parent_prisms=len(parent.checker.prisms))
    else:
        ctx = Context(world, settings, CollisionChecker(world.inflated(drone_radius_m + clearance_m)), disk)
    _remember(key, world, ctx)
    return ctx


def adopt(ctx: Context) -> None:
    """Register ``ctx``, built in another process and unpickled here (a Ray worker's copy of the
    driver's), as the context of ``ctx.world`` with its settings: :func:`context` (so ``plan()``)
    then finds it and builds nothing."""
    _remember((id(ctx.world), ctx.settings, ctx.disk), ctx.world, ctx)


def _remember(key: tuple, world: World, ctx: Context) -> None:
    _contexts[key] = (weakref.ref(world), ctx)
    _contexts.move_to_end(key)
    while len(_contexts) > MAX_CONTEXTS:
        _contexts.popitem(last=False)


def _grown_from(world: World, settings: RoadmapSettings, disk: bool) -> Context | None:
    """A live context of the same world with fewer no-fly zones (the same objects, in order), if any.

    This is how the dispatcher changes its world (``replace(world, no_fly=world.no_fly + (zone,))``):
    the obstacles tuple is the same object and the old zones are a prefix of the new ones.
    """
    best = None
    for (_, s, d), (ref, ctx) in _contexts.items():
        old = ref()
        if old is None or s != settings or d != disk or old.obstacles is not world.obstacles:
            continue
        if old.bounds != world.bounds or old.origin != world.origin:
            continue
        n = len(old.no_fly)
        if n < len(world.no_fly) and all(a is b for a, b in zip(old.no_fly, world.no_fly[:n], strict=True)):
            if best is None or n > len(best.world.no_fly):
                best = ctx
    return best


def clear() -> None:
    """Forget every in-process context (tests use it to force a load from disk)."""
    _contexts.clear()


def world_digest(world: World) -> str:
    """SHA-256 of the world's canonical JSON (what the file would hold when saved)."""
    return hashlib.sha256(json.dumps(world.to_dict(), sort_keys=True).encode()).hexdigest()


def cache_path(world: World, settings: RoadmapSettings) -> Path | None:
    """The cache file beside the world's file, or None when the world was not loaded from a file."""
    if not world.source or not os.path.isfile(world.source):
        return None
    src = Path(world.source)
    tag = hashlib.sha256(repr(settings).encode()).hexdigest()[:12]
    return src.with_name(f"{src.name}.roadmap-{tag}.npz")


def load_or_build(world: World, checker: CollisionChecker, settings: RoadmapSettings,
                  disk: bool = True) -> tuple[Roadmap, str | None]:
    """The roadmap from the cache file when it is valid for this world, else built (and saved)."""
    from planner.roadmap.build import Roadmap

    path = cache_path(world, settings) if disk else None
    digest = world_digest(world) if path is not None else ""
    if path is not None and path.exists():
        try:
            arrays = _load(path, digest, settings)
        except _Stale:
            arrays = None
        except Exception as exc:  # noqa: BLE001 - anything wrong with the file means: do not trust it
            warnings.warn(f"roadmap cache {path} is unusable ({exc}); rebuilding it", RoadmapCacheWarning,
                          stacklevel=4)
            arrays = None
        if arrays is not None:
            V, layer, heights, indptr, indices, comp = (arrays[k] for k in _ARRAYS)
            return Roadmap(checker, settings, V, layer, heights, indptr, indices, comp=comp), str(path)
    roadmap = Roadmap.build(checker, settings)
    if path is not None:
        _save(path, roadmap, digest, settings)
    return roadmap, None


class _Stale(Exception):
    """The cache file belongs to another version of the world or other settings."""


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in _ARRAYS:
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode() + str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _save(path: Path, r: Roadmap, digest: str, settings: RoadmapSettings) -> None:
    arrays = {"V": r.V, "layer": r.layer, "heights": r.heights, "indptr": r.indptr, "indices": r.indices,
              "comp": r.comp}
    header = {"format": FORMAT, "world": digest, "settings": settings.digest(digest),
              "checksum": _checksum(arrays)}
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            np.savez(f, header=np.array(json.dumps(header)), **arrays)
        os.replace(tmp, path)
    except OSError:
        try:
            tmp.unlink()
        except OSError:
            pass


def _load(path: Path, digest: str, settings: RoadmapSettings) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        header = json.loads(str(z["header"][()]))
        if header.get("format") != FORMAT or header.get("world") != digest:
            raise _Stale()
        if header.get("settings") != settings.digest(digest):
            raise _Stale()
        arrays = {k: np.array(z[k]) for k in _ARRAYS}
    if _checksum(arrays) != header.get("checksum"):
        raise ValueError("checksum mismatch")
    V, layer, heights, indptr, indices, comp = (arrays[k] for k in _ARRAYS)
    n = len(V)
    ok = (V.ndim == 2 and V.shape[1] == 3 and V.dtype == np.float64 and layer.shape == (n,) and comp.shape == (n,)
          and comp.dtype.kind == "i" and (not n or (comp.min() >= 0 and comp.max() < n))
          and indptr.shape == (n + 1,) and indptr[0] == 0 and indptr[-1] == len(indices)
          and np.all(np.diff(indptr) >= 0) and (not len(indices) or (indices.min() >= 0 and indices.max() < n))
          and (not n or (layer.min() >= 0 and layer.max() < len(heights))) and np.all(np.isfinite(V)))
    if not ok:
        raise ValueError("arrays are inconsistent")
    arrays["layer"] = layer.astype(np.int32)
    arrays["indptr"] = indptr.astype(np.int64)
    arrays["indices"] = indices.astype(np.int32)
    arrays["comp"] = comp.astype(np.int32)
    return arrays
