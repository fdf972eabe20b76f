"""The tables the compiled phases of :class:`~planner.collision.CollisionChecker` read
(:mod:`planner.collision.kernels`): the uniform grid over the shapes' envelopes and the shapes' rings as
flat arrays. numpy and shapely only, so a checker is built (and a proof of "no path" made on it)
without importing numba; the kernels are imported at the checker's first segment or point query. ENU
metres.
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = ["Grid", "PolygonRings", "KIND_BOX", "KIND_RINGS"]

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
