"""The roadmap's A* on per-thread scratch arrays with stamps gives the search over freshly filled arrays:
the same cost, last vertex, expansions and path, search after search, across a stamp wrap and on
several threads at once."""

from __future__ import annotations

import heapq
import math
import threading

import numpy as np
import pytest

from planner import World
from planner.citygen import generate_city
from planner.citygen_files import city_world_dict
from planner.roadmap import context
from planner.roadmap.search import _STAMP_MAX, _astar, _scratch, _scratch_arrays

W = (1.0, 3.0, 0.5)   # length, climb and descent weights


@pytest.fixture(scope="module")
def roadmap():
    world = World.from_dict(city_world_dict(generate_city(120, 3)))
    return context(world, 2.0, 0.5, disk=False).roadmap


def _move(d, lam):
    c = W[0] * math.sqrt(d[0] ** 2 + d[1] ** 2 + (lam * d[2]) ** 2)
    return c + (W[1] * d[2] if d[2] > 0 else -W[2] * d[2])


def _reference(r, src, sc, lg, gcl, goal, lam):
    """The search as it was, over arrays filled for every search (plain Python)."""
    V, n = r.V, len(r.V)
    g, parent, closed = np.full(n, np.inf), np.full(n, -1), np.zeros(n, dtype=bool)
    gc = np.full(n, np.inf)
    gc[lg] = gcl
    heap = []
    for v, c in zip(src.tolist(), sc.tolist(), strict=True):
        if c < g[v]:
            g[v], parent[v] = c, -2
            heapq.heappush(heap, (c + _move(goal - V[v], lam), v))
    best, last, expanded = math.inf, -1, 0
    while heap:
        f, u = heapq.heappop(heap)
        if closed[u]:
            continue
        if f >= best:
            break
        closed[u] = True
        expanded += 1
        if g[u] + gc[u] < best:
            best, last = g[u] + gc[u], u
        for v in r.indices[r.indptr[u]:r.indptr[u + 1]].tolist():
            if not closed[v]:
                c = g[u] + _move(V[v] - V[u], lam)
                if c < g[v]:
                    g[v], parent[v] = c, u
                    heapq.heappush(heap, (c + _move(goal - V[v], lam), v))
    return best, last, expanded, _chain(parent, last)


def _chain(parent, last):
    out = [last] if last >= 0 else []
    while out and parent[out[-1]] >= 0:
        out.append(int(parent[out[-1]]))
    return out


def _queries(r, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        src = np.unique(rng.choice(len(r.V), 6, replace=False)).astype(np.int64)
        lg = np.unique(rng.choice(len(r.V), 6, replace=False)).astype(np.int64)
        goal = r.V[lg[0]] + rng.normal(0, 3, 3)
        out.append((src, rng.random(len(src)) * 20, lg, rng.random(len(lg)) * 20, goal, float(rng.choice([1.0, 0.3]))))
    return out


def _stamped(r, q):
    src, sc, lg, gcl, goal, lam = q
    w = _scratch_arrays(len(r.V))
    best, last, expanded = _astar(r.indptr, r.indices, r.V, src, sc, lg, gcl, goal, *W, lam, w.g, w.parent, w.seen,
                                  w.closed, w.goalc, w.goal_seen, w.gen)
    return best, last, expanded, _chain(w.parent, last)


def test_search_after_search_is_the_fresh_search(roadmap):
    qs = _queries(roadmap, 12, 1)
    for q in qs:
        assert _stamped(roadmap, q) == _reference(roadmap, *q)
    assert any(r[2] > 50 for r in map(lambda q: _stamped(roadmap, q), qs)), "the queries should search"


def test_a_stamp_wrap_clears_the_stamps(roadmap):
    q1, q2 = _queries(roadmap, 2, 2)
    _scratch_arrays(len(roadmap.V))
    _scratch.gen = _STAMP_MAX - 1
    assert _stamped(roadmap, q1) == _reference(roadmap, *q1)      # the last stamp before the wrap
    assert _stamped(roadmap, q2) == _reference(roadmap, *q2)      # stamps cleared, gen 1
    assert _scratch.gen == 1


def test_threads_have_their_own_scratch(roadmap):
    qs = _queries(roadmap, 16, 3)
    want = [_reference(roadmap, *q) for q in qs]
    got: dict[int, list] = {}

    def run(k):
        got[k] = [_stamped(roadmap, q) for q in (qs if k % 2 else qs[::-1])]

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k, res in got.items():
        assert res == (want if k % 2 else want[::-1])
