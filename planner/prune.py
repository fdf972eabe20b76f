"""Path pruning (thesis 5.3.4), shared by every planner: shortcuts until none lowers the cost.

:func:`shortcut` walks the path from the start; from each kept vertex it asks the collision checker, in
one vectorised call, which later vertices it sees, and jumps to the farthest one whose shortcut does not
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
from planner.prune_kernels import tighten_compiled

__all__ = ["shortcut", "refine", "tighten", "prune"]

_EPS = 1e-9


def shortcut(path: np.ndarray, checker: CollisionChecker, cost: EnergyCost, max_passes: int = 50) -> np.ndarray:
    """Remove vertices while a straight, collision-free shortcut does not raise the cost."""
    p = _dedupe(np.asarray(path, dtype=float).reshape(-1, 3))
    for _ in range(max_passes):
        q, changed = _one_pass(p, checker, cost)
        p = q
        if not changed:
            break
    return p


_ALL_PAIRS_MAX = 160


def _one_pass(p: np.ndarray, checker: CollisionChecker, cost: EnergyCost) -> tuple[np.ndarray, bool]:
    changed = False
    i = 0
    n = len(p)
    # a pass only deletes vertices, so which of them see each other is fixed: for a path of moderate
    # length ask about every pair in one query (ids[k] is the original index of p[k])
    seen = None
    if 3 <= n <= _ALL_PAIRS_MAX:
        a, b = np.triu_indices(n, 2)
        seen = np.zeros((n, n), dtype=bool)
        seen[a, b] = checker.segments_free(p[a], p[b])
    ids = np.arange(n)
    while i < len(p) - 2:
        js = np.arange(len(p) - 1, i + 1, -1)             # farthest first
        if seen is not None:
            free = seen[ids[i], ids[js]]
        else:
            free = checker.segments_free(np.repeat(p[i:i + 1], len(js), axis=0), p[js])
        base = cost.cost(p) if cost.has_turn_cost else None
        for j in js[free]:
            q = np.concatenate([p[:i + 1], p[j:]])
            if base is None or cost.cost(q) <= base + _EPS:
                p = q
                ids = np.concatenate([ids[:i + 1], ids[j:]])
                changed = True
                break
        i += 1
    return p, changed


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


def _dedupe(p: np.ndarray) -> np.ndarray:
    if len(p) < 2:
        return p
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(p, axis=0), axis=1) > _EPS
    keep[-1] = True
    out = p[keep]
    if len(out) >= 2 and np.linalg.norm(out[-1] - out[-2]) <= _EPS:
        out = np.delete(out, -2, axis=0)
    return out
