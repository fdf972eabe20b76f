"""The shapes :class:`~planner.collision.CollisionChecker` tests against: each prism's footprint shrunk by
the tolerance, except where it touches the bounds or another prism (closed contacts; see the checker's
module docstring for why). ENU metres.
"""

from __future__ import annotations

import numpy as np
import shapely

from planner.world import Bounds

__all__ = ["contacts", "shrunk_shape", "closed_shape", "pack_geometries", "unpack_geometries"]


def contacts(raw: np.ndarray, bb: np.ndarray, b: Bounds, eps: float, only: np.ndarray | None = None,
             out: list[list[int]] | None = None) -> list[list[int]]:
    """Per prism, the indices of the prisms it touches (closer than ``2 eps``, heights overlapping) and
    ``-1`` when it touches a lateral side of the bounds. ``raw``: the footprints (shapely), ``bb``: the
    (n, 6) bounding boxes. With ``only`` (indices), just the contacts of those prisms (with any prism)
    are added to ``out`` (both ends of each pair)."""
    n = len(raw)
    if out is None:
        out = [[] for _ in range(n)]
    if not n:
        return out
    only = np.arange(n) if only is None else np.asarray(only, dtype=np.int64)
    if not len(only):
        return out
    near = 2.0 * eps
    o = bb[only]
    side = ((o[:, 0] <= b.xmin + near) | (o[:, 1] <= b.ymin + near)
            | (o[:, 3] >= b.xmax - near) | (o[:, 4] >= b.ymax - near))
    for i in only[side].tolist():
        out[i].append(-1)
    tree = shapely.STRtree(raw)
    qi, oj = tree.query(raw[only], predicate="dwithin", distance=near)
    qi = only[qi]
    lo_i, hi_i = np.minimum(qi, oj), np.maximum(qi, oj)
    key = np.unique(lo_i.astype(np.int64) * n + hi_i)
    qi, oj = key // n, key % n
    keep = qi < oj
    qi, oj = qi[keep], oj[keep]
    if not len(qi):
        return out
    # prisms that overlap leave no slit between them (convex footprints; a non-convex pair that overlaps
    # in one place and only touches in another keeps its slit there, a case we accept)
    ids = np.unique(np.concatenate([qi, oj]))
    inner = shapely.buffer(raw[ids], -2.0 * eps, join_style="mitre")
    inner_of = dict(zip(ids.tolist(), inner, strict=True))
    apart = ~shapely.intersects(np.array([inner_of[i] for i in qi.tolist()], dtype=object),
                                np.array([inner_of[j] for j in oj.tolist()], dtype=object))
    qi, oj = qi[apart], oj[apart]
    lo = bb[:, 2]
    hi = bb[:, 5]
    overlap = (np.minimum(hi[qi], hi[oj]) - np.maximum(lo[qi], lo[oj])) > 0
    for i, j in zip(qi[overlap].tolist(), oj[overlap].tolist(), strict=True):
        out[i].append(j)
        out[j].append(i)
    return out


def shrunk_shape(p, raw, touching: list, at_bounds: bool, b: Bounds, eps: float):
    """The shape the checker tests prism ``p`` (footprint ``raw``) against; ``touching``: the footprints
    of the prisms it touches."""
    if touching or at_bounds:
        return closed_shape(raw, touching, at_bounds, b, eps)
    if p.is_box:
        x0, y0, _, x1, y1, _ = p.bbox
        return shapely.box(x0 + eps, y0 + eps, x1 - eps, y1 - eps)
    return shapely.buffer(raw, -eps, join_style="mitre")


def closed_shape(raw, touching: list, at_bounds: bool, b: Bounds, eps: float):
    """The footprint ``raw`` shrunk by ``eps`` except where it touches the bounds or the ``touching``
    footprints."""
    parts = [raw] + list(touching)
    if at_bounds:
        big = shapely.box(b.xmin - 1.0, b.ymin - 1.0, b.xmax + 1.0, b.ymax + 1.0)
        parts.append(big.difference(b.footprint))
    merged = shapely.buffer(shapely.union_all(parts), -eps, join_style="mitre")
    return shapely.intersection(merged, shapely.buffer(raw, eps, join_style="mitre"))


def pack_geometries(geoms: np.ndarray) -> tuple[bytes, np.ndarray]:
    """An array of shapely geometries as one WKB blob and each geometry's byte length, for pickling.

    Why: shapely pickles a geometry by itself (a reduce call and a WKB string each), so the checker's
    50,000 footprints and 50,000 shapes (and its STRtree's, pickled again) took most of a second each
    way, more under Ray's serialiser; ``shapely.to_wkb``/``from_wkb`` on a whole array take about
    50 ms. WKB holds float64 coordinates as they are and keeps each geometry's type (a Polygon stays a
    Polygon, unlike ``to_ragged_array``, which makes a mixed array all MultiPolygons), so the round
    trip is exact.
    """
    wkb = shapely.to_wkb(np.asarray(geoms, dtype=object).reshape(-1)).tolist() if len(geoms) else []
    return b"".join(wkb), np.array([len(w) for w in wkb], dtype=np.int64)


def unpack_geometries(blob: bytes, sizes: np.ndarray) -> np.ndarray:
    """The object array of geometries :func:`pack_geometries` packed."""
    ends = np.cumsum(sizes).tolist()
    out = np.empty(len(ends), dtype=object)
    if ends:
        view = memoryview(blob)
        out[:] = shapely.from_wkb(np.array([bytes(view[a:b]) for a, b in zip([0, *ends[:-1]], ends, strict=True)],
                                           dtype=object))
    return out
