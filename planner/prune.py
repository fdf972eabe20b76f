"""Path pruning (thesis 5.3.4), shared by every planner: shortcuts until none lowers the cost.

:func:`shortcut` walks the path from the start; from each kept vertex it asks the collision checker
which later vertices it sees, farthest first, and jumps to the farthest one whose shortcut does not
raise the path's cost (turns included, re-evaluated on the whole path). Passes repeat until one changes
nothing. :func:`refine` then alternates subdividing the segments and shortcutting, so the bends can
slide off the graph's nodes onto obstacle edges (the optimal 3D path bends on edges, not only at
corners); it stops when a round improves the cost by less than ``rel_tol``.

Both never increase the cost (a change is accepted only when the cost does not rise) and never leave the
free space (every new segment is checked exactly).
"""

from __future__ import annotations

import numpy as np

from planner.collision import CollisionChecker
from planner.cost import EnergyCost

__all__ = ["shortcut", "refine", "tighten", "prune"]

_EPS = 1e-9


def shortcut(path: np.ndarray, checker: CollisionChecker, cost: EnergyCost, max_passes: int = 50) -> np.ndarray:
    """Remove vertices while a straight, collision-free shortcut does not raise the cost (compiled,
    :mod:`planner.prune_kernels`: a segment the checker's compiled test is not certain about counts as
    blocked)."""
    from planner.prune_kernels import shortcut_compiled  # numba on first use, not at import

    return shortcut_compiled(path, checker, cost, max_passes)


def refine(path: np.ndarray, checker: CollisionChecker, cost: EnergyCost, rounds: int = 12,
           rel_tol: float = 1e-6, pieces: int = 4) -> np.ndarray:
    """Subdivide each segment into ``pieces`` and shortcut again, while the cost keeps dropping."""
    p = shortcut(path, checker, cost)
    c = cost.cost(p)
    for _ in range(rounds):
        q = shortcut(_subdivide(p, pieces), checker, cost)
        cq = cost.cost(q)
        if cq > c - rel_tol * max(c, 1.0):
            if cq <= c:
                p = q
            break
        p, c = q, cq
    return p


def tighten(path: np.ndarray, checker: CollisionChecker, cost: EnergyCost, sweeps: int = 40,
            rel_tol: float = 1e-7) -> np.ndarray:
    """Pull each bend towards the chord of its neighbours while the cost falls and the segments stay free.

    Shortcuts only delete vertices, so a bend placed on a graph node (say 12 m too high on a building's
    corner) can never move. Here each interior vertex ``v`` tries ``v + a (T - v)`` for the targets ``T``
    = its projection on the chord of its neighbours, the same with only its height changed (sliding
    along a vertical edge) and with only its x, y changed, and steps ``a`` = 1, 1/2, ... 1/32; it keeps the
    cheapest free candidate that lowers the cost of its two segments and the turns around them. Sweeps
    repeat (then a shortcut pass drops the vertices that became collinear) until a sweep gains less than
    ``rel_tol`` of the cost.

    Compiled (:mod:`planner.prune_kernels`) on the checker's compiled segment test: a segment that test
    is not certain about (grazing a polygon) counts as blocked, so moves stay provably free.
    """
    from planner.prune_kernels import tighten_compiled  # numba on first use, not at import

    return tighten_compiled(path, checker, cost, sweeps, rel_tol)


def prune(path: np.ndarray, checker: CollisionChecker, cost: EnergyCost, refine_rounds: int = 12,
          rel_tol: float = 1e-7) -> np.ndarray:
    """The planners' pruning step: :func:`shortcut`, :func:`tighten`, then :func:`refine` and
    :func:`tighten` again (``refine_rounds=0`` stops after the first shortcut). ``rel_tol``: the relative
    gain under which a tightening sweep ends the tightening (and, times 10, a refinement round)."""
    if refine_rounds <= 0:
        return shortcut(path, checker, cost)
    p = tighten(path, checker, cost, rel_tol=rel_tol)
    p = refine(p, checker, cost, rounds=refine_rounds, rel_tol=max(10 * rel_tol, 1e-6))
    return tighten(p, checker, cost, rel_tol=rel_tol)


def _subdivide(p: np.ndarray, pieces: int) -> np.ndarray:
    if len(p) < 2:
        return p
    t = np.arange(pieces) / pieces
    seg = p[:-1, None, :] + t[None, :, None] * (p[1:, None, :] - p[:-1, None, :])
    return np.concatenate([seg.reshape(-1, 3), p[-1:]])
