"""The graph arrays of a roadmap (:mod:`planner.roadmap`): CSR adjacency, connected components and
sorted unique pairs, compiled where a city's millions of edges make numpy's temporaries the cost."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["unique_sorted"]


def _unique_pairs(E: np.ndarray, n: int) -> np.ndarray:
    """Distinct unordered pairs (i < j) of (e, 2) indices below ``n``, self-pairs dropped, in order."""
    E = np.sort(np.asarray(E, dtype=np.int64), axis=1)
    E = E[E[:, 0] != E[:, 1]]
    key = unique_sorted(E[:, 0] * n + E[:, 1])
    return np.column_stack([key // n, key % n])


def unique_sorted(a: np.ndarray) -> np.ndarray:
    """``np.unique`` of a 1-D array by a sort (numpy 2.4's ``unique`` is many times slower here)."""
    s = np.sort(np.asarray(a).reshape(-1))
    if len(s) < 2:
        return s
    keep = np.empty(len(s), dtype=bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


def _first_of_each(xy: np.ndarray) -> np.ndarray:
    """Indices (ascending) of the first row of each distinct (x, y) row of ``xy``."""
    order = np.lexsort((xy[:, 1], xy[:, 0]))
    s = xy[order]
    new = np.ones(len(s), dtype=bool)
    new[1:] = np.any(s[1:] != s[:-1], axis=1)
    # lexsort is stable: the first of each run is the lowest index
    return np.sort(order[new])


def _csr(E: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The symmetric CSR adjacency (indptr int64, indices int32, each row sorted, repeats merged) of the
    undirected edges (e, 2); compiled, without the (2e,) temporaries of a sparse-matrix conversion."""
    E = np.ascontiguousarray(np.asarray(E, dtype=np.int64).reshape(-1, 2))
    return _csr_kernel(E, int(n))


def _csr_kernel(E, n):
    """The CSR of the edges ``E`` (e, 2) over ``n`` vertices: :func:`_csr_add` onto an empty graph."""
    return _csr_add(np.zeros(1, dtype=np.int64), np.empty(0, dtype=np.int32), E, n)


@numba.njit(cache=True)
def _csr_add(indptr, indices, E, n):
    """The CSR of :func:`_csr` for an old one (rows up to its size) plus the edges (e, 2), up to ``n``."""
    n_old = len(indptr) - 1
    deg = np.zeros(n + 1, dtype=np.int64)
    for i in range(n_old):
        deg[i + 1] = indptr[i + 1] - indptr[i]
    for e in range(E.shape[0]):
        deg[E[e, 0] + 1] += 1
        deg[E[e, 1] + 1] += 1
    for i in range(n):
        deg[i + 1] += deg[i]
    pos = deg[:-1].copy()
    ind = np.empty(deg[-1], dtype=np.int32)
    for i in range(n_old):
        for q in range(indptr[i], indptr[i + 1]):
            ind[pos[i]] = indices[q]
            pos[i] += 1
    for e in range(E.shape[0]):
        a, b = E[e, 0], E[e, 1]
        ind[pos[a]] = b
        pos[a] += 1
        ind[pos[b]] = a
        pos[b] += 1
    out = np.zeros(n + 1, dtype=np.int64)
    w = 0
    for i in range(n):
        row = np.sort(ind[deg[i]:deg[i + 1]])
        last = -1
        for v in row:
            if v != last:
                ind[w] = v
                w += 1
                last = v
        out[i + 1] = w
    return out, ind[:w].copy()


def _grown_components(comp: np.ndarray, added: np.ndarray, n: int) -> np.ndarray:
    """Component labels after appending vertices (up to ``n``) and edges ``added`` to a graph labelled
    ``comp``: the components of the small graph of old components and new vertices."""
    n0 = len(comp)
    c = int(comp.max()) + 1 if n0 else 0
    node = np.concatenate([comp.astype(np.int64), c + np.arange(n - n0)])
    return _components_of_pairs(node[added], c + n - n0)[node].astype(np.int32)


def _components_of_pairs(E: np.ndarray, n: int) -> np.ndarray:
    from scipy.sparse import csr_matrix  # scipy where it is used: a "no path" proof needs none
    from scipy.sparse.csgraph import connected_components

    E = np.asarray(E, dtype=np.int64).reshape(-1, 2)
    m = csr_matrix((np.ones(len(E), dtype=np.int8), (E[:, 0], E[:, 1])), shape=(n, n))
    _, labels = connected_components(m, directed=False)
    return labels


def _edges_of(indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    rows = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
    keep = rows < indices
    return np.column_stack([rows[keep], indices[keep]]).astype(np.int64)


def _components(indptr: np.ndarray, indices: np.ndarray, n: int) -> np.ndarray:
    if n == 0:
        return np.zeros(0, dtype=np.int32)
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    m = csr_matrix((np.ones(len(indices), dtype=np.int8), indices, indptr), shape=(n, n))
    _, labels = connected_components(m, directed=False)
    return labels.astype(np.int32)
