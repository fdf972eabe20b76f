"""Parameters of the sampling planners (thesis 5.2, Table 6) and the near-neighbour radius (eq. 5.2, 5.3).

Units: metres (ENU), seconds. ``dims`` is the dimension the planners sample in: 3 (the default) samples
the whole bounds box; 2 keeps every sample at the start's altitude, which is how the 2D experiments of
thesis 5.4.1 are reproduced in our 3D world model (obstacles there span floor to ceiling).

Choices where the thesis is vague (and why):

* ``eta_m=None`` means eta = l(p_init, p_dest), the setting of thesis 5.4.2 ("for all algorithms").
* ``gamma_factor`` is the factor v of 5.4.2 on the lower bound of eq. 5.3; ``gamma`` overrides it with
  an absolute value (5.4.1 uses gamma = 200). mu(X_free) is the bounds' area (2D) or volume (3D) minus
  the obstacles' (overlaps counted once in 2D, summed in 3D: the bound only needs an estimate), never
  less than 10 % of the bounds.
* ``extra_after_first`` is the "x + N samples after the first path" of Table 6; ``extra_counts`` says
  whether N counts samples (Table 6, 3D) or inserted nodes (5.4.1, 2D). RRT stops at its first path.
* ``region_m`` is the expansion factor m of eq. 5.3 (D_scale = E / m, E the largest horizontal side of
  the bounds); ``None`` means the algorithm's own default (4 for RRT*-AB, 2 for BiRRT*-AB, thesis 5.4.2).
* ``stall_samples``: the connectivity region doubles (m halves) when this many samples in a row have
  not brought the tree closer to the goal (one tree) or the two trees closer together: our reading of
  "the tree is occluded and cannot expand any further in C_Region".
* ``path_band_m``: after the first path, RRT*-AB and BiRRT*-AB sample uniformly in balls of this radius
  centred on points drawn uniformly along the best path; ``None`` means D_scale / 4. ``path_bias`` is
  the share of samples drawn that way (the rest stay in C_Region), see :mod:`planner.sampling.region`.
* ``prune`` / ``refine_rounds``: whether the result is pruned with :func:`planner.prune.prune` and how
  many refinement rounds it gets (0: the plain shortcuts of 5.3.4).
* The budgets (``max_samples``, ``time_limit_s``, ``max_nodes``) end a run cleanly: with the best path
  found so far, or with :class:`~planner.errors.NoPathError` naming the budget when there is none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from planner.world import World

__all__ = ["SamplingSettings", "gamma_lower_bound", "near_radius", "free_measure", "unit_ball_volume"]


@dataclass(frozen=True)
class SamplingSettings:
    """Everything a sampling planner run depends on; the same settings and seed give the same path."""

    seed: int = 0
    dims: int = 3
    eta_m: float | None = None
    gamma: float | None = None
    gamma_factor: float = 1.0
    extra_after_first: int = 2000
    extra_counts: str = "samples"
    max_samples: int = 200_000
    time_limit_s: float = 60.0
    max_nodes: int = 500_000
    region_m: float | None = None
    stall_samples: int = 300
    path_band_m: float | None = None
    path_bias: float = 0.5
    prune: bool = True
    refine_rounds: int = 12

    def __post_init__(self) -> None:
        if self.dims not in (2, 3):
            raise ValueError(f"SamplingSettings.dims must be 2 or 3, got {self.dims!r}")
        if self.extra_counts not in ("samples", "nodes"):
            raise ValueError(f"SamplingSettings.extra_counts must be 'samples' or 'nodes', got {self.extra_counts!r}")
        for name in ("max_samples", "max_nodes", "stall_samples"):
            if getattr(self, name) < 1:
                raise ValueError(f"SamplingSettings.{name} must be >= 1, got {getattr(self, name)!r}")
        if self.extra_after_first < 0:
            raise ValueError(f"SamplingSettings.extra_after_first must be >= 0, got {self.extra_after_first!r}")
        for name in ("eta_m", "gamma", "region_m", "path_band_m"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"SamplingSettings.{name} must be a finite number > 0, got {v!r}")
        if not 0.0 <= self.path_bias <= 1.0:
            raise ValueError(f"SamplingSettings.path_bias must be in [0, 1], got {self.path_bias!r}")
        if not (self.time_limit_s > 0 and self.gamma_factor > 0):
            raise ValueError("SamplingSettings.time_limit_s and gamma_factor must be > 0")

    def with_(self, **changes) -> SamplingSettings:
        """A copy with some fields changed."""
        return replace(self, **changes)


def unit_ball_volume(n: int) -> float:
    """zeta_n of eq. 5.3: the volume of the unit ball in n dimensions (pi for n = 2, 4/3 pi for n = 3)."""
    return math.pi ** (n / 2) / math.gamma(n / 2 + 1)


def free_measure(world: World, dims: int, z: float | None = None) -> float:
    """mu(X_free) of eq. 5.3: free area at altitude ``z`` (dims 2) or free volume (dims 3), m^2 or m^3."""
    b = world.bounds
    area = (b.xmax - b.xmin) * (b.ymax - b.ymin)
    if dims == 2:
        import shapely

        shapes = [p.shape for p in world.prisms if z is None or p.zmin <= z <= p.zmax]
        blocked = shapely.union_all(shapes).intersection(b.footprint).area if shapes else 0.0
        return max(area - blocked, 0.1 * area)
    volume = area * (b.zmax - b.zmin)
    blocked = 0.0
    for p in world.prisms:
        blocked += p.shape.area * max(0.0, min(p.zmax, b.zmax) - max(p.zmin, b.zmin))
    return max(volume - blocked, 0.1 * volume)


def gamma_lower_bound(mu_free: float, n: int) -> float:
    """The right-hand side of eq. 5.3: (2 (1 + 1/n))^(1/n) (mu(X_free) / zeta_n)^(1/n)."""
    return (2.0 * (1.0 + 1.0 / n)) ** (1.0 / n) * (mu_free / unit_ball_volume(n)) ** (1.0 / n)


def near_radius(gamma: float, n_vertices: int, n: int, eta: float) -> float:
    """Eq. 5.2: r = min(gamma (log|V| / |V|)^(1/n), eta), metres; eta while the tree has one vertex.

    >>> round(near_radius(200.0, 15000, 2, 50.0), 2)
    5.06
    >>> round(gamma_lower_bound(500 * 500, 2), 1)
    488.6
    """
    if n_vertices < 2:
        return eta
    return min(gamma * (math.log(n_vertices) / n_vertices) ** (1.0 / n), eta)

