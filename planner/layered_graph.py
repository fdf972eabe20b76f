"""The layered graph of thesis 6.1, built lazily: only the nodes A* touches ever exist.

Planes ``P_0 .. P_t+1`` at the distinct heights of start, goal, obstacle bottoms and tops and ``M * h_t``;
on each plane the grid through the x and y coordinates of every obstacle corner, start and goal. A node
is a grid crossing ``(i, j, k)`` (x line, y line, plane), numbered ``i + nx * (j + ny * k)``. Its
neighbours are the other corners of the four grid rectangles around it on its plane (8) and the corners
of the corresponding rectangles on the planes above and below (9 + 9). Whether an edge is collision-free
is asked of the :class:`~planner.collision.CollisionChecker` by the search, when it needs it.

Choices:

* Only obstacles whose footprint envelope meets the search region contribute lines and heights (chapter
  4's bounded region); the region's own sides are lines too, so the graph spans the region.
* ``M = 1.2``: the top plane flies 20 % above the highest height, clipped to the ceiling of the bounds.
* Heights are capped at ``max_planes`` (thesis 8.1: when heights are all distinct the graph degenerates
  into a dense grid). The kept planes are start, goal, the lowest and the top plane and evenly spaced
  quantiles of the other heights. This is conservative: every edge is still checked exactly, a dropped
  top is flown over at the next kept plane above it (the top plane exists), a dropped bottom is flown
  under at the next kept plane below it.
* Long jumps (beyond the thesis, ``jumps``, default (1, 4, 16)): each node also links to the nodes 4 and
  16 grid lines away in the 8 in-plane directions. Lines through every corner make cells under a metre
  wide in a city, so a path of kilometres over open roofs would need thousands of expansions one cell
  at a time; a jump edge is a straight segment checked exactly like any other, so nothing unsafe is
  added. Measured on Helsinki (LENGTH_ONLY, weight 1.2): 4291 expansions without, 226 with.
  ``jumps=(1,)`` is the thesis' graph.
* For polygon prisms only the vertices of the footprint's convex hull make lines: a shortest path bends
  only at convex corners, and around a building's outline it bends at hull corners unless it enters a
  courtyard; OSM outlines carry many near-collinear vertices that would only densify the grid.
* Grid coordinates closer than 1 mm are merged (keeping the outermost, so lines stay outside obstacles).
"""

from __future__ import annotations

import numpy as np
import shapely

from planner.collision import CollisionChecker
from planner.search_region import Region

__all__ = ["LayeredGraph", "DEFAULT_MAX_PLANES", "TOP_FACTOR", "choose_planes", "footprint_hull"]

DEFAULT_MAX_PLANES = 12
TOP_FACTOR = 1.2
_MERGE_M = 1e-3

_OFFSETS = np.array([(di, dj, dk) for dk in (-1, 0, 1) for dj in (-1, 0, 1) for di in (-1, 0, 1)
                     if (di, dj, dk) != (0, 0, 0)], dtype=np.int64)
DEFAULT_JUMPS = (1, 4, 16)


def _offsets(jumps: tuple[int, ...]) -> np.ndarray:
    """The 26 neighbours, plus the in-plane ones repeated at each longer jump (in grid lines)."""
    extra = [(di * s, dj * s, 0) for s in jumps if s > 1 for dj in (-1, 0, 1) for di in (-1, 0, 1)
             if (di, dj) != (0, 0)]
    return np.concatenate([_OFFSETS, np.array(extra, dtype=np.int64).reshape(-1, 3)])


class LayeredGraph:
    """Grid lines ``X``, ``Y`` and plane heights ``H`` (metres) of a region; nodes are computed on demand."""

    def __init__(self, checker: CollisionChecker, region: Region, start: np.ndarray, goal: np.ndarray,
                 max_planes: int = DEFAULT_MAX_PLANES, jumps: tuple[int, ...] = DEFAULT_JUMPS):
        self.region = region
        self._offs = _offsets(tuple(jumps))
        b = checker.bounds
        near = checker.prisms_near(region.xmin, region.ymin, region.xmax, region.ymax)
        prisms = [checker.prisms[i] for i in near]
        xs = [np.array([region.xmin, region.xmax, start[0], goal[0]])]
        ys = [np.array([region.ymin, region.ymax, start[1], goal[1]])]
        for p in prisms:
            corners = p.footprint if p.is_box else footprint_hull(p.footprint)
            xs.append(corners[:, 0])
            ys.append(corners[:, 1])
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        self.X = _lines(x[(x >= region.xmin) & (x <= region.xmax)], (start[0], goal[0]))
        self.Y = _lines(y[(y >= region.ymin) & (y <= region.ymax)], (start[1], goal[1]))
        heights = [start[2], goal[2]]
        for p in prisms:
            if b.zmin < p.zmin < b.zmax:
                heights.append(p.zmin)
            if b.zmin <= p.zmax < b.zmax:
                heights.append(p.zmax)
        top = min(TOP_FACTOR * max(heights), b.zmax)
        self.distinct_heights = len(np.unique(np.array(heights + [top])))
        self.H = choose_planes(np.array(heights + [top]), (start[2], goal[2], top), max_planes)
        self.nx, self.ny, self.nh = len(self.X), len(self.Y), len(self.H)
        self.obstacles_in_region = len(prisms)
        self.start_id = self.node_id(_index(self.X, start[0]), _index(self.Y, start[1]), _index(self.H, start[2]))
        self.goal_id = self.node_id(_index(self.X, goal[0]), _index(self.Y, goal[1]), _index(self.H, goal[2]))
        # exact start and goal positions (they are grid crossings, up to merging)
        self._exact = {self.start_id: np.asarray(start, float), self.goal_id: np.asarray(goal, float)}
        self._open_sides = region.open_sides()

    @property
    def size(self) -> int:
        """Number of nodes the full graph would have (never built)."""
        return self.nx * self.ny * self.nh

    def node_id(self, i: int, j: int, k: int) -> int:
        return int(i + self.nx * (j + self.ny * k))

    def decode(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ids = np.asarray(ids, dtype=np.int64)
        i = ids % self.nx
        j = (ids // self.nx) % self.ny
        k = ids // (self.nx * self.ny)
        return i, j, k

    def coords(self, ids: np.ndarray) -> np.ndarray:
        """(m,) node ids -> (m, 3) ENU metres."""
        i, j, k = self.decode(ids)
        P = np.column_stack([self.X[i], self.Y[j], self.H[k]])
        if self._exact:
            for r, n in enumerate(np.asarray(ids).reshape(-1).tolist()):
                e = self._exact.get(n)
                if e is not None:
                    P[r] = e
        return P

    def point(self, node: int) -> np.ndarray:
        return self.coords(np.array([node]))[0]

    def neighbours(self, node: int) -> np.ndarray:
        """Ids of the grid neighbours of ``node`` that exist: in-plane 8, 9 above, 9 below (thesis 6.1),
        and the 8 in-plane directions again at each longer jump (``jumps`` grid lines away)."""
        i, j, k = self.decode(np.array([node]))
        o = self._offs
        ii = i[0] + o[:, 0]
        jj = j[0] + o[:, 1]
        kk = k[0] + o[:, 2]
        ok = (ii >= 0) & (ii < self.nx) & (jj >= 0) & (jj < self.ny) & (kk >= 0) & (kk < self.nh)
        return ii[ok] + self.nx * (jj[ok] + self.ny * kk[ok])

    def on_open_side(self, node: int) -> bool:
        """True when the node lies on a side of the region through which a path could leave it."""
        if not self._open_sides:
            return False
        i, j, _ = self.decode(np.array([node]))
        s = self._open_sides
        return bool(("xmin" in s and i[0] == 0) or ("xmax" in s and i[0] == self.nx - 1)
                    or ("ymin" in s and j[0] == 0) or ("ymax" in s and j[0] == self.ny - 1))


def footprint_hull(xy: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of a footprint (a shortest path does not bend at the others)."""
    return np.asarray(shapely.convex_hull(shapely.multipoints(xy)).exterior.coords)[:-1] if len(xy) > 2 else xy


def _lines(v: np.ndarray, keep: tuple[float, ...]) -> np.ndarray:
    v = np.unique(np.concatenate([v, np.asarray(keep, dtype=float)]))
    if len(v) < 2:
        return v
    out = [v[0]]
    for x in v[1:]:
        if x - out[-1] < _MERGE_M:
            # keep the start/goal coordinate exactly when it is involved
            if any(abs(x - k) < 1e-12 for k in keep):
                out[-1] = x
            continue
        out.append(x)
    return np.array(out)


def choose_planes(h: np.ndarray, mandatory: tuple[float, ...], max_planes: int) -> np.ndarray:
    """Plane heights (metres, sorted) from the candidate heights ``h``: all of them (merged within
    ``_MERGE_M``) when at most ``max_planes``, else the lowest, the highest, the ``mandatory`` ones and
    evenly spaced ones of the rest (thesis 8.1's cap)."""
    h = _lines(h, mandatory)
    if len(h) <= max_planes:
        return h
    must = set(float(m) for m in mandatory) | {float(h[0]), float(h[-1])}
    rest = np.array([x for x in h if float(x) not in must])
    n_free = max(max_planes - len(must), 0)
    if n_free and len(rest):
        q = np.linspace(0, len(rest) - 1, n_free).round().astype(int)
        chosen = set(rest[np.unique(q)].tolist())
    else:
        chosen = set()
    return np.array(sorted(must | chosen))


def _index(lines: np.ndarray, v: float) -> int:
    return int(np.argmin(np.abs(lines - v)))
