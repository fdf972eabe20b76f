"""Compiled exact segment tests for building a roadmap (:mod:`planner.roadmap`), in the checker's terms.

The edge tests are the checker's own (:meth:`CollisionChecker.segments_free`, compiled over a grid);
here are the bitangent filter of candidate edges and a slab test of segments against arbitrary boxes
(envelopes of new prisms, :mod:`planner.roadmap.derivation`). ENU metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import shapely

from planner.collision import CollisionChecker, Grid, segment_status

__all__ = ["level_free", "free3", "bitangent", "bitangent_pairs", "delaunay_edges", "plane_edges"]


def level_free(checker: CollisionChecker, blocking: np.ndarray, P: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Which level edges (e, 2) between vertices ``P`` (at one height, inside the bounds) are free of the
    prisms that block that height: the checker's own answer (its compiled test, see
    :mod:`planner.collision.kernels`); ``blocking`` is implied by the height and kept for callers."""
    if not len(E):
        return np.ones(0, dtype=bool)
    return checker.segments_free(P[E[:, 0]], P[E[:, 1]])


def _rectangles_hit(A: np.ndarray, B: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Per segment A[k] -> B[k] ((m, 2) or (m, 3)), whether it meets one of the closed boxes [lo, hi]
    (rectangles for 2D segments, (n, 3) boxes for 3D ones)."""
    if not len(A) or not len(lo):
        return np.zeros(len(A), dtype=bool)
    if A.shape[1] == 2:
        A, B = np.column_stack([A, np.zeros(len(A))]), np.column_stack([B, np.zeros(len(B))])
        lo = np.column_stack([lo, np.full(len(lo), -np.inf)])
        hi = np.column_stack([hi, np.full(len(hi), np.inf)])
    cell = max(float(np.median(hi[:, :2] - lo[:, :2])) * 2.0, 1.0)
    origin = lo[:, :2].min(axis=0)
    start, members, shape = _grid(lo[:, :2], hi[:, :2], origin, cell)
    return _boxes_hit(np.ascontiguousarray(A), np.ascontiguousarray(B), np.ascontiguousarray(lo),
                      np.ascontiguousarray(hi), origin, cell, int(shape[0]), int(shape[1]), start, members)


def _grid(lo: np.ndarray, hi: np.ndarray, origin: np.ndarray, cell: float):
    """Cells (row-major, CSR ``start``/``members``) holding the boxes whose rectangles meet them."""
    i0 = np.floor((lo - origin) / cell).astype(np.int64)
    i1 = np.floor((hi - origin) / cell).astype(np.int64)
    shape = i1.max(axis=0) + 1
    counts = (i1[:, 0] - i0[:, 0] + 1) * (i1[:, 1] - i0[:, 1] + 1)
    owner = np.repeat(np.arange(len(lo)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    k = np.arange(len(owner)) - first
    w = np.repeat(i1[:, 0] - i0[:, 0] + 1, counts)
    cx = np.repeat(i0[:, 0], counts) + k % w
    cy = np.repeat(i0[:, 1], counts) + k // w
    cid = cx * shape[1] + cy
    order = np.argsort(cid, kind="stable")
    start = np.searchsorted(cid[order], np.arange(shape[0] * shape[1] + 1))
    return start.astype(np.int64), owner[order].astype(np.int64), shape


@numba.njit(cache=True)
def _boxes_hit(A, B, lo, hi, origin, cell, nx, ny, start, members):
    """True where the segment A[k] -> B[k] ((m, 3) metres) meets a closed box [lo, hi] ((n, 3), infinite
    limits allowed): the checker's slab test, over the boxes of the grid cells the segment's envelope
    meets."""
    out = np.zeros(A.shape[0], dtype=np.bool_)
    for k in range(A.shape[0]):
        c0x = max(int(math.floor((min(A[k, 0], B[k, 0]) - origin[0]) / cell)), 0)
        c1x = min(int(math.floor((max(A[k, 0], B[k, 0]) - origin[0]) / cell)), nx - 1)
        c0y = max(int(math.floor((min(A[k, 1], B[k, 1]) - origin[1]) / cell)), 0)
        c1y = min(int(math.floor((max(A[k, 1], B[k, 1]) - origin[1]) / cell)), ny - 1)
        hit = False
        for cx in range(c0x, c1x + 1):
            for cy in range(c0y, c1y + 1):
                c = cx * ny + cy
                for m in range(start[c], start[c + 1]):
                    j = members[m]
                    t0, t1 = 0.0, 1.0
                    for a in range(3):
                        d = B[k, a] - A[k, a]
                        if d == 0.0:
                            if A[k, a] < lo[j, a] or A[k, a] > hi[j, a]:
                                t0 = 2.0
                                break
                        else:
                            ta, tb = (lo[j, a] - A[k, a]) / d, (hi[j, a] - A[k, a]) / d
                            t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
                    if t0 <= t1:
                        hit = True
                        break
                if hit:
                    break
            if hit:
                break
        out[k] = hit
    return out


@numba.njit(cache=True)
def bitangent(xy, prev, nxt, pairs):
    """Per pair (i, j): whether the line i-j leaves both corners' polygons on one side (both ring
    neighbours of i on the same side of it, and of j): only such lines carry a shortest path round both."""
    out = np.zeros(pairs.shape[0], dtype=np.bool_)
    for k in range(pairs.shape[0]):
        ok = True
        for end in range(2):
            i = pairs[k, end]
            j = pairs[k, 1 - end]
            dx, dy = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
            ca = dx * (prev[i, 1] - xy[i, 1]) - dy * (prev[i, 0] - xy[i, 0])
            cb = dx * (nxt[i, 1] - xy[i, 1]) - dy * (nxt[i, 0] - xy[i, 0])
            if ca * cb < -1e-9 * (abs(ca) + abs(cb) + 1.0):
                ok = False
                break
        out[k] = ok
    return out


def free3(checker: CollisionChecker, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """:meth:`CollisionChecker.segments_free` for (m, 3) segments (kept for the callers of this module)."""
    return checker.segments_free(A, B)


def delaunay_edges(xy: np.ndarray) -> np.ndarray:
    """The edges (e, 2) of a Delaunay triangulation of distinct points ``xy`` (n, 2): GEOS's, mapped back
    to indices by exact coordinates (Qhull's when a coordinate does not come back exactly)."""
    if len(xy) < 3:
        return np.zeros((0, 2), dtype=np.int64)
    lines = shapely.delaunay_triangles(shapely.multipoints(xy), only_edges=True)
    c = shapely.get_coordinates(lines)
    if len(c) % 2 == 0:
        key = xy[:, 0] + 1j * xy[:, 1]
        order = np.argsort(key, kind="stable")
        ck = c[:, 0] + 1j * c[:, 1]
        pos = np.minimum(np.searchsorted(key[order], ck), len(xy) - 1)
        idx = order[pos]
        if np.array_equal(key[idx], ck):
            return idx.reshape(-1, 2).astype(np.int64)
    from scipy.spatial import Delaunay, QhullError  # here: importing scipy.spatial costs 0.1-0.3 s

    try:
        s = Delaunay(xy).simplices
    except QhullError:  # collinear or degenerate points: no triangulation
        return np.zeros((0, 2), dtype=np.int64)
    return np.concatenate([s[:, [0, 1]], s[:, [1, 2]], s[:, [0, 2]]]).astype(np.int64)


def bitangent_pairs(xy: np.ndarray, prev: np.ndarray, nxt: np.ndarray, radius: float) -> np.ndarray:
    """The pairs (i < j) of points ``xy`` (n, 2) no farther apart than ``radius`` (metres) that pass
    :func:`bitangent`: the k-d tree's ``query_pairs`` and the filter in one compiled pass over a grid."""
    if len(xy) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    origin = xy.min(axis=0)
    cell = max(float(radius), 1e-9)
    ij = np.floor((xy - origin) / cell).astype(np.int64)
    shape = ij.max(axis=0) + 1
    cid = ij[:, 0] * shape[1] + ij[:, 1]
    order = np.argsort(cid, kind="stable")
    start = np.searchsorted(cid[order], np.arange(shape[0] * shape[1] + 1)).astype(np.int64)
    return _bitangent_pairs(np.ascontiguousarray(xy), np.ascontiguousarray(prev), np.ascontiguousarray(nxt),
                            float(radius) ** 2, ij, int(shape[0]), int(shape[1]), start, order.astype(np.int64))


@numba.njit(cache=True, inline="always")
def _side_ok(xy, prev, nxt, i, j):
    dx, dy = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
    ca = dx * (prev[i, 1] - xy[i, 1]) - dy * (prev[i, 0] - xy[i, 0])
    cb = dx * (nxt[i, 1] - xy[i, 1]) - dy * (nxt[i, 0] - xy[i, 0])
    return not (ca * cb < -1e-9 * (abs(ca) + abs(cb) + 1.0))


@numba.njit(cache=True, inline="always")
def _bitangent(xy, prev, nxt, r2, i, j):
    """Whether corners i and j are within the radius (r2: its square) and tangent to both their polygons."""
    dx, dy = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
    return dx * dx + dy * dy <= r2 and _side_ok(xy, prev, nxt, i, j) and _side_ok(xy, prev, nxt, j, i)


@numba.njit(cache=True, inline="always")
def _push_pair(out, m, i, j):
    """Row m of the (k, 2) pair array ``out`` set to (i, j), ``out`` doubled first when full; the array."""
    if m == out.shape[0]:
        grown = np.empty((2 * m, 2), dtype=np.int64)
        grown[:m] = out
        out = grown
    out[m, 0] = i
    out[m, 1] = j
    return out


@numba.njit(cache=True, nogil=True)
def _bitangent_pairs(xy, prev, nxt, r2, ij, nx, ny, start, members):
    n = xy.shape[0]
    out = np.empty((max(16 * n, 16), 2), dtype=np.int64)
    m = 0
    for i in range(n):
        cx, cy = ij[i, 0], ij[i, 1]
        for ax in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
            for ay in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                c = ax * ny + ay
                for q in range(start[c], start[c + 1]):
                    j = members[q]
                    if j > i and _bitangent(xy, prev, nxt, r2, i, j):
                        out = _push_pair(out, m, i, j)
                        m += 1
    return out[:m]


def plane_edges(checker: CollisionChecker, xy: np.ndarray, h: float, prev: np.ndarray, nxt: np.ndarray,
                radius: float, extra: np.ndarray) -> np.ndarray:
    """The free level edges (e, 2), i < j, at height ``h`` among the vertices ``xy`` (n, 2, inside the
    bounds): the pairs within ``radius`` that pass :func:`bitangent` and the ``extra`` pairs (Delaunay, k
    nearest; any order, repeats allowed), each tested once with the checker's compiled test (and GEOS
    where that is not certain), in one compiled pass."""
    n = len(xy)
    b = checker.bounds
    if n < 2 or not (b.zmin - 1e-9 <= h <= b.zmax + 1e-9):
        return np.zeros((0, 2), dtype=np.int64)
    extra = np.asarray(extra, dtype=np.int64).reshape(-1, 2)
    src = np.concatenate([extra[:, 0], extra[:, 1]])
    dst = np.concatenate([extra[:, 1], extra[:, 0]])
    o = np.argsort(src, kind="stable")
    xptr = np.searchsorted(src[o], np.arange(n + 1)).astype(np.int64)
    xidx = dst[o].astype(np.int64)
    origin = xy.min(axis=0)
    cell = max(float(radius), 1e-9) if radius > 0 else max(float(np.max(xy.max(axis=0) - origin)), 1.0)
    ij = np.floor((xy - origin) / cell).astype(np.int64)
    shape = ij.max(axis=0) + 1
    cid = ij[:, 0] * shape[1] + ij[:, 1]
    order = np.argsort(cid, kind="stable")
    start = np.searchsorted(cid[order], np.arange(shape[0] * shape[1] + 1)).astype(np.int64)
    stamp = np.full(max(len(checker.prisms), 1), -1, dtype=np.int64)
    args = checker._kernel_args
    blocking = np.nonzero((checker._zlo <= h) & (h <= checker._zhi))[0]
    if len(blocking) < len(checker.prisms):
        # a grid of only the prisms that block this height (the others cannot meet a level edge here)
        g = Grid(checker._env_lo[blocking], checker._env_hi[blocking])
        args = args[:8] + (g.origin, g.cell, int(g.shape[0]), int(g.shape[1]), g.start, blocking[g.members])
    free, unsure = _plane_edges(np.ascontiguousarray(xy, dtype=float), float(h), np.ascontiguousarray(prev),
                                np.ascontiguousarray(nxt), float(radius) ** 2 if radius > 0 else -1.0, ij,
                                int(shape[0]), int(shape[1]), start, order.astype(np.int64), xptr, xidx, stamp,
                                args)
    checker.stats.segment_queries += len(free) + len(unsure)
    if len(unsure):
        P = np.column_stack([xy, np.full(n, h)])
        ok = checker.segments_free(P[unsure[:, 0]], P[unsure[:, 1]])
        checker.stats.segment_queries -= len(unsure)
        free = np.concatenate([free, unsure[ok]])
    return free


@numba.njit(cache=True, nogil=True)
def _plane_edges(xy, h, prev, nxt, r2, ij, nx, ny, start, members, xptr, xidx, stamp, k):
    n = xy.shape[0]
    seen = np.full(n, -1, dtype=np.int64)
    free = np.empty((max(8 * n, 16), 2), dtype=np.int64)
    unsure = np.empty((16, 2), dtype=np.int64)
    nf = 0
    nu = 0
    mark = 0
    for i in range(n):
        cx, cy = ij[i, 0], ij[i, 1]
        # candidates j > i: the extra pairs first, then the bitangent pairs within the radius
        nb = xidx[xptr[i]:xptr[i + 1]]
        cand = np.empty(len(nb) + 0, dtype=np.int64)
        m = 0
        for j in nb:
            if j > i and seen[j] != i:
                seen[j] = i
                cand[m] = j
                m += 1
        cand = cand[:m]
        rad = np.empty(0, dtype=np.int64)
        if r2 >= 0.0:
            cnt = 0
            for ax in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
                for ay in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    c = ax * ny + ay
                    cnt += start[c + 1] - start[c]
            rad = np.empty(cnt, dtype=np.int64)
            cnt = 0
            for ax in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
                for ay in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    c = ax * ny + ay
                    for q in range(start[c], start[c + 1]):
                        j = members[q]
                        if j <= i or seen[j] == i or not _bitangent(xy, prev, nxt, r2, i, j):
                            continue
                        seen[j] = i
                        rad[cnt] = j
                        cnt += 1
            rad = rad[:cnt]
        for part in range(2):
            js = cand if part == 0 else rad
            for j in js:
                mark += 1
                st, _ = segment_status(xy[i, 0], xy[i, 1], h, xy[j, 0], xy[j, 1], h, mark, stamp, k[0], k[1], k[2],
                                       k[3], k[4], k[5], k[6], k[7], k[8], k[9], k[10], k[11], k[12], k[13])
                if st == 1:
                    continue
                if st == 0:
                    free = _push_pair(free, nf, i, j)
                    nf += 1
                else:
                    unsure = _push_pair(unsure, nu, i, j)
                    nu += 1
    return free[:nf], unsure[:nu]
