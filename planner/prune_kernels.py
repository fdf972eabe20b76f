"""Compiled (numba) :func:`planner.prune.tighten` and :func:`planner.prune.shortcut`: the same sweeps,
candidates, order and acceptance rules, on the collision checker's compiled segment test
(:func:`planner.collision.kernels.segment_status`).

A segment the compiled test is not certain about (it grazes a polygon's vertex or edge; the checker
would ask GEOS) counts as blocked here: a move is only made onto segments proven free, so the path stays
collision-free, and at worst a grazing move is left out. ENU metres; costs as :class:`EnergyCost`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.collision import segment_status

__all__ = ["tighten_compiled", "shortcut_compiled", "certainly_free"]

_EPS = 1e-9
_EPS_LEN = 1e-9
_STEPS = np.array([1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125])


@numba.njit(cache=True, inline="always")
def _move(dx, dy, dz, w):
    return w[0] * math.sqrt(dx * dx + dy * dy + dz * dz) + w[1] * max(dz, 0.0) + w[2] * max(-dz, 0.0)


@numba.njit(cache=True, inline="always")
def _turn(ux, uy, uz, vx, vy, vz, w):
    """Turn cost between directions u and v (any lengths; a zero one: no turn), prune's ``_angles``."""
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    nv = math.sqrt(vx * vx + vy * vy + vz * vz)
    cos = 1.0
    if nu > _EPS and nv > _EPS:
        cos = (ux * vx + uy * vy + uz * vz) / (nu * nv)
    a = math.degrees(math.acos(min(max(cos, -1.0), 1.0)))
    return w[3] * math.radians(a) if a > w[4] else 0.0


@numba.njit(cache=True)
def _path_cost(p, w):
    """:meth:`EnergyCost.cost` of an (n, 3) path."""
    c = 0.0
    for i in range(len(p) - 1):
        c += _move(p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1], p[i + 1, 2] - p[i, 2], w)
    if w[3] > 0.0:
        # turn angles between consecutive segments longer than _EPS_LEN (cost.turn_angles_deg)
        px = py = pz = 0.0
        have = False
        for i in range(len(p) - 1):
            dx, dy, dz = p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1], p[i + 1, 2] - p[i, 2]
            n = math.sqrt(dx * dx + dy * dy + dz * dz)
            if n <= _EPS_LEN:
                continue
            dx, dy, dz = dx / n, dy / n, dz / n
            if have:
                cos = min(max(px * dx + py * dy + pz * dz, -1.0), 1.0)
                a = math.degrees(math.acos(cos))
                if a > w[4]:
                    c += w[3] * math.radians(a)
            px, py, pz, have = dx, dy, dz, True
    return c


@numba.njit(cache=True)
def certainly_free(a, b, box_lo, box_hi, state, stamp, k):
    """Whether the segment a -> b is inside the bounds and certainly free (``state[0]``: the stamp mark,
    ``state[1]``: segments asked)."""
    state[1] += 1
    for d in range(3):
        if a[d] < box_lo[d] or a[d] > box_hi[d] or b[d] < box_lo[d] or b[d] > box_hi[d]:
            return False
    state[0] += 1
    st, _ = segment_status(a[0], a[1], a[2], b[0], b[1], b[2], state[0], stamp, k[0], k[1], k[2], k[3], k[4],
                           k[5], k[6], k[7], k[8], k[9], k[10], k[11], k[12], k[13])
    return st == 0


@numba.njit(cache=True)
def _local(p, i, qx, qy, qz, w):
    """prune's ``_local_costs`` of vertex ``i`` moved to q."""
    a, b = p[i - 1], p[i + 1]
    c = _move(qx - a[0], qy - a[1], qz - a[2], w) + _move(b[0] - qx, b[1] - qy, b[2] - qz, w)
    if w[3] > 0.0:
        c += _turn(qx - a[0], qy - a[1], qz - a[2], b[0] - qx, b[1] - qy, b[2] - qz, w)
        if i - 2 >= 0:
            c += _turn(a[0] - p[i - 2, 0], a[1] - p[i - 2, 1], a[2] - p[i - 2, 2], qx - a[0], qy - a[1], qz - a[2], w)
        if i + 2 < len(p):
            c += _turn(b[0] - qx, b[1] - qy, b[2] - qz, p[i + 2, 0] - b[0], p[i + 2, 1] - b[1], p[i + 2, 2] - b[2], w)
    return c


@numba.njit(cache=True)
def _tighten_vertex(p, i, w, box_lo, box_hi, state, stamp, k):
    """Move vertex ``i`` to its cheapest free candidate that lowers its local cost (prune's rule)."""
    a, v, b = p[i - 1].copy(), p[i].copy(), p[i + 1].copy()
    ab = b - a
    n2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2]
    if n2 <= _EPS:
        return
    t = ((v[0] - a[0]) * ab[0] + (v[1] - a[1]) * ab[1] + (v[2] - a[2]) * ab[2]) / n2
    t = min(max(t, 0.0), 1.0)
    proj = a + t * ab
    targets = np.empty((3, 3))
    targets[0] = proj
    targets[1] = v
    targets[1, 2] = proj[2]
    targets[2] = proj
    targets[2, 2] = v[2]
    cand = np.empty((18, 3))
    costs = np.empty(18)
    for r in range(3):
        for s in range(6):
            q = v + _STEPS[s] * (targets[r] - v)
            cand[r * 6 + s] = q
            costs[r * 6 + s] = _local(p, i, q[0], q[1], q[2], w)
    base = _local(p, i, v[0], v[1], v[2], w)
    order = np.argsort(costs, kind="mergesort")
    for o in order:
        if not costs[o] < base - _EPS:
            break
        if (certainly_free(a, cand[o], box_lo, box_hi, state, stamp, k)
                and certainly_free(cand[o], b, box_lo, box_hi, state, stamp, k)):
            p[i] = cand[o]
            return


@numba.njit(cache=True)
def _dedupe(p):
    n = len(p)
    if n < 2:
        return p
    keep = np.ones(n, dtype=np.bool_)
    for i in range(1, n):
        d = p[i] - p[i - 1]
        keep[i] = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) > _EPS
    keep[n - 1] = True
    out = p[keep]
    if len(out) >= 2:
        d = out[-1] - out[-2]
        if math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) <= _EPS:
            out = np.concatenate((out[:-2], out[-1:]))
    return out


@numba.njit(cache=True)
def _shortcut(path, w, box_lo, box_hi, state, stamp, k, max_passes):
    """prune's ``shortcut``: passes of farthest-visible jumps that do not raise the cost."""
    p = _dedupe(path)
    for _ in range(max_passes):
        changed = False
        i = 0
        while i < len(p) - 2:
            base = _path_cost(p, w) if w[3] > 0.0 else 0.0
            for j in range(len(p) - 1, i + 1, -1):
                if not certainly_free(p[i], p[j], box_lo, box_hi, state, stamp, k):
                    continue
                q = np.concatenate((p[:i + 1], p[j:]))
                if w[3] <= 0.0 or _path_cost(q, w) <= base + _EPS:
                    p = q
                    changed = True
                    break
            i += 1
        if not changed:
            break
    return p


@numba.njit(cache=True)
def _tighten(path, w, sweeps, rel_tol, box_lo, box_hi, state, stamp, k):
    p = _shortcut(path, w, box_lo, box_hi, state, stamp, k, 50)
    c = _path_cost(p, w)
    for _ in range(sweeps):
        for r in range(3):
            for i in range(1 + r, len(p) - 1, 3):
                _tighten_vertex(p, i, w, box_lo, box_hi, state, stamp, k)
        p = _shortcut(p, w, box_lo, box_hi, state, stamp, k, 50)
        cp = _path_cost(p, w)
        if cp > c - rel_tol * max(c, 1.0):
            break
        c = cp
    return p


def tighten_compiled(path: np.ndarray, checker, cost, sweeps: int, rel_tol: float) -> np.ndarray:
    """:func:`planner.prune.tighten` compiled (see the module docstring); counts its segment queries in
    ``checker.stats``."""
    w = np.array([cost.w_length, cost.w_climb, cost.w_descent, cost.w_turn, cost.turn_threshold_deg], dtype=float)
    p = np.ascontiguousarray(np.asarray(path, dtype=float).reshape(-1, 3)).copy()
    state = np.zeros(2, dtype=np.int64)
    stamp = np.full(max(len(checker.prisms), 1), -1, dtype=np.int64)
    out = _tighten(p, w, int(sweeps), float(rel_tol), checker._box_lo, checker._box_hi, state, stamp,
                   checker._kernel_args)
    checker.stats.segment_queries += int(state[1])
    return out


def shortcut_compiled(path: np.ndarray, checker, cost, max_passes: int) -> np.ndarray:
    """:func:`planner.prune.shortcut` compiled (see the module docstring)."""
    w = np.array([cost.w_length, cost.w_climb, cost.w_descent, cost.w_turn, cost.turn_threshold_deg], dtype=float)
    p = np.ascontiguousarray(np.asarray(path, dtype=float).reshape(-1, 3)).copy()
    state = np.zeros(2, dtype=np.int64)
    stamp = np.full(max(len(checker.prisms), 1), -1, dtype=np.int64)
    out = _shortcut(p, w, checker._box_lo, checker._box_hi, state, stamp, checker._kernel_args, int(max_passes))
    checker.stats.segment_queries += int(state[1])
    return out
