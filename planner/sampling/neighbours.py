"""Nearest and near-neighbour search over a growing point set (thesis 5.3.2: a k-d tree).

scipy's ``cKDTree`` is static, so rebuilding it on every insertion would cost O(n log n) per node. The
:class:`NearIndex` keeps a ``cKDTree`` over the first ``k`` points and a small buffer of the points added
since, searched linearly with numpy; when the buffer reaches ``max(min_buffer, fraction * k)`` the tree is
rebuilt over everything. Rebuilds therefore happen at geometrically growing sizes (amortised
O(log n) per insertion) and a query costs one k-d tree query plus a vectorised scan of the buffer.
Queries are exact (the union of both parts), so results do not depend on when rebuilds happen.

Units: whatever the points are in (metres here).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported where a tree is built: registering the sampling planners needs no scipy
    from scipy.spatial import cKDTree

__all__ = ["NearIndex"]


class NearIndex:
    """Points in R^d that can only be added, with exact nearest and radius queries.

    >>> idx = NearIndex(2)
    >>> for p in [(0, 0), (10, 0), (0, 3)]:
    ...     _ = idx.add(p)
    >>> idx.nearest((1, 2.5))
    (2, 1.118033988749895)
    >>> sorted(idx.within((0, 1), 2.5).tolist())
    [0, 2]
    """

    def __init__(self, dim: int = 3, capacity: int = 1024, min_buffer: int = 128, fraction: float = 0.125):
        self.dim = dim
        self._pts = np.empty((max(capacity, 1), dim), dtype=float)
        self.n = 0
        self._tree: cKDTree | None = None
        self._k = 0  # points covered by the k-d tree; the rest [k, n) is the buffer
        self.min_buffer = min_buffer
        self.fraction = fraction
        self.rebuilds = 0

    @property
    def points(self) -> np.ndarray:
        """(n, d) view of the points, in insertion order (index = insertion number)."""
        return self._pts[: self.n]

    def add(self, p) -> int:
        """Append a point; returns its index."""
        if self.n == len(self._pts):
            grown = np.empty((2 * len(self._pts), self.dim), dtype=float)
            grown[: self.n] = self._pts[: self.n]
            self._pts = grown
        self._pts[self.n] = p
        self.n += 1
        if self.n - self._k >= max(self.min_buffer, self.fraction * self._k):
            self._rebuild()
        return self.n - 1

    def _rebuild(self) -> None:
        from scipy.spatial import cKDTree

        self._tree = cKDTree(self._pts[: self.n].copy())
        self._k = self.n
        self.rebuilds += 1

    def nearest(self, p) -> tuple[int, float]:
        """Index and distance of the nearest point (ties: the lowest index). Needs at least one point."""
        p = np.asarray(p, dtype=float)
        best_i, best_d = -1, np.inf
        if self._tree is not None:
            d, i = self._tree.query(p)
            best_i, best_d = int(i), float(d)
        if self.n > self._k:
            buf = self._pts[self._k: self.n] - p
            d2 = np.einsum("ij,ij->i", buf, buf)
            j = int(np.argmin(d2))
            dj = float(np.sqrt(d2[j]))
            if dj < best_d:
                best_i, best_d = self._k + j, dj
        return best_i, best_d

    def within(self, p, r: float) -> np.ndarray:
        """Indices (sorted ascending) of the points at distance <= ``r`` from ``p``."""
        p = np.asarray(p, dtype=float)
        parts = []
        if self._tree is not None:
            parts.append(np.asarray(self._tree.query_ball_point(p, r), dtype=np.intp))
        if self.n > self._k:
            buf = self._pts[self._k: self.n] - p
            d2 = np.einsum("ij,ij->i", buf, buf)
            parts.append(np.nonzero(d2 <= r * r)[0] + self._k)
        if not parts:
            return np.zeros(0, dtype=np.intp)
        out = np.concatenate(parts)
        out.sort()
        return out
