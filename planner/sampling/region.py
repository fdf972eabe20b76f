"""The connectivity region C_Region of RRT*-AB and BiRRT*-AB (thesis 5.2.4, 5.2.5, eq. 5.3).

Before the first path, samples are drawn from a band around the straight segment start -> goal: the
points within D_scale = E / m metres of it (E the largest horizontal side of the bounds, m the
expansion factor). With m = 4 on a square map the band covers about half of it, the thesis' "at least
half of X_free". When the search stalls (``stall_samples`` samples in a row without getting closer to
the goal, or the two trees closer together), m halves, that is D_scale doubles, until the band holds
the whole bounds and sampling is uniform ("the Connectivity Region method gradually expands C_Region").

Once there is a path, sampling concentrates around it (path-biased bounded sampling): with probability
``path_bias`` a point drawn uniformly along the best path so far plus a uniform offset in a ball of
``path_band_m`` metres (default D_scale / 4 of the band the first path was found in), otherwise a point
of the band as before. The thesis samples only around the path; with long first edges (eta =
l(p_init, p_dest)) a first path can lie in a corridor far from the best one, and sampling only around
it then never finds the better corridor (we measured 20 % longer paths in some seeds); keeping part of
the band, with node rejection discarding the samples that cannot help, removes that. ``path_bias = 1``
is the thesis' behaviour. We follow the best path rather than the very first one.
"""

from __future__ import annotations

import numpy as np

from planner.sampling.space import SamplingSpace

__all__ = ["ConnectivityRegion"]

_TRIES = 64


class ConnectivityRegion:
    """Where the AB planners sample; also tracks stalls and expansions."""

    def __init__(self, space: SamplingSpace, m: float):
        self.space = space
        self.m0 = float(m)
        self.d_scale = space.extent_m / float(m)
        diag = float(np.linalg.norm(space.hi - space.lo))
        self._full_at = diag
        self.expansions = 0
        self._best_gap = np.inf
        self._stall = 0
        self._path: np.ndarray | None = None
        self._cum: np.ndarray | None = None
        self.path_band_m = space.settings.path_band_m

    @property
    def full(self) -> bool:
        """True once the band covers the whole bounds (uniform sampling)."""
        return self.d_scale >= self._full_at

    @property
    def m(self) -> float:
        """The current expansion factor (E / D_scale)."""
        return self.space.extent_m / self.d_scale

    def sample(self) -> np.ndarray:
        """The next sample: around the best path if there is one, else in the band."""
        s = self.space
        if self._path is not None and s.unit()[0] < s.settings.path_bias:
            for _ in range(_TRIES):
                p = s.sample_ball(self._point_on_path(), self.path_band_m)
                if p is not None:
                    return p
            return s.sample_uniform()
        if self.full:
            return s.sample_uniform()
        a, b = s.start, s.goal
        lo = np.minimum(a, b) - self.d_scale
        hi = np.maximum(a, b) + self.d_scale
        for _ in range(_TRIES):
            p = s.sample_box(lo, hi)
            if _dist_to_segment(p, a, b) <= self.d_scale:
                return p
        return s.sample_uniform()

    def progress(self, gap: float) -> None:
        """Report one sample's distance still to bridge (m); widen the band after a stall."""
        if self._path is not None or self.full:
            return
        if gap < self._best_gap - 1e-6:
            self._best_gap = gap
            self._stall = 0
            return
        self._stall += 1
        if self._stall >= self.space.settings.stall_samples:
            self.d_scale = min(2.0 * self.d_scale, self._full_at)
            self.expansions += 1
            self._stall = 0

    def follow(self, path: np.ndarray) -> None:
        """Concentrate sampling around ``path`` (n, 3) from now on."""
        if self.path_band_m is None:
            self.path_band_m = self.d_scale / 4.0
        self._path = np.asarray(path, dtype=float)
        seg = np.linalg.norm(np.diff(self._path, axis=0), axis=1)
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])

    def _point_on_path(self) -> np.ndarray:
        cum = self._cum
        t = self.space.unit()[0] * cum[-1]
        k = int(np.clip(np.searchsorted(cum, t, side="right") - 1, 0, len(cum) - 2))
        seg = cum[k + 1] - cum[k]
        f = 0.0 if seg <= 0 else (t - cum[k]) / seg
        return self._path[k] + f * (self._path[k + 1] - self._path[k])


def _dist_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 == 0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return float(np.linalg.norm(p - (a + t * ab)))
