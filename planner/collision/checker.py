"""The one collision checker of every planner: exact segment-versus-prism tests.

Give it a world whose obstacles are already inflated by drone radius + clearance (thesis 5.1)::

    checker = CollisionChecker(world.inflated(radius_m + clearance_m))
    checker.segment_free((0, 0, 10), (1500, 1500, 10))          # bool
    checker.segments_free(A, B)                                 # (m,) bool for (m, 3) endpoints
    checker.point_free((5, 5, 10))
    checker.stats                                               # CollisionStats counters

Frame and units: ENU metres. Everything is exact; nothing is sampled along a segment.

Semantics (the choices, and why):

* A point or segment is in collision when it enters an inflated prism by more than ``tol_m`` (default
  1e-6 m), that is when it meets the closed prism shrunk by ``tol_m``. Touching a face, running along a
  face or through a corner is free: the layered graph and the visibility graph put their nodes exactly
  on inflated corners and faces, and the inflation already holds the clearance, so with a clearance of
  zero a path may touch the real building and with a positive clearance it stays that far away.
* A prism whose bottom is on the floor of the bounds extends to ``-inf`` (nothing passes under it along
  z = zmin), and one whose top reaches the ceiling extends to ``+inf`` (it cannot be overflown).
* Leaving the bounds is a collision too (the bounds are convex: a segment is inside iff its endpoints
  are).
* Closed contacts: where a prism touches a lateral side of the bounds, or another prism whose height
  range overlaps its own, the contact is closed, as the floor closes a prism standing on it: shrinking
  each prism by ``tol_m`` would otherwise leave a slit ``tol_m`` wide between the wall and the bound (or
  between two abutting walls), and at zero clearance a path would run along it. Such a prism's shape is
  the union with its contacts (the outside of the bounds, the touching prisms) shrunk by ``tol_m``, cut
  back to within ``tol_m`` of the prism; "touching" means closer than ``2 tol_m``. Within ``tol_m`` of
  a seam this closes slightly more than the prism (a face-grazing path across the seam of two prisms of
  different heights, above the lower one, is refused there), which errs on the safe side.

Method: compiled (numba, :mod:`planner.collision.kernels`, imported at the first segment or point query
rather than with this module, so that building a checker and proving "no path" on it need no numba;
the tables it reads are :mod:`planner.collision.grid`'s). A uniform grid of cells over the shapes'
envelopes is the broad phase (a segment visits the cells along its ground track, column by column);
the narrow phase is a slab test over x, y, z for boxes (it decides them) and z for the other prisms,
whose remaining 2D sub-segment is tested against the rings of the shrunk (contact-closed) shape with
floating-point orientation tests under an error bound. Where a sign is not certain (a segment through a
polygon's vertex or along its edge) the query goes to the GEOS path: a shapely ``STRtree`` broad phase
(long segments cut into pieces of about four obstacle widths) and GEOS's exact ``intersects``
(vectorised over pairs by shapely), as before; so the answers are GEOS's. python-fcl was considered: it
has no segment primitive (a zero-radius capsule is not supported and thin boxes are not exact), so it
is not used for these queries.

:meth:`CollisionChecker.extended` gives the checker of the same world plus new prisms (the dispatcher's
new no-fly zones) working out only the new prisms and those they touch.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from planner.collision.grid import Grid, PolygonRings
from planner.collision.shapes import contacts, pack_geometries, shrunk_shape, unpack_geometries
from planner.world import Bounds, World

__all__ = ["CollisionChecker", "CollisionStats", "DEFAULT_TOLERANCE_M"]

DEFAULT_TOLERANCE_M = 1e-6
#: what a pickled checker leaves out and rebuilds on load (:meth:`CollisionChecker.__setstate__`)
_REBUILT = frozenset({"prisms", "_tree", "_kernel_args"})
#: GEOS's prepared geometries are not thread-safe (libgeos/geos issue 825, open: their indexes are built
#: lazily at the first predicate, unguarded): the roadmap builds two planes at once, and two threads in
#: ``intersects`` on the same prepared shape crashed the process (thesis-2000, a segmentation fault in
#: ``_narrow``, about one build in three). The exact phase on the shared shapes is therefore one thread
#: at a time (and the tree's predicate queries over them); it runs only where the compiled test is not
#: certain, so the lock is rarely waited on.
_PREPARED_LOCK = threading.Lock()


@dataclass
class CollisionStats:
    """Counters since construction (or :meth:`CollisionChecker.reset_stats`).

    ``segment_queries``: segments asked about; ``point_queries``: points asked about;
    ``obstacles_tested``: (segment or point, obstacle) pairs that reached the narrow phase;
    ``collisions``: queries answered "not free".
    """

    segment_queries: int = 0
    point_queries: int = 0
    obstacles_tested: int = 0
    collisions: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class CollisionChecker:
    """Exact collision queries against the (already inflated) prisms of ``world_inflated``.

    Parameters
    ----------
    world_inflated:
        The world after :meth:`World.inflated`; its obstacles and no-fly zones are both avoided.
    tol_m:
        Penetration allowed before a contact counts as a collision (metres), see the module docstring.
    """

    def __init__(self, world_inflated: World, tol_m: float = DEFAULT_TOLERANCE_M):
        self.world = world_inflated
        self.bounds: Bounds = world_inflated.bounds
        self.tol_m = float(tol_m)
        self.stats = CollisionStats()
        bt = np.array(self.bounds.as_tuple(), dtype=float)
        self._box_lo, self._box_hi = bt[:3] - 1e-9, bt[3:] + 1e-9
        prisms = world_inflated.prisms
        self.prisms = prisms
        n = len(prisms)
        self._raw = _raw_shapes(prisms)
        self._zlo, self._zhi, self._bb = _limits(prisms, self.bounds, self.tol_m)
        self._contacts = contacts(self._raw, self._bb, self.bounds, self.tol_m)
        self._shapes = np.empty(n, dtype=object)
        self._is_box = np.zeros(n, dtype=bool)
        self._set_shapes(np.arange(n))
        self._finish()

    def extended(self, world_inflated: World) -> CollisionChecker:
        """The checker of ``world_inflated``, whose prisms are this checker's (the same objects, first)
        and new ones (the dispatcher's new no-fly zones): only the new prisms and the old ones they touch
        are worked out again; the result is the one ``CollisionChecker(world_inflated)`` would give."""
        n_old = len(self.prisms)
        prisms = world_inflated.prisms
        if (world_inflated.bounds != self.bounds or len(prisms) < n_old
                or any(a is not b for a, b in zip(prisms[:n_old], self.prisms, strict=False))):
            return CollisionChecker(world_inflated, self.tol_m)
        c = object.__new__(CollisionChecker)
        c.world, c.bounds, c.tol_m, c.stats = world_inflated, self.bounds, self.tol_m, CollisionStats()
        c._box_lo, c._box_hi = self._box_lo, self._box_hi
        c.prisms = prisms
        added = prisms[n_old:]
        new = np.arange(n_old, len(prisms))
        zlo, zhi, bb = _limits(added, self.bounds, self.tol_m)
        c._raw = np.concatenate([self._raw, _raw_shapes(added)])
        c._zlo, c._zhi = np.concatenate([self._zlo, zlo]), np.concatenate([self._zhi, zhi])
        c._bb = np.concatenate([self._bb, bb])
        c._contacts = [list(x) for x in self._contacts] + [[] for _ in added]
        before = [len(x) for x in c._contacts]
        contacts(c._raw, c._bb, self.bounds, self.tol_m, only=new, out=c._contacts)
        changed = [i for i in range(n_old) if len(c._contacts[i]) != before[i]]
        c._shapes = np.concatenate([self._shapes, np.empty(len(added), dtype=object)])
        c._is_box = np.concatenate([self._is_box, np.zeros(len(added), dtype=bool)])
        c._set_shapes(np.concatenate([np.array(changed, dtype=np.int64), new]))
        c._finish()
        return c

    def __getstate__(self) -> dict:
        """Pickled without what :meth:`__setstate__` rebuilds fast: the prisms (``world.prisms``), the
        STRtree and the kernels' argument tuple; the footprints and shapes go as one WKB blob each
        (:func:`planner.collision.shapes.pack_geometries`). The 50,000-building city's checker, its
        inflated world included, took 1.35 s to dump and 1.36 s to load with the polygons pickled one
        by one (the shapes twice: the STRtree pickles its own), 0.20 s and 0.59 s so (a load of 0.28 s
        with Python's cyclic collector paused; in a fresh Ray worker pausing it gained only ~0.05 s of
        0.8 s, so the executor does not)."""
        state = {k: v for k, v in self.__dict__.items() if k not in _REBUILT}
        state["_raw"], state["_shapes"] = pack_geometries(self._raw), pack_geometries(self._shapes)
        return state

    def __setstate__(self, state: dict) -> None:
        """The checker :meth:`__getstate__` packed: shapes prepared again (shapely does not pickle that)
        and the STRtree rebuilt over the same shapes in the same order (the same tree: tens of ms for
        50,000 shapes), so every query answers as in the process that built it."""
        self.__dict__.update(state)
        self._raw, self._shapes = unpack_geometries(*state["_raw"]), unpack_geometries(*state["_shapes"])
        self.prisms = self.world.prisms
        shapely.prepare(self._shapes)
        self._tree = shapely.STRtree(self._shapes) if len(self.prisms) else None
        self._kernel_args = self._pack_args()

    def _set_shapes(self, idx: np.ndarray) -> None:
        """The tolerance-shrunk (contact-closed) shapes of prisms ``idx`` and whether each stays a box."""
        for i in idx.tolist():
            p, con = self.prisms[i], self._contacts[i]
            # a prism with a closed contact leaves the box fast path: its shape is no longer a box
            self._is_box[i] = p.is_box and not con
            self._shapes[i] = shrunk_shape(p, self._raw[i], [self._raw[j] for j in con if j >= 0], -1 in con,
                                           self.bounds, self.tol_m)
        if len(idx):
            shapely.prepare(self._shapes[idx])

    def _finish(self) -> None:
        n, eps, bb = len(self.prisms), self.tol_m, self._bb
        # per-prism slab limits: boxes in x, y, z; polygons only in z (x, y are left to the polygon test)
        self._lo3 = np.column_stack([np.where(self._is_box, bb[:, 0] + eps, -np.inf),
                                     np.where(self._is_box, bb[:, 1] + eps, -np.inf), self._zlo])
        self._hi3 = np.column_stack([np.where(self._is_box, bb[:, 3] - eps, np.inf),
                                     np.where(self._is_box, bb[:, 4] - eps, np.inf), self._zhi])
        self.closed_contacts = sum(1 for c in self._contacts if c)
        self._tree = shapely.STRtree(self._shapes) if n else None
        # segments whose ground track spans more than this (m) are cut into pieces for the broad phase
        sizes = bb[:, 3:5] - bb[:, :2]
        self._long_m = float(max(4.0 * np.median(sizes.max(axis=1)), 20.0)) if n else np.inf
        self._compile()

    def _compile(self) -> None:
        """The compiled phases' tables (:mod:`planner.collision.kernels`): a grid over the envelopes of
        the shapes, and the polygons' rings."""
        env = shapely.bounds(self._shapes).reshape(-1, 4) if len(self._shapes) else np.zeros((0, 4))
        box = self._is_box[:, None]
        self._env_lo = np.where(box, self._lo3[:, :2], env[:, :2])
        self._env_hi = np.where(box, self._hi3[:, :2], env[:, 2:])
        self._rings = PolygonRings(self._shapes, self._is_box)
        self._grid = Grid(self._env_lo, self._env_hi)
        self._kernel_args = self._pack_args()

    def _pack_args(self) -> tuple:
        return (np.ascontiguousarray(self._lo3), np.ascontiguousarray(self._hi3), *self._rings.args(),
                *self._grid.args())

    # ---- public queries ---------------------------------------------------------------------------
    def point_free(self, p: Sequence[float]) -> bool:
        """True when ``p`` (3,) metres is inside the bounds and not inside any inflated prism."""
        return bool(self.points_free(np.asarray(p, dtype=float).reshape(1, 3))[0])

    def points_free(self, P: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`point_free`: (m, 3) -> (m,) bool."""
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        self.stats.point_queries += len(P)
        free = self._in_bounds(P)
        if self._tree is not None and len(P):
            from planner.collision.kernels import points_status  # see "Method" above

            lo3, hi3, *rest = self._kernel_args
            st = points_status(np.ascontiguousarray(P), free, self._zlo, self._zhi, lo3, hi3, *rest)
            free &= st != 1
            idx = np.nonzero(st == 2)[0]
            if len(idx):
                pts = shapely.points(P[idx, :2])
                with _PREPARED_LOCK:
                    qi, oj = self._tree.query(pts, predicate="intersects")
                z = P[idx[qi], 2]
                hit = (z >= self._zlo[oj]) & (z <= self._zhi[oj])
                self.stats.obstacles_tested += len(qi)
                free[idx[qi[hit]]] = False
        self.stats.collisions += int((~free).sum())
        return free

    def segment_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """True when the straight segment ``a -> b`` (metres) stays in the bounds and out of all prisms."""
        A = np.asarray(a, dtype=float).reshape(1, 3)
        B = np.asarray(b, dtype=float).reshape(1, 3)
        return bool(self.segments_free(A, B)[0])

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`segment_free`: endpoints (m, 3) and (m, 3) -> (m,) bool."""
        A = np.asarray(A, dtype=float).reshape(-1, 3)
        B = np.asarray(B, dtype=float).reshape(-1, 3)
        m = len(A)
        self.stats.segment_queries += m
        free = self._in_bounds(A) & self._in_bounds(B)
        if self._tree is None or m == 0:
            self.stats.collisions += int((~free).sum())
            return free
        from planner.collision.kernels import segments_status  # see "Method" above

        st, tested = segments_status(np.ascontiguousarray(A), np.ascontiguousarray(B), free, *self._kernel_args)
        self.stats.obstacles_tested += int(tested)
        free &= st != 1
        # what the compiled test could not decide for certain (see planner.collision.kernels): GEOS
        qi, oj = self._candidates(A, B, np.nonzero(st == 2)[0])
        if len(qi):
            hit = self._narrow(A[qi], B[qi], oj)
            free[qi[hit]] = False
        self.stats.collisions += int((~free).sum())
        return free

    def path_free(self, path: np.ndarray) -> bool:
        """True when every segment of an (n, 3) polyline is free (a single point: :meth:`point_free`)."""
        p = np.asarray(path, dtype=float).reshape(-1, 3)
        if len(p) == 1:
            return self.point_free(p[0])
        return bool(np.all(self.segments_free(p[:-1], p[1:])))

    def blocking(self, a: Sequence[float], b: Sequence[float]) -> list[int]:
        """Indices into ``world.prisms`` of every prism the segment ``a -> b`` enters (for messages)."""
        A = np.asarray(a, dtype=float).reshape(1, 3)
        B = np.asarray(b, dtype=float).reshape(1, 3)
        if self._tree is None:
            return []
        qi, oj = self._candidates(A, B, np.array([0]))
        if not len(qi):
            return []
        return sorted(int(j) for j in oj[self._narrow(A[qi], B[qi], oj)])

    def containing(self, p: Sequence[float]) -> list[int]:
        """Indices into ``world.prisms`` of every inflated prism that ``p`` (3,) metres is inside."""
        P = np.asarray(p, dtype=float).reshape(1, 3)
        if self._tree is None:
            return []
        with _PREPARED_LOCK:
            _, oj = self._tree.query(shapely.points(P[:, :2]), predicate="intersects")
        z = P[0, 2]
        return sorted(int(j) for j in oj[(z >= self._zlo[oj]) & (z <= self._zhi[oj])])

    def prisms_near(self, xmin: float, ymin: float, xmax: float, ymax: float) -> np.ndarray:
        """Indices into ``world.prisms`` of the prisms whose footprint envelope meets a rectangle (m)."""
        if self._tree is None:
            return np.zeros(0, dtype=np.intp)
        return np.sort(self._tree.query(shapely.box(xmin, ymin, xmax, ymax)))

    def reset_stats(self) -> None:
        self.stats = CollisionStats()

    # ---- phases -------------------------------------------------------------------------------
    def _in_bounds(self, P: np.ndarray) -> np.ndarray:
        return ((P >= self._box_lo) & (P <= self._box_hi)).all(axis=1)

    def _candidates(self, A: np.ndarray, B: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Broad phase: (query index, prism index) pairs whose envelopes and height ranges overlap."""
        if not len(idx):
            return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
        a, b = A[idx], B[idx]
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        span = np.maximum(hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1])
        long = span > self._long_m
        if long.any():
            # a long diagonal segment's envelope holds a large share of the world: query the envelopes of
            # its pieces instead (pieces no longer than _long_m), then merge the pairs per segment
            qi_s, oj_s = self._envelope_query(lo[~long], hi[~long])
            qi_s = np.nonzero(~long)[0][qi_s]
            li = np.nonzero(long)[0]
            k = np.ceil(span[li] / self._long_m).astype(np.int64)
            owner = np.repeat(li, k)
            first = np.repeat(np.cumsum(k) - k, k)
            j = np.arange(len(owner)) - first
            kk = np.repeat(k, k).astype(float)
            p0 = a[owner, :2] + (j / kk)[:, None] * (b[owner, :2] - a[owner, :2])
            p1 = a[owner, :2] + ((j + 1) / kk)[:, None] * (b[owner, :2] - a[owner, :2])
            qi_l, oj_l = self._envelope_query(np.minimum(p0, p1), np.maximum(p0, p1))
            pairs = np.unique(owner[qi_l].astype(np.int64) * (len(self.prisms) + 1) + oj_l)
            qi_l, oj_l = pairs // (len(self.prisms) + 1), pairs % (len(self.prisms) + 1)
            qi, oj = np.concatenate([qi_s, qi_l]), np.concatenate([oj_s, oj_l])
        else:
            qi, oj = self._envelope_query(lo, hi)
        keep = (hi[qi, 2] >= self._zlo[oj]) & (lo[qi, 2] <= self._zhi[oj])
        return idx[qi[keep]], oj[keep]

    def _envelope_query(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not len(lo):
            return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
        qi, oj = self._tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        return qi, oj

    def _narrow(self, a: np.ndarray, b: np.ndarray, oj: np.ndarray) -> np.ndarray:
        """Exact test of each (segment a[k] -> b[k], prism oj[k]) pair: True where they collide."""
        d = b - a
        # one slab test over x, y, z: boxes are decided by it, polygons get their height range clipped
        t0, t1 = _slab3(a, d, self._lo3[oj], self._hi3[oj])
        hit = t0 <= t1
        poly = hit & ~self._is_box[oj]
        if poly.any():
            k = np.nonzero(poly)[0]
            p0 = a[k, :2] + t0[k, None] * d[k, :2]
            p1 = a[k, :2] + t1[k, None] * d[k, :2]
            lines = shapely.linestrings(np.stack([p0, p1], axis=1))
            degenerate = np.all(np.abs(p1 - p0) < 1e-12, axis=1)
            if degenerate.any():
                lines[degenerate] = shapely.points(p0[degenerate])
            with _PREPARED_LOCK:
                hit[k] = shapely.intersects(self._shapes[oj[k]], lines)
        return hit


def _slab3(a: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval [t0, t1] within [0, 1] where a + t d lies in the closed boxes [lo, hi] ((k, 3)
    arrays, infinite limits allowed); empty when t0 > t1."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / d
        ta = (lo - a) * inv
        tb = (hi - a) * inv
        near = np.fmin(ta, tb)
        far = np.fmax(ta, tb)
    still = d == 0
    if still.any():
        inside = (a >= lo) & (a <= hi)
        near = np.where(still, np.where(inside, -np.inf, np.inf), near)
        far = np.where(still, np.where(inside, np.inf, -np.inf), far)
    t0 = np.maximum(near.max(axis=1), 0.0)
    t1 = np.minimum(far.min(axis=1), 1.0)
    return t0, t1


def _raw_shapes(prisms) -> np.ndarray:
    out = np.empty(len(prisms), dtype=object)
    for i, p in enumerate(prisms):
        out[i] = p.shape
    return out


def _limits(prisms, b: Bounds, eps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Heights shrunk by the tolerance (floor and ceiling prisms unbounded there) and bounding boxes."""
    n = len(prisms)
    zlo = np.array([p.zmin for p in prisms], dtype=float).reshape(n)
    zhi = np.array([p.zmax for p in prisms], dtype=float).reshape(n)
    zlo = np.where(zlo <= b.zmin + 1e-9, -np.inf, zlo + eps)
    zhi = np.where(zhi >= b.zmax - 1e-9, np.inf, zhi - eps)
    return zlo, zhi, np.array([p.bbox for p in prisms], dtype=float).reshape(n, 6)
