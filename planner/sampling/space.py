"""The space a sampling planner works in: bounds, seeded sampling, steering, collision queries.

One :class:`SamplingSpace` per run, built from a :class:`~planner.problem.PlanningProblem` and
:class:`~planner.sampling.settings.SamplingSettings`. Frame: ENU metres. Collision queries go to the
problem's shared :class:`~planner.collision.CollisionChecker` (obstacles inflated by drone radius +
clearance), so every planner answers the same question the same exact way.

Random numbers come from one ``numpy.random.Generator`` seeded by ``settings.seed`` and are drawn in
fixed-size batches, so a run is a pure function of (problem, settings).
"""

from __future__ import annotations

import numpy as np

from planner.errors import PlanningError
from planner.problem import PlanningProblem
from planner.sampling.settings import SamplingSettings, free_measure, gamma_lower_bound, near_radius

__all__ = ["SamplingSpace"]

_BATCH = 512


class SamplingSpace:
    """Sampling, steering and collision queries for one planning run."""

    def __init__(self, problem: PlanningProblem, settings: SamplingSettings):
        self.problem = problem
        self.settings = settings
        self.checker = problem.checker
        self.energy = problem.cost
        self.start = np.asarray(problem.start, dtype=float)
        self.goal = np.asarray(problem.goal, dtype=float)
        self.dims = settings.dims
        b = self.checker.bounds
        self.lo = np.array([b.xmin, b.ymin, b.zmin], dtype=float)
        self.hi = np.array([b.xmax, b.ymax, b.zmax], dtype=float)
        if self.dims == 2:
            if abs(self.start[2] - self.goal[2]) > 1e-9:
                raise PlanningError("2D sampling needs the start and goal at the same altitude, got "
                                    f"z = {self.start[2]:g} and {self.goal[2]:g} m")
            self.lo[2] = self.hi[2] = self.start[2]
        self.extent_m = float(max(self.hi[0] - self.lo[0], self.hi[1] - self.lo[1]))
        self.direct_m = float(np.linalg.norm(self.goal - self.start))
        self.eta = float(settings.eta_m) if settings.eta_m else max(self.direct_m, 1e-3)
        if settings.gamma is not None:
            self.gamma = float(settings.gamma)
        else:
            z = self.start[2] if self.dims == 2 else None
            mu = free_measure(problem.inflated_world, self.dims, z)
            self.gamma = settings.gamma_factor * gamma_lower_bound(mu, self.dims)
        self.rng = np.random.default_rng(settings.seed)
        self._uniform = np.empty((0, 3))
        self._next = 0

    # ---- sampling -------------------------------------------------------------------------------
    def unit(self) -> np.ndarray:
        """Three uniform numbers in [0, 1), from the seeded stream."""
        if self._next == len(self._uniform):
            self._uniform = self.rng.random((_BATCH, 3))
            self._next = 0
        u = self._uniform[self._next]
        self._next += 1
        return u

    def sample_uniform(self) -> np.ndarray:
        """A point uniform in the bounds (2D: at the start's altitude), metres."""
        return self.lo + self.unit() * (self.hi - self.lo)

    def sample_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """A point uniform in the box [lo, hi] clipped to the bounds."""
        a = np.maximum(lo, self.lo)
        b = np.minimum(hi, self.hi)
        if self.dims == 2:
            a[2] = b[2] = self.start[2]
        return a + self.unit() * (b - a)

    def sample_ball(self, centre: np.ndarray, radius: float) -> np.ndarray | None:
        """A point uniform in the ball (2D: disc) of ``radius`` around ``centre``; None if out of bounds."""
        u = self.unit()
        if self.dims == 2:
            ang = 2 * np.pi * u[0]
            rr = radius * np.sqrt(u[1])
            p = centre + np.array([rr * np.cos(ang), rr * np.sin(ang), 0.0])
        else:
            z = 2 * u[0] - 1
            ang = 2 * np.pi * u[1]
            s = np.sqrt(max(0.0, 1 - z * z))
            rr = radius * np.cbrt(u[2])
            p = centre + rr * np.array([s * np.cos(ang), s * np.sin(ang), z])
        if np.any(p < self.lo - 1e-9) or np.any(p > self.hi + 1e-9):
            return None
        return p

    # ---- geometry -------------------------------------------------------------------------------
    def steer(self, frm: np.ndarray, to: np.ndarray) -> np.ndarray:
        """Move from ``frm`` towards ``to`` by at most eta metres (Figure 11)."""
        d = to - frm
        n = float(np.linalg.norm(d))
        if n <= self.eta:
            return to.copy()
        return frm + d * (self.eta / n)

    def radius(self, n_vertices: int) -> float:
        """Near-neighbour radius of eq. 5.2 for a tree of ``n_vertices``, metres."""
        return near_radius(self.gamma, n_vertices, self.dims, self.eta)

    def to_goal(self, p: np.ndarray) -> float:
        """Lower bound of the cost of flying ``p`` -> goal (admissible: no turns, straight line)."""
        return float(self.energy.move_cost(self.goal - p))

    def from_start(self, p: np.ndarray) -> float:
        """Lower bound of the cost of flying start -> ``p``."""
        return float(self.energy.move_cost(p - self.start))

    # ---- collision ------------------------------------------------------------------------------
    def free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Exact: the segment a -> b is in the bounds and out of every inflated prism."""
        return self.checker.segment_free(a, b)

    def free_many(self, A: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`free` for segments A[k] -> b: (k,) bool."""
        A = np.asarray(A, dtype=float).reshape(-1, 3)
        if not len(A):
            return np.zeros(0, dtype=bool)
        return self.checker.segments_free(A, np.broadcast_to(b, A.shape))
