"""What a roadmap (:mod:`planner.roadmap`) depends on besides the world, and the cache format's version.

Apart from the roadmap's module (which imports its compiled builders, hence numba), so that the shared
planning context (:mod:`planner.roadmap.cache`) is made, and a proof of "no path" given, without
importing numba; :mod:`planner.roadmap` re-exports both names.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass

__all__ = ["RoadmapSettings", "FORMAT"]

#: 2: the components' labels (``comp``) are stored, so a load labels nothing (1 had no ``comp``)
FORMAT = 2


@dataclass(frozen=True)
class RoadmapSettings:
    """What a roadmap depends on besides the world: margins (metres), planes and edge densities."""

    clearance_m: float
    drone_radius_m: float
    layers: tuple[float, ...] | None = None
    max_layers: int = 8
    knn: int = 8
    neighbours: int = 128
    up_links: int = 4

    def digest(self, world_digest: str) -> str:
        d = {"format": FORMAT, "world": world_digest, **asdict(self)}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()
