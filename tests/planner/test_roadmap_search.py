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


def _stamped(r, q, any_angle=False):
    src, sc, lg, gcl, goal, lam = q
    w = _scratch_arrays(len(r.V))
    c = r.checker
    los_state = np.zeros(2, dtype=np.int64)
    los_stamp = np.full(max(len(c.prisms), 1), -1, dtype=np.int64)
    best, last, expanded = _astar(r.indptr, r.indices, r.V, src, sc, lg, gcl, goal, *W, lam, w.g, w.parent, w.seen,
                                  w.closed, w.goalc, w.goal_seen, w.gen, w.lazy, any_angle, c._box_lo, c._box_hi,
                                  los_state, los_stamp, c._kernel_args)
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


def _chain_cost(r, q, chain):
    """The cost of the path a search returned: start link, straight moves between its vertices, goal link."""
    src, sc, lg, gcl, goal, lam = q
    path = chain[::-1]
    c = float(sc[np.searchsorted(src, path[0])]) + float(gcl[np.searchsorted(lg, path[-1])])
    return c + sum(_move(r.V[b] - r.V[a], lam) for a, b in zip(path[:-1], path[1:], strict=False))


def test_any_angle_search_returns_a_free_path_of_its_cost_and_straightens(roadmap):
    """Lazy Theta*: each parent link of the returned path is a free segment (maybe not a graph edge),
    the cost reported is that path's, and over the queries the paths are shorter than plain A*'s."""
    qs = _queries(roadmap, 12, 4)
    plain_total = any_total = 0.0
    shortcuts = 0
    edges = set(zip(np.repeat(np.arange(len(roadmap.V)), np.diff(roadmap.indptr)).tolist(),
                    roadmap.indices.tolist(), strict=True))
    for q in qs:
        best, last, _, chain = _stamped(roadmap, q, any_angle=True)
        plain = _stamped(roadmap, q)[0]
        if last < 0:
            assert plain == math.inf
            continue
        path = chain[::-1]
        a, b = roadmap.V[path[:-1]], roadmap.V[path[1:]]
        assert roadmap.checker.segments_free(a, b).all()
        assert best == pytest.approx(_chain_cost(roadmap, q, chain), rel=1e-12)
        shortcuts += sum((u, v) not in edges for u, v in zip(path[:-1], path[1:], strict=False))
        plain_total += plain
        any_total += best
    assert shortcuts > 0, "no link of the any-angle paths left the graph's edges"
    assert any_total < plain_total
