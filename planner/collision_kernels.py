"""Compiled (numba) broad and narrow phases of :class:`~planner.collision.CollisionChecker`.

A uniform grid of cells over the prisms' footprint envelopes replaces the STRtree for segment and point
queries (a segment visits the cells along its ground track, column by column, so a long diagonal meets
the cells it crosses, not its whole envelope); the narrow phase is the checker's own slab test (the same
floating-point operations as its numpy version) and, for polygon prisms, an exact test of the clipped 2D
sub-segment against the rings of the checker's (tolerance-shrunk, contact-closed) shape.

Exactness: the polygon test uses floating-point orientation tests with an error bound (Shewchuk's
filter, widened): where a sign is certain the answer is the exact one; where any orientation it needs
is within the bound of zero (a segment through a vertex, along an edge, an end on the boundary) the
kernel gives up on that query (status 2) and the checker answers it with GEOS as before. So the
answers are those of GEOS's exact predicates. A collection left by a boolean operation (a polygon and
a sliver of line) is its polygons' rings plus its lines as open chains (touching them is a hit, as in
GEOS). ENU metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import shapely

__all__ = ["Grid", "PolygonRings", "segments_status", "segment_status", "points_status"]

#: relative error bound of an orientation determinant (Shewchuk's ccwerrboundA is 3.3e-16; widened)
_ORIENT_ERR = 1e-14

KIND_BOX, KIND_RINGS = 0, 1


class Grid:
    """Cells (row-major CSR ``start``/``members``) of side ``cell`` metres from ``origin`` holding the
    prisms whose envelope ``[lo, hi]`` ((n, 2) metres) meets them."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, cell: float | None = None):
        lo = np.asarray(lo, dtype=float).reshape(-1, 2)
        hi = np.asarray(hi, dtype=float).reshape(-1, 2)
        rows = np.nonzero(np.isfinite(lo).all(axis=1) & np.isfinite(hi).all(axis=1))[0]   # empty shapes: nowhere
        lo, hi = lo[rows], hi[rows]
        if cell is None:
            cell = max(float(np.median(hi - lo)) * 2.0, 1.0) if len(lo) else 1.0
        self.cell = float(cell)
        self.origin = lo.min(axis=0) if len(lo) else np.zeros(2)
        if not len(lo):
            self.shape = np.array([1, 1])
            self.start = np.zeros(2, dtype=np.int64)
            self.members = np.zeros(0, dtype=np.int64)
            return
        i0 = np.floor((lo - self.origin) / self.cell).astype(np.int64)
        i1 = np.floor((hi - self.origin) / self.cell).astype(np.int64)
        self.shape = i1.max(axis=0) + 1
        counts = (i1[:, 0] - i0[:, 0] + 1) * (i1[:, 1] - i0[:, 1] + 1)
        owner = np.repeat(rows, counts)
        first = np.repeat(np.cumsum(counts) - counts, counts)
        k = np.arange(len(owner)) - first
        w = np.repeat(i1[:, 0] - i0[:, 0] + 1, counts)
        cx = np.repeat(i0[:, 0], counts) + k % w
        cy = np.repeat(i0[:, 1], counts) + k // w
        cid = cx * self.shape[1] + cy
        order = np.argsort(cid, kind="stable")
        self.start = np.searchsorted(cid[order], np.arange(self.shape[0] * self.shape[1] + 1)).astype(np.int64)
        self.members = owner[order].astype(np.int64)

    def args(self) -> tuple:
        return (self.origin, self.cell, int(self.shape[0]), int(self.shape[1]), self.start, self.members)


class PolygonRings:
    """The boundaries of each prism's shape as flat coordinate arrays: prism ``j``'s rings are
    ``rings[ring_ptr[j]:ring_ptr[j + 1]]``, ring ``r``'s coordinates ``xy[pt_ptr[r]:pt_ptr[r + 1]]``
    (closed for a polygon's ring, ``area[r]`` true; an open chain for a line or point part of a
    collection, which counts for touching but not for inside). ``kind[j]``: 0 box (slab test only), 1
    rings."""

    def __init__(self, shapes: np.ndarray, is_box: np.ndarray):
        n = len(shapes)
        self.kind = np.where(is_box, KIND_BOX, KIND_RINGS).astype(np.int64)
        idx = np.nonzero(~np.asarray(is_box, dtype=bool))[0]
        # flatten collections and multi-parts (twice: a collection may hold multi-geometries)
        parts, owner = shapely.get_parts(shapes[idx], return_index=True)
        owner = idx[owner]
        parts, o2 = shapely.get_parts(parts, return_index=True)
        owner = owner[o2]
        tid = shapely.get_type_id(parts)
        poly = tid == 3
        rings, rown = shapely.get_rings(parts[poly], return_index=True)
        chains = parts[~poly]
        geoms = np.concatenate([rings, chains])
        gowner = np.concatenate([owner[poly][rown], owner[~poly]]).astype(np.int64)
        area = np.concatenate([np.ones(len(rings), dtype=bool), np.zeros(len(chains), dtype=bool)])
        xy, cowner = shapely.get_coordinates(geoms, return_index=True)
        counts = np.bincount(cowner, minlength=len(geoms))
        single = np.nonzero(counts == 1)[0]                  # a point: a chain of one zero-length edge
        if len(single):
            at = np.searchsorted(cowner, single)
            xy = np.insert(xy, at, xy[at], axis=0)
            cowner = np.insert(cowner, at, single)
        order = np.argsort(gowner, kind="stable")            # group by prism, keep each ring's points
        pos = np.empty(len(geoms), dtype=np.int64)
        pos[order] = np.arange(len(geoms))
        pt_order = np.argsort(pos[cowner], kind="stable")
        self.xy = np.ascontiguousarray(xy[pt_order], dtype=float).reshape(-1, 2)
        self.pt_ptr = np.searchsorted(pos[cowner][pt_order], np.arange(len(geoms) + 1)).astype(np.int64)
        self.ring_ptr = np.searchsorted(gowner[order], np.arange(n + 1)).astype(np.int64)
        self.area = area[order]
        #: (n, 4) envelopes (xmin, ymin, xmax, ymax) of the shapes (boxes: never read)
        self.env = np.ascontiguousarray(np.nan_to_num(shapely.bounds(shapes).reshape(-1, 4), nan=0.0))

    def args(self) -> tuple:
        return (self.kind, self.ring_ptr, self.pt_ptr, self.xy, self.area, self.env)


@numba.njit(cache=True, inline="always")
def _orient(ax, ay, bx, by, cx, cy):
    """Sign of the turn a -> b -> c: 1 left, -1 right, 0 when the sign is not certain."""
    detl = (bx - ax) * (cy - ay)
    detr = (by - ay) * (cx - ax)
    det = detl - detr
    err = _ORIENT_ERR * (abs(detl) + abs(detr))
    if det > err:
        return 1
    if -det > err:
        return -1
    return 0


@numba.njit(cache=True)
def _seg_rings(p0x, p0y, p1x, p1y, j, ring_ptr, pt_ptr, xy, area):
    """Whether the closed 2D segment p0-p1 meets the closed polygon ``j``: 0 no, 1 yes, 2 unsure."""
    point = abs(p1x - p0x) < 1e-12 and abs(p1y - p0y) < 1e-12
    sx0, sx1 = min(p0x, p1x), max(p0x, p1x)
    sy0, sy1 = min(p0y, p1y), max(p0y, p1y)
    cross = 0
    for r in range(ring_ptr[j], ring_ptr[j + 1]):
        for i in range(pt_ptr[r], pt_ptr[r + 1] - 1):
            cx, cy = xy[i, 0], xy[i, 1]
            dx, dy = xy[i + 1, 0], xy[i + 1, 1]
            ex0, ex1 = min(cx, dx), max(cx, dx)
            ey0, ey1 = min(cy, dy), max(cy, dy)
            if not (ex1 < sx0 or ex0 > sx1 or ey1 < sy0 or ey0 > sy1):
                # the edge's and the segment's envelopes meet: decide whether they touch
                o3 = _orient(cx, cy, dx, dy, p0x, p0y)
                if o3 == 0:
                    return 2
                if not point:
                    o1 = _orient(p0x, p0y, p1x, p1y, cx, cy)
                    o2 = _orient(p0x, p0y, p1x, p1y, dx, dy)
                    o4 = _orient(cx, cy, dx, dy, p1x, p1y)
                    if o1 == 0 or o2 == 0 or o4 == 0:
                        return 2
                    if o1 != o2 and o3 != o4:
                        return 1
            # crossing parity of the ray from p0 towards +x (over the polygons' rings)
            if area[r] and (cy > p0y) != (dy > p0y):
                if ex0 > p0x:
                    cross ^= 1
                elif ex1 >= p0x:
                    o = _orient(cx, cy, dx, dy, p0x, p0y)
                    if o == 0:
                        return 2
                    if (dy > cy and o > 0) or (dy < cy and o < 0):
                        cross ^= 1
    return cross


@numba.njit(cache=True)
def _slab(ax, ay, az, bx, by, bz, lo, hi, j):
    """The checker's slab test of a + t (b - a) against the closed box [lo[j], hi[j]]: (t0, t1), empty
    when t0 > t1. Height first, and out as soon as the interval is empty (more axes only shrink it)."""
    near, far = -np.inf, np.inf
    for a in (2, 0, 1):
        if a == 0:
            s, e = ax, bx
        elif a == 1:
            s, e = ay, by
        else:
            s, e = az, bz
        d = e - s
        if d == 0.0:
            if s >= lo[j, a] and s <= hi[j, a]:
                n_, f_ = -np.inf, np.inf
            else:
                return np.inf, -np.inf
        else:
            inv = 1.0 / d
            ta = (lo[j, a] - s) * inv
            tb = (hi[j, a] - s) * inv
            n_, f_ = min(ta, tb), max(ta, tb)
            if ta != ta:  # NaN (inf - inf): numpy's fmin/fmax take the other operand
                n_, f_ = tb, tb
            elif tb != tb:
                n_, f_ = ta, ta
        near = max(near, n_)
        far = min(far, f_)
        if near > far or near > 1.0 or far < 0.0:
            return np.inf, -np.inf
    return max(near, 0.0), min(far, 1.0)


@numba.njit(cache=True)
def segment_status(ax, ay, az, bx, by, bz, mark, stamp, lo, hi, kind, ring_ptr, pt_ptr, xy, area, env, origin, cell, nx,
                   ny, start, members):
    """One segment a -> b (metres, inside the bounds): (0 free, 1 hits a prism, 2 unsure; pairs tested).
    ``stamp`` (one int per prism) must hold no value ``mark``: each prism is tested once."""
    pad = 1e-9 * cell + 1e-9
    tested = 0
    x0, x1 = min(ax, bx) - pad, max(ax, bx) + pad
    c0x = max(int(math.floor((x0 - origin[0]) / cell)), 0)
    c1x = min(int(math.floor((x1 - origin[0]) / cell)), nx - 1)
    ddx, ddy = bx - ax, by - ay
    status = 0
    for cx in range(c0x, c1x + 1):
        X0 = max(x0, origin[0] + cx * cell)
        X1 = min(x1, origin[0] + (cx + 1) * cell)
        if ddx != 0.0:
            ya = ay + (X0 - ax) * (ddy / ddx)
            yb = ay + (X1 - ax) * (ddy / ddx)
            y0, y1 = min(ya, yb), max(ya, yb)
            y0, y1 = max(y0, min(ay, by)), min(y1, max(ay, by))
        else:
            y0, y1 = min(ay, by), max(ay, by)
        y0 -= pad + 1e-9 * abs(y0)
        y1 += pad + 1e-9 * abs(y1)
        c0y = max(int(math.floor((y0 - origin[1]) / cell)), 0)
        c1y = min(int(math.floor((y1 - origin[1]) / cell)), ny - 1)
        for cy in range(c0y, c1y + 1):
            c = cx * ny + cy
            for q in range(start[c], start[c + 1]):
                j = members[q]
                if stamp[j] == mark:
                    continue
                stamp[j] = mark
                tested += 1
                t0, t1 = _slab(ax, ay, az, bx, by, bz, lo, hi, j)
                if t0 > t1:
                    continue
                if kind[j] == KIND_BOX:
                    return 1, tested
                p0x, p0y, p1x, p1y = ax + t0 * ddx, ay + t0 * ddy, ax + t1 * ddx, ay + t1 * ddy
                # the polygon lies inside its envelope: a sub-segment whose envelope misses it, misses it
                if (max(p0x, p1x) < env[j, 0] or min(p0x, p1x) > env[j, 2] or max(p0y, p1y) < env[j, 1]
                        or min(p0y, p1y) > env[j, 3]):
                    continue
                s = _seg_rings(p0x, p0y, p1x, p1y, j, ring_ptr, pt_ptr, xy, area)
                if s == 1:
                    return 1, tested
                if s == 2:
                    status = 2
    return status, tested


@numba.njit(cache=True, nogil=True)
def segments_status(A, B, todo, lo, hi, kind, ring_ptr, pt_ptr, xy, area, env, origin, cell, nx, ny, start, members):
    """Per segment A[k] -> B[k] ((m, 3) metres) with ``todo[k]``: 0 free, 1 hits a prism, 2 unsure (a
    polygon test that was not certain; the caller asks GEOS); and the number of (segment, prism) pairs
    tested."""
    m = A.shape[0]
    out = np.zeros(m, dtype=np.int8)
    tested = 0
    stamp = np.full(len(kind), -1, dtype=np.int64)
    for k in range(m):
        if not todo[k]:
            continue
        st, t = segment_status(A[k, 0], A[k, 1], A[k, 2], B[k, 0], B[k, 1], B[k, 2], k, stamp, lo, hi, kind,
                               ring_ptr, pt_ptr, xy, area, env, origin, cell, nx, ny, start, members)
        out[k] = st
        tested += t
    return out, tested


@numba.njit(cache=True, nogil=True)
def points_status(P, todo, zlo, zhi, lo, hi, kind, ring_ptr, pt_ptr, xy, area, env, origin, cell, nx, ny, start,
                  members):
    """Per point P[k] ((m, 3) metres) with ``todo[k]``: 0 free, 1 inside a prism, 2 unsure (ask GEOS)."""
    m = P.shape[0]
    out = np.zeros(m, dtype=np.int8)
    for k in range(m):
        if not todo[k]:
            continue
        px, py, pz = P[k, 0], P[k, 1], P[k, 2]
        cx = int(math.floor((px - origin[0]) / cell))
        cy = int(math.floor((py - origin[1]) / cell))
        status = 0
        # a point on a cell's side may belong to the neighbouring cell's prisms too
        for ix in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
            for iy in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                c = ix * ny + iy
                for q in range(start[c], start[c + 1]):
                    j = members[q]
                    if pz < zlo[j] or pz > zhi[j]:
                        continue
                    if kind[j] == KIND_BOX:
                        if lo[j, 0] <= px <= hi[j, 0] and lo[j, 1] <= py <= hi[j, 1]:
                            status = 1
                    elif kind[j] == KIND_RINGS:
                        s = _seg_rings(px, py, px, py, j, ring_ptr, pt_ptr, xy, area)
                        if s == 1:
                            status = 1
                        elif s == 2:
                            status = 2
                    else:
                        status = 2
                    if status == 1:
                        break
                if status == 1:
                    break
            if status == 1:
                break
        out[k] = status
    return out
