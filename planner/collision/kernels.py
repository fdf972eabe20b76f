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
GEOS). ENU metres. The tables the kernels read (:class:`Grid`, :class:`PolygonRings`) are built in
:mod:`planner.collision.grid`, which needs no numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.collision.grid import KIND_BOX, KIND_RINGS

__all__ = ["segments_status", "segment_status", "points_status"]

#: relative error bound of an orientation determinant (Shewchuk's ccwerrboundA is 3.3e-16; widened)
_ORIENT_ERR = 1e-14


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
