"""Collision checking: the one exact segment-versus-prism checker every planner asks.

Modules, one concern each (imports flow down the list):

* :mod:`planner.collision.shapes`: the tolerance-shrunk, contact-closed shapes of the inflated prisms,
  and their WKB packing for pickles (numpy and shapely);
* :mod:`planner.collision.grid`: the tables the compiled phases read (the uniform grid over the shapes'
  envelopes, the rings as flat arrays; numpy and shapely);
* :mod:`planner.collision.kernels`: the compiled (numba) broad and narrow phases;
* :mod:`planner.collision.checker`: :class:`CollisionChecker` itself, GEOS where a sign is uncertain.

The kernels' names (:func:`segment_status`, :func:`segments_status`, :func:`points_status`) are loaded at
their first use, not with this package (:data:`_LAZY`): building a checker, and proving "no path" on it,
needs no numba. ENU metres throughout.
"""

from planner.collision.checker import DEFAULT_TOLERANCE_M, CollisionChecker, CollisionStats
from planner.collision.grid import KIND_BOX, KIND_RINGS, Grid, PolygonRings
from planner.collision.shapes import closed_shape, contacts, pack_geometries, shrunk_shape, unpack_geometries

#: public names whose module imports numba, loaded at the first access
_LAZY = {"segment_status": "planner.collision.kernels", "segments_status": "planner.collision.kernels",
         "points_status": "planner.collision.kernels"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'planner.collision' has no attribute {name!r}")


__all__ = [
    "CollisionChecker",
    "CollisionStats",
    "DEFAULT_TOLERANCE_M",
    "Grid",
    "PolygonRings",
    "KIND_BOX",
    "KIND_RINGS",
    "contacts",
    "shrunk_shape",
    "closed_shape",
    "pack_geometries",
    "unpack_geometries",
    "segment_status",
    "segments_status",
    "points_status",
]
