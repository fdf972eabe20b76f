"""The path pruning of thesis 5.3.4 as the sampling planners call it.

Temporary: until the package's one pruning routine (``planner.prune``) lands, this is the thesis'
triangle-inequality shortcut: from the last vertex, walk back over the earlier vertices while they
stay visible and jump to the earliest visible one; repeat from there; iterate until nothing changes.
"""

from __future__ import annotations

import numpy as np

from planner.collision import CollisionChecker
from planner.cost import EnergyCost

__all__ = ["prune_path"]


def prune_path(path: np.ndarray, checker: CollisionChecker, cost: EnergyCost) -> np.ndarray:
    """Shortcut ``path`` (n, 3) metres; never raises its cost (shortcuts obey the triangle inequality)."""
    p = np.asarray(path, dtype=float).reshape(-1, 3)
    for _ in range(len(p)):
        q = _one_pass(p, checker)
        if len(q) == len(p):
            break
        p = q
    return p


def _one_pass(p: np.ndarray, checker: CollisionChecker) -> np.ndarray:
    keep = [len(p) - 1]
    i = len(p) - 1
    while i > 0:
        j = i - 1
        while j - 1 >= 0 and checker.segment_free(p[j - 1], p[i]):
            j -= 1
        keep.append(j)
        i = j
    return p[keep[::-1]]
