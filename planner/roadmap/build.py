"""A roadmap of the layered graph, built once per (world, clearance, drone radius, layer heights).

The layers of thesis chapter 6 over the inflated world: horizontal planes at chosen heights; on each,
the vertices are the corners of the prisms that block that height (and the roof corners of those whose
top is at it), and the edges join corners that see each other on the plane; consecutive planes are joined
by straight 3D edges. :mod:`planner.roadmap.search` answers a query on it; :mod:`planner.roadmap.cache`
keeps it on disk and in the process.

Frame and units: ENU metres. Every edge is checked exactly (no sampling) by the collision checker's
own compiled test (:mod:`planner.collision.kernels`; GEOS where it is not certain): on a plane, one
compiled pass (:func:`planner.roadmap.geometry.plane_edges`) walks each vertex's candidates and tests
each once; an edge between planes with :meth:`CollisionChecker.segments_free`. The planes are
independent and built on ``BUILD_THREADS`` (2) threads (the compiled passes, GEOS and the k-d trees
release the GIL), one at a time above ``THREADED_MAX_CORNERS`` corners (peak memory). The CSR
adjacency is assembled by a compiled counting pass.

Choices (and why):

* Layer heights (``layers=None``): the distinct heights of the inflated prisms' bottoms (above the floor)
  and tops (under the ceiling) and a top plane 20 % above the highest (clipped to the ceiling), capped at
  ``max_layers`` (default 8) by the rule of :func:`planner.layered_graph.choose_planes` (lowest, top and evenly
  spaced quantiles). A query at a height with no plane within ``0.5 m`` adds one there
  (:meth:`Roadmap.add_layer`): stations share a cruise altitude, so a fleet adds one plane, once.
* Candidate edges on a plane: the pairs of vertices within the radius that holds about ``neighbours``
  (default 128) of them whose line leaves both corners' polygons on one side (bitangents: a shortest
  path bends round a corner only along such a line), the Delaunay triangulation (long edges over open
  areas; it keeps the graph connected; GEOS's, three times faster than Qhull's on the many cocircular
  corners of boxes) and each vertex's ``knn`` (default 8) nearest; not the complete
  visibility graph (quadratic): the query shortcuts the graph path with the exact checker. Measured on
  thesis-1000: 64 neighbours 0.29 % gap, 128 neighbours 0.14 % (build 0.8 s to 0.9 s). Between planes:
  each vertex's ``up_links`` (default 4) nearest vertices of the plane above and of the plane below.
* Vertices are the footprints' corners (convex-hull corners for polygons), dropped when not free.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import numpy as np
import shapely

from planner.collision import CollisionChecker
from planner.layered_graph import TOP_FACTOR, choose_planes, footprint_hull
from planner.roadmap.adjacency import (
    _components,
    _csr,
    _csr_add,
    _first_of_each,
    _grown_components,
    _unique_pairs,
)
from planner.roadmap.geometry import bitangent_pairs, delaunay_edges, free3, plane_edges
from planner.roadmap.settings import RoadmapSettings

if TYPE_CHECKING:  # scipy.spatial is imported where a tree is made: a "no path" proof needs none (0.1-0.3 s)
    from scipy.spatial import cKDTree

__all__ = ["Roadmap", "LAYER_SNAP_M", "default_heights"]

#: a query height this close to a plane (metres) uses that plane instead of adding one
LAYER_SNAP_M = 0.5
#: threads building the planes (``SKYRELAY_BUILD_THREADS``; default: 2, at most the CPU count)
BUILD_THREADS = max(1, int(os.environ.get("SKYRELAY_BUILD_THREADS", min(2, os.cpu_count() or 1))))
#: worlds with more corners than this build one plane at a time: two planes at once hold twice the
#: temporary arrays (10,000 boxes: a peak of about 340 MB resident against 260 MB)
THREADED_MAX_CORNERS = 20_000
#: a plane with at most this many vertices answers a query's nearest vertices by one vectorised pass
#: over its vertices instead of a k-d tree (see :meth:`Roadmap.nearest`)
NEAREST_SCAN_MAX = 20_000


class Roadmap:
    """Vertices ``V`` ((n, 3) metres), their plane ``layer`` ((n,) index into ``heights``) and a symmetric
    CSR adjacency (``indptr``, ``indices``); ``comp`` labels connected components (int32, labelled here
    unless given: the cache file keeps them, so a load needs no graph pass and no scipy.sparse; a
    derived roadmap's may be coarser, :mod:`planner.roadmap.derivation`: different labels always mean
    disconnected)."""

    def __init__(self, checker: CollisionChecker, settings: RoadmapSettings, V: np.ndarray, layer: np.ndarray,
                 heights: np.ndarray, indptr: np.ndarray, indices: np.ndarray, build_s: float = 0.0,
                 comp: np.ndarray | None = None):
        self.checker = checker
        self.settings = settings
        self.V = V
        self.layer = layer
        self.heights = heights
        self.indptr = indptr
        self.indices = indices
        self.build_s = build_s
        self.dirty = False
        self._table_cache: np.ndarray | None = None
        self._trees: dict[int, tuple[cKDTree, np.ndarray]] = {}
        self._plane_xy: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.comp = _components(indptr, indices, len(V)) if comp is None else comp

    @property
    def _table(self) -> np.ndarray:
        if self._table_cache is None:
            self._table_cache = _corner_table(self.checker)
        return self._table_cache

    # ---- construction ------------------------------------------------------------------------------
    @classmethod
    def build(cls, checker: CollisionChecker, settings: RoadmapSettings) -> Roadmap:
        """Build every plane and the edges between consecutive planes (vectorised; see the docstring)."""
        t0 = time.perf_counter()
        heights = np.asarray(settings.layers, dtype=float) if settings.layers else default_heights(
            checker, settings.max_layers)
        heights = np.unique(heights)
        table = _corner_table(checker)
        Vs, Ls, Es = [], [], []
        base = 0
        # the planes are independent: two threads (the compiled tests, GEOS and the k-d trees release
        # the GIL), largest first
        order = sorted(range(len(heights)), key=lambda k: -int(((checker._zlo <= heights[k])
                                                                & (heights[k] <= checker._zhi)).sum()))
        threads = BUILD_THREADS if len(table) <= THREADED_MAX_CORNERS else 1
        done = dict(zip(order, _map(lambda k: _plane(checker, table, float(heights[k]), settings), order, threads),
                        strict=True))
        trees: dict[int, cKDTree | None] = {}
        for k in range(len(heights)):
            V, E, trees[k] = done[k]
            Vs.append(V)
            Ls.append(np.full(len(V), k, dtype=np.int32))
            Es.append(E + base)
            base += len(V)
        V = np.concatenate(Vs) if Vs else np.zeros((0, 3))
        layer = np.concatenate(Ls) if Ls else np.zeros(0, dtype=np.int32)
        ids = {k: np.nonzero(layer == k)[0] for k in range(len(heights))}
        Es.extend(_map(lambda k: _between(checker, V, layer, k, k + 1, settings.up_links, trees, ids),
                       range(len(heights) - 1), threads))
        E = np.concatenate(Es) if Es else np.zeros((0, 2), dtype=np.int64)
        indptr, indices = _csr(E, len(V))
        r = cls(checker, settings, V, layer, heights, indptr, indices, time.perf_counter() - t0)
        r._table_cache = table
        # the planes' k-d trees (over their vertices in id order) are the queries' too
        r._trees.update({k: (t, ids[k]) for k, t in trees.items() if t is not None})
        return r

    def add_layer(self, h: float) -> int:
        """Index of the plane at height ``h`` (metres), built and joined to its neighbours when missing."""
        if len(self.heights):
            k = int(np.argmin(np.abs(self.heights - h)))
            if abs(float(self.heights[k]) - h) <= LAYER_SNAP_M:
                return k
        V_new, E_new, _ = _plane(self.checker, self._table, float(h), self.settings)
        heights = np.sort(np.append(self.heights, h))
        k = int(np.searchsorted(heights, h))
        # renumber the planes above the new one
        layer = np.where(self.layer >= k, self.layer + 1, self.layer).astype(np.int32)
        n0 = len(self.V)
        V = np.concatenate([self.V, V_new])
        layer = np.concatenate([layer, np.full(len(V_new), k, dtype=np.int32)])
        # the planes now on either side of the new one were joined directly: keep those edges (they are
        # free) and add the new plane's links
        Es = [E_new + n0]
        for a, b in ((k - 1, k), (k, k + 1)):
            if 0 <= a and b < len(heights):
                Es.append(_between(self.checker, V, layer, a, b, self.settings.up_links))
        added = np.concatenate(Es).astype(np.int64).reshape(-1, 2)
        self.V, self.layer, self.heights = V, layer, heights
        self.indptr, self.indices = _csr_add(self.indptr, self.indices, np.ascontiguousarray(added), len(V))
        self.comp = _grown_components(self.comp, added, len(V))
        # vertex ids are kept: the planes' k-d trees (and vertex lists) move up with their planes
        self._trees = {q + (q >= k): t for q, t in self._trees.items()}
        self._plane_xy = {q + (q >= k): t for q, t in self._plane_xy.items()}
        self.dirty = True
        return k

    # ---- queries used by the planner ------------------------------------------------------------------
    def plane_tree(self, k: int) -> tuple[cKDTree, np.ndarray]:
        """A k-d tree over the x, y of plane ``k``'s vertices and their global indices."""
        hit = self._trees.get(k)
        if hit is None:
            from scipy.spatial import cKDTree  # see the imports above

            ids = np.nonzero(self.layer == k)[0]
            hit = (cKDTree(self.V[ids, :2]) if len(ids) else None, ids)
            self._trees[k] = hit
        return hit

    def plane_ids(self, k: int) -> np.ndarray:
        """The global indices (ascending) of plane ``k``'s vertices."""
        return self._plane_points(k)[1]

    def nearest(self, k: int, p: np.ndarray, count: int) -> np.ndarray:
        """Global indices of the ``count`` vertices of plane ``k`` nearest in x, y to ``p`` (metres; all of
        them when the plane has fewer), in no particular order.

        Choice: a plane of at most :data:`NEAREST_SCAN_MAX` vertices is scanned (squared distances and a
        partial sort: about 0.5 ms for Helsinki's 6,000-vertex planes) rather than given a k-d tree:
        a query asks a plane a few times, and a cached roadmap's one-shot ``skyrelay plan`` would
        otherwise pay for importing scipy.spatial (0.1-0.15 s of CPU) and a tree per plane (about
        8 ms each) before it answers. Larger planes (the metro city's) use :meth:`plane_tree`. Ties at
        the ``count``-th distance go to the lower index (the scan's stable order)."""
        xy, ids = self._plane_points(k)
        if len(ids) <= count:
            return ids
        if len(ids) > NEAREST_SCAN_MAX:
            tree, ids = self.plane_tree(k)
            _, nb = tree.query(np.asarray(p, dtype=float)[:2], k=count)
            return ids[np.atleast_1d(nb)]
        d = (xy[:, 0] - p[0]) ** 2 + (xy[:, 1] - p[1]) ** 2
        return ids[np.sort(np.argsort(d, kind="stable")[:count])]

    def _plane_points(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Plane ``k``'s vertices' x, y (m, 2) and their global indices."""
        hit = self._plane_xy.get(k)
        if hit is None:
            ids = np.nonzero(self.layer == k)[0]
            hit = (np.ascontiguousarray(self.V[ids, :2]), ids)
            self._plane_xy[k] = hit
        return hit

    @property
    def n_vertices(self) -> int:
        return len(self.V)

    @property
    def n_edges(self) -> int:
        return len(self.indices) // 2

    @property
    def nbytes(self) -> int:
        return int(self.V.nbytes + self.layer.nbytes + self.indptr.nbytes + self.indices.nbytes
                   + self.comp.nbytes)

    def summary(self) -> dict:
        return {"vertices": self.n_vertices, "edges": self.n_edges, "layers": [float(h) for h in self.heights],
                "components": int(self.comp.max() + 1) if len(self.comp) else 0,
                "megabytes": self.nbytes / 1e6, "build_s": self.build_s}


def _map(f, items, threads: int) -> list:
    """``[f(x) for x in items]``, on ``threads`` threads when more than one."""
    items = list(items)
    if threads <= 1 or len(items) <= 1:
        return [f(x) for x in items]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(f, items))


def default_heights(checker: CollisionChecker, max_layers: int) -> np.ndarray:
    """The planes of the module docstring: bottoms, tops and a top plane, at most ``max_layers``."""
    b = checker.bounds
    hs = []
    for p in checker.prisms:
        if b.zmin < p.zmin < b.zmax:
            hs.append(p.zmin)
        if b.zmin < p.zmax < b.zmax:
            hs.append(p.zmax)
    if not hs:
        return np.array([min(b.zmin + 10.0, b.zmax)])
    top = min(TOP_FACTOR * max(hs), b.zmax)
    return choose_planes(np.array(hs + [top]), (top,), max(max_layers, 2))


def _corner_table(checker: CollisionChecker) -> np.ndarray:
    """Every prism's candidate corners: rows (x, y, prism index, x, y of the previous and of the next
    corner on its ring), (m, 7)."""
    return _corner_rows(checker.prisms, 0)


def _corner_rows(prisms, first_index: int) -> np.ndarray:
    """The rows of :func:`_corner_table` for ``prisms``, numbered from ``first_index``."""
    rings = _rings(prisms)
    if not rings:
        return np.zeros((0, 7))
    counts = np.array([len(c) for c in rings], dtype=np.int64)
    c = np.concatenate(rings).reshape(-1, 2)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    k = np.arange(len(c)) - first
    cnt = np.repeat(counts, counts)
    prev = first + (k - 1) % cnt
    nxt = first + (k + 1) % cnt
    owner = np.repeat(np.arange(len(rings)) + first_index, counts)
    return np.column_stack([c, owner, c[prev], c[nxt]])


def _rings(prisms) -> list[np.ndarray]:
    """Each prism's candidate corners (m, 2): a box's footprint, a polygon's convex-hull corners.

    The hulls are one vectorised GEOS call over every polygon (the same corners, in the same order, as
    :func:`planner.layered_graph.footprint_hull` gives one at a time, which took 2.9 s of the
    50,000-building city's build; on 5,000 buildings the rings took 0.16 s one by one, 0.09 s so); a
    hull that is not a polygon (a degenerate footprint) falls back to that function."""
    rings = [p.footprint for p in prisms]
    polys = [i for i, p in enumerate(prisms) if not p.is_box and len(p.footprint) > 2]
    if not polys:
        return rings
    counts = [len(rings[i]) for i in polys]
    xy = np.concatenate([rings[i] for i in polys])
    hulls = shapely.convex_hull(shapely.multipoints(shapely.points(xy), indices=np.repeat(np.arange(len(polys)),
                                                                                          counts)))
    is_polygon = shapely.get_type_id(hulls) == shapely.GeometryType.POLYGON
    coords, owner = shapely.get_coordinates(shapely.get_exterior_ring(hulls[is_polygon]), return_index=True)
    per_hull = np.split(coords, np.cumsum(np.bincount(owner, minlength=int(is_polygon.sum())))[:-1])
    hull_of = iter(per_hull)
    for j, i in enumerate(polys):
        rings[i] = next(hull_of)[:-1] if is_polygon[j] else footprint_hull(rings[i])
    return rings


def _plane(checker: CollisionChecker, table: np.ndarray, h: float, settings: RoadmapSettings,
           ) -> tuple[np.ndarray, np.ndarray, cKDTree | None]:
    """Vertices (m, 3) and free edges (e, 2), local indices, of the plane at height ``h``, and the k-d
    tree over the vertices' x, y (None when fewer than two)."""
    blocking = (checker._zlo <= h) & (h <= checker._zhi)
    zmax = np.array([p.zmax for p in checker.prisms])
    roof = np.abs(zmax - h) <= 1e-6
    owner = table[:, 2].astype(np.int64)
    use = (blocking | roof)[owner] if len(owner) else np.zeros(0, dtype=bool)
    t = table[use]
    b = checker.bounds
    t = t[(t[:, 0] >= b.xmin) & (t[:, 0] <= b.xmax) & (t[:, 1] >= b.ymin) & (t[:, 1] <= b.ymax)]
    if len(t):
        t = t[_first_of_each(np.round(t[:, :2], 6))]
    P = np.column_stack([t[:, :2], np.full(len(t), h)])
    if len(P):
        free = checker.points_free(P)
        P, t = P[free], t[free]
    if len(P) < 2:
        return P, np.zeros((0, 2), dtype=np.int64), None
    xy = P[:, :2]
    from scipy.spatial import cKDTree  # see the imports above

    radius = _radius(xy, settings.neighbours) if settings.neighbours > 0 and len(xy) > 2 else 0.0
    tree = cKDTree(xy)
    E = plane_edges(checker, xy, h, t[:, 3:5], t[:, 5:7], radius, _extra_pairs(xy, settings.knn, tree))
    return P, E, tree


def _candidates(xy: np.ndarray, prev: np.ndarray, nxt: np.ndarray, knn: int, neighbours: int) -> np.ndarray:
    """Unique pairs (i < j): Delaunay edges, k nearest neighbours, and the bitangent pairs within the
    radius that holds about ``neighbours`` vertices around each."""
    from scipy.spatial import cKDTree  # see the imports above

    pairs = []
    if neighbours > 0 and len(xy) > 2:
        pairs.append(bitangent_pairs(xy, prev, nxt, _radius(xy, neighbours)))
    pairs.append(_extra_pairs(xy, knn, cKDTree(xy)))
    return _unique_pairs(np.concatenate(pairs), len(xy))


def _radius(xy: np.ndarray, neighbours: int) -> float:
    """The radius (metres) holding about ``neighbours`` of the points ``xy`` around each."""
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    area = max(float(np.prod(hi - lo)), 1.0)
    return float(np.sqrt(neighbours * area / (np.pi * len(xy))))


def _extra_pairs(xy: np.ndarray, knn: int, tree: cKDTree) -> np.ndarray:
    """The Delaunay edges and each point's ``knn`` nearest (pairs, any order, repeats)."""
    pairs = [delaunay_edges(xy)] if len(xy) >= 3 else []
    k = min(knn + 1, len(xy))
    _, nb = tree.query(xy, k=k)
    nb = np.asarray(nb).reshape(len(xy), -1)
    pairs.append(np.column_stack([np.repeat(np.arange(len(xy)), nb.shape[1]), nb.reshape(-1)]))
    return np.concatenate(pairs)


def _between(checker: CollisionChecker, V: np.ndarray, layer: np.ndarray, a: int, b: int,
             m: int, trees: dict | None = None, ids: dict | None = None) -> np.ndarray:
    """Free 3D edges between planes ``a`` and ``b``: each vertex to its ``m`` nearest on the other
    (``trees``/``ids``: the planes' k-d trees and vertex ids, when known)."""
    from scipy.spatial import cKDTree  # see the imports above

    ia = ids[a] if ids is not None else np.nonzero(layer == a)[0]
    ib = ids[b] if ids is not None else np.nonzero(layer == b)[0]
    if not len(ia) or not len(ib):
        return np.zeros((0, 2), dtype=np.int64)
    pairs = []
    for src, dst, q in ((ia, ib, b), (ib, ia, a)):
        k = min(m, len(dst))
        tree = trees.get(q) if trees is not None else None
        _, nb = (tree if tree is not None else cKDTree(V[dst, :2])).query(V[src, :2], k=k)
        nb = np.asarray(nb).reshape(len(src), -1)
        pairs.append(np.column_stack([np.repeat(src, nb.shape[1]), dst[nb.reshape(-1)]]))
    E = _unique_pairs(np.concatenate(pairs), len(V))
    return E[free3(checker, V[E[:, 0]], V[E[:, 1]])]
