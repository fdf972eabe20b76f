"""A roadmap for a world that only gained prisms (the dispatcher's new no-fly zone), from the old one.

:func:`derive` keeps the old roadmap's vertices and edges, drops the edges the new prisms block (and those
near prisms whose contacts they close) and the vertices they cover, and adds the new prisms' corners on
every plane, joined like a build joins them: to the vertices within the plane's density radius whose
line leaves the new corner's polygon on one side, to the nearest few, and to the nearest vertices of
the planes above and below. Every edge kept or added is checked exactly against the new world's
checker; only the region around the new prisms is looked at. ENU metres.

Choice: the derived roadmap's component labels are the old ones joined by the new edges, not a fresh
labelling of the graph (0.84 s of a 3.96 s re-plan on the 50,000-building city, relabelling its
675,560 vertices through scipy). Dropping edges can only split a component, so the labels are coarse:
two vertices with different labels are disconnected, two with one label may not be connected. The
search uses them only to skip a query whose ends are certainly apart; a query whose ends a new zone
has cut apart is searched and ends in the same :class:`~planner.roadmap.search.RoadmapMiss`, after
expanding the cut-off part (and the fallback of ``"auto"`` follows as before).
"""

from __future__ import annotations

import time

import numpy as np
import shapely

from planner.collision import CollisionChecker
from planner.roadmap.adjacency import _csr, _edges_of, _grown_components, _unique_pairs
from planner.roadmap.build import Roadmap, _corner_rows
from planner.roadmap.geometry import _rectangles_hit, free3, level_free

__all__ = ["derive"]


def derive(old: Roadmap, checker: CollisionChecker, n_old: int) -> Roadmap:
    """The roadmap of ``checker``'s world, whose prisms are ``old``'s first ``n_old`` plus new ones."""
    t0 = time.perf_counter()
    new = np.arange(n_old, len(checker.prisms))
    touched = _touching(checker, new)
    lo, hi = _boxes_of(checker, np.union1d(new, touched))
    V, layer = old.V, old.layer
    E = _edges_of(old.indptr, old.indices)
    near = np.nonzero(_rectangles_hit(V[E[:, 0]], V[E[:, 1]], lo, hi))[0]
    keep = np.ones(len(E), dtype=bool)
    if len(near):
        keep[near] = checker.segments_free(V[E[near, 0]], V[E[near, 1]])
    covered = np.nonzero(_rectangles_hit(V, V, lo, hi))[0]
    dead = covered[~checker.points_free(V[covered])] if len(covered) else covered
    alive = np.ones(len(V), dtype=bool)
    alive[dead] = False
    E = E[keep & alive[E[:, 0]] & alive[E[:, 1]]]
    Vs, Ls, Es = [V], [layer], [E]
    n = len(V)
    table = _corner_rows([checker.prisms[i] for i in new.tolist()], n_old)
    for k, h in enumerate(old.heights.tolist()):
        P, E_new = _new_corners(checker, old, table, k, h, n)
        if len(P):
            Vs.append(P)
            Ls.append(np.full(len(P), k, dtype=np.int32))
            Es.append(E_new)
            n += len(P)
    V2, L2 = np.concatenate(Vs), np.concatenate(Ls)
    added = np.arange(len(V), len(V2))
    for k in range(len(old.heights)):
        mine = added[L2[added] == k]
        for q in (k - 1, k + 1):
            if len(mine) and 0 <= q < len(old.heights):
                Es.append(_links_to_plane(checker, old, V2, L2, mine, q, old.settings.up_links))
    indptr, indices = _csr(np.concatenate(Es), len(V2))
    # the old labels joined by the new edges: coarse where the dropped edges split a component (see the
    # module docstring)
    fresh = np.concatenate(Es[1:]) if len(Es) > 1 else np.zeros((0, 2), dtype=np.int64)
    comp = _grown_components(old.comp, fresh.astype(np.int64).reshape(-1, 2), len(V2))
    r = Roadmap(checker, old.settings, V2, L2, old.heights.copy(), indptr, indices, time.perf_counter() - t0,
                comp=comp)
    # a plane that gained no vertex keeps its vertex ids, so its k-d tree is the old one
    grown = set(L2[added].tolist())
    r._trees.update({k: t for k, t in old._trees.items() if k not in grown})
    if old._table_cache is not None:
        # the corner table of the old prisms is the old one; the new prisms' rows follow
        r._table_cache = np.concatenate([old._table_cache, table])
    return r


def _touching(checker: CollisionChecker, new: np.ndarray) -> np.ndarray:
    """Old prisms within the checker's contact distance of a new one (their shapes may have changed)."""
    shapes = checker._raw
    tree = shapely.STRtree(shapes)
    _, oj = tree.query(shapes[new], predicate="dwithin", distance=2.0 * checker.tol_m + 1e-9)
    return np.setdiff1d(np.unique(oj), new)


def _boxes_of(checker: CollisionChecker, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """3D envelopes (lo, hi) of prisms ``idx`` (their footprints' bounds, a hair wider; heights)."""
    env = shapely.bounds(checker._raw[idx]).reshape(-1, 4)
    lo = np.column_stack([env[:, :2] - 1e-6, checker._zlo[idx]])
    hi = np.column_stack([env[:, 2:] + 1e-6, checker._zhi[idx]])
    return lo, hi


def _new_corners(checker: CollisionChecker, old: Roadmap, table: np.ndarray, k: int, h: float, base: int,
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The new prisms' free corners on plane ``k`` (height ``h``) and their level edges (global ids);
    ``table``: the new prisms' rows of the corner table."""
    blocking = (checker._zlo <= h) & (h <= checker._zhi)
    t = table[blocking[table[:, 2].astype(np.int64)]][:, [0, 1, 3, 4, 5, 6]]
    if not len(t):
        return np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    b = checker.bounds
    t = t[(t[:, 0] >= b.xmin) & (t[:, 0] <= b.xmax) & (t[:, 1] >= b.ymin) & (t[:, 1] <= b.ymax)]
    P = np.column_stack([t[:, :2], np.full(len(t), h)])
    free = checker.points_free(P) if len(P) else np.zeros(0, dtype=bool)
    P, t = P[free], t[free]
    if not len(P):
        return P, np.zeros((0, 2), dtype=np.int64)
    tree, ids = old.plane_tree(k)
    m = len(ids)
    # local ids: the plane's old vertices (their k-d tree is the old roadmap's), then the new ones
    xy_new = P[:, :2]
    if m:
        lo = np.minimum(old.V[ids, :2].min(axis=0), xy_new.min(axis=0))
        hi = np.maximum(old.V[ids, :2].max(axis=0), xy_new.max(axis=0))
    else:
        lo, hi = xy_new.min(axis=0), xy_new.max(axis=0)
    area = max(float(np.prod(hi - lo)), 1.0)
    radius = float(np.sqrt(old.settings.neighbours * area / (np.pi * (m + len(P)))))
    old_near = tree.query_ball_point(xy_new, radius) if m else [[] for _ in range(len(P))]
    dnew = np.hypot(*(xy_new[:, None, :] - xy_new[None, :, :]).transpose(2, 0, 1))
    pairs = []
    for r in range(len(P)):
        near = np.concatenate([np.asarray(old_near[r], dtype=np.int64), m + np.nonzero(dnew[r] <= radius)[0]])
        xy = np.vstack([old.V[ids[near[near < m]], :2], xy_new[near[near >= m] - m]])
        d = xy - P[r, :2]
        a, c = t[r, 2:4] - P[r, :2], t[r, 4:6] - P[r, :2]
        ca = d[:, 0] * a[1] - d[:, 1] * a[0]
        cb = d[:, 0] * c[1] - d[:, 1] * c[0]
        near = np.concatenate([near[near < m], near[near >= m]])[ca * cb >= -1e-9 * (np.abs(ca) + np.abs(cb) + 1.0)]
        pairs.append(np.column_stack([np.full(len(near), m + r), near]))
    # the nearest few: among the old vertices (their tree) and every other new corner (a handful)
    if m:
        _, nb = tree.query(xy_new, k=min(old.settings.knn + 1, m))
        nb = np.asarray(nb).reshape(len(P), -1)
        pairs.append(np.column_stack([np.repeat(np.arange(m, m + len(P)), nb.shape[1]), nb.reshape(-1)]))
    pairs.append(np.column_stack([np.repeat(np.arange(m, m + len(P)), len(P)), np.tile(np.arange(m, m + len(P)),
                                                                                       len(P))]))
    E = _unique_pairs(np.concatenate(pairs), m + len(P))
    allP = np.vstack([old.V[ids], P])
    E = E[level_free(checker, blocking, allP, E)]
    glob = np.concatenate([ids, base + np.arange(len(P))]).astype(np.int64)
    return P, glob[E]


def _links_to_plane(checker: CollisionChecker, old: Roadmap, V: np.ndarray, layer: np.ndarray, src: np.ndarray,
                    q: int, m: int) -> np.ndarray:
    """Free 3D edges from the new vertices ``src`` to plane ``q``: to the ``m`` nearest of its old vertices
    (the old roadmap's k-d tree) and to every new vertex on it (a handful)."""
    tree, ids = old.plane_tree(q)
    Es = []
    if tree is not None and len(ids):
        _, nb = tree.query(V[src, :2], k=min(m, len(ids)))
        nb = np.asarray(nb).reshape(len(src), -1)
        Es.append(np.column_stack([np.repeat(src, nb.shape[1]), ids[nb.reshape(-1)]]))
    fresh = np.nonzero(layer[len(old.V):] == q)[0] + len(old.V)
    if len(fresh):
        Es.append(np.column_stack([np.repeat(src, len(fresh)), np.tile(fresh, len(src))]))
    if not Es:
        return np.zeros((0, 2), dtype=np.int64)
    E = np.concatenate(Es)
    return E[free3(checker, V[E[:, 0]], V[E[:, 1]])]
