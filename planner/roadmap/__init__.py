"""The roadmap planner: the layered graph of thesis chapter 6 built once per world, queried per leg.

Modules, one concern each (imports flow down the list):

* :mod:`planner.roadmap.settings`: what a roadmap depends on besides the world, the cache format;
* :mod:`planner.roadmap.adjacency`: CSR adjacency and connected components (compiled);
* :mod:`planner.roadmap.geometry`: candidate edges on a plane and their exact tests (compiled);
* :mod:`planner.roadmap.build`: :class:`Roadmap`, its planes and the edges between them;
* :mod:`planner.roadmap.derivation`: the roadmap of a world that gained no-fly zones, from the old one;
* :mod:`planner.roadmap.cache`: one :class:`Context` per world in the process, the ``.npz`` beside the
  world file;
* :mod:`planner.roadmap.search`: one query: connect, compiled A* over the CSR graph, prune;
* :mod:`planner.roadmap.solver`: ``solve_roadmap`` (``algorithm="roadmap"``, the first stage of
  ``"auto"``) and the proof of "no path".

The names of the compiled modules (build, derivation, geometry, adjacency, search) are loaded at their
first use (:data:`_LAZY`), not with this package: a planning context is made, and "no path" proved,
without importing numba or scipy (the command line's start-up). ENU metres throughout.
"""

from planner.roadmap.cache import (
    MAX_CONTEXTS,
    Context,
    RoadmapCacheWarning,
    adopt,
    cache_path,
    clear,
    context,
    load_or_build,
    world_digest,
)
from planner.roadmap.settings import FORMAT, RoadmapSettings
from planner.roadmap.solver import options_context, problem_context, prove_no_path, solve_roadmap

#: public name -> the module (importing numba) that defines it, loaded at the first access
_LAZY = {
    "Roadmap": "planner.roadmap.build",
    "LAYER_SNAP_M": "planner.roadmap.build",
    "default_heights": "planner.roadmap.build",
    "unique_sorted": "planner.roadmap.adjacency",
    "level_free": "planner.roadmap.geometry",
    "free3": "planner.roadmap.geometry",
    "bitangent": "planner.roadmap.geometry",
    "bitangent_pairs": "planner.roadmap.geometry",
    "delaunay_edges": "planner.roadmap.geometry",
    "plane_edges": "planner.roadmap.geometry",
    "derive": "planner.roadmap.derivation",
    "query": "planner.roadmap.search",
    "anchors": "planner.roadmap.search",
    "anchor_geometry": "planner.roadmap.search",
    "links": "planner.roadmap.search",
    "RoadmapMiss": "planner.roadmap.search",
    "DEFAULT_CONNECT_K": "planner.roadmap.search",
    "DEFAULT_VERTICAL_WEIGHTS": "planner.roadmap.search",
    "DEFAULT_ANY_ANGLE": "planner.roadmap.search",
    "DEFAULT_BOUND_GAP": "planner.roadmap.search",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'planner.roadmap' has no attribute {name!r}")


__all__ = [
    "RoadmapSettings",
    "FORMAT",
    "Context",
    "context",
    "adopt",
    "clear",
    "cache_path",
    "load_or_build",
    "world_digest",
    "MAX_CONTEXTS",
    "RoadmapCacheWarning",
    "solve_roadmap",
    "problem_context",
    "options_context",
    "prove_no_path",
    *_LAZY,
]
