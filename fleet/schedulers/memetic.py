"""Ours, beyond the thesis: the GA with a local search on its best chromosome (a memetic GA).

Every generation the best chromosome gets ``tries`` moves, each kept only when the decoded makespan
does not get worse (ties are kept, to drift across plateaus):

* **critical move** (half of the tries): the job that finishes last is the one to speed up; one of its
  remaining operations moves to a random earlier position of the order;
* **insertion** (the other half): a random operation moves to a random position.

The repair keeps every job's operations in sequence after a move. Everything else is the GA of
:mod:`fleet.schedulers.ga` with the same seed handling.
"""

from __future__ import annotations

import numpy as np

from fleet.decoder import Decoder
from fleet.schedulers.ga import ga_orders

__all__ = ["memetic_orders", "LocalSearch"]


class LocalSearch:
    """The move-and-keep local search, bound to a decoder (see the module docstring)."""

    def __init__(self, decoder: Decoder, tries: int = 24):
        self.decoder = decoder
        self.tries = tries
        self.decodes = 0

    def _critical_position(self, order: np.ndarray, rng: np.random.Generator) -> int:
        decoded = self.decoder.decode(order)
        end = decoded["end"][order]
        last_job = self.decoder.table.op_job[order[int(np.argmax(end))]]
        positions = np.flatnonzero(self.decoder.table.op_job[order] == last_job)
        return int(rng.choice(positions))

    def __call__(self, order: np.ndarray, makespan: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
        n = len(order)
        if n < 2:
            return order, makespan
        best, best_f = order.copy(), makespan
        trial = np.empty((1, n), dtype=np.int64)
        out = np.zeros(1)
        for i in range(self.tries):
            if i % 2 == 0:
                src = self._critical_position(best, rng)
                self.decodes += 1
                if src == 0:
                    continue
                dst = int(rng.integers(0, src))
            else:
                src, dst = int(rng.integers(0, n)), int(rng.integers(0, n))
                if src == dst:
                    continue
            moved = np.delete(best, src)
            trial[0] = np.insert(moved, dst, best[src])
            self.decoder.makespans(trial, None, out)
            self.decodes += 1
            if 0 <= out[0] <= best_f:
                best, best_f = trial[0].copy(), float(out[0])
        return best, best_f


def memetic_orders(decoder: Decoder, seed: int = 0, tries: int = 24, **ga_params) -> tuple[np.ndarray, float, dict]:
    """The GA (``ga_params`` as :func:`fleet.schedulers.ga.ga_orders`) with :class:`LocalSearch`."""
    search = LocalSearch(decoder, tries)
    order, makespan, stats = ga_orders(decoder, seed=seed, improve=search, **ga_params)
    stats["local_search_decodes"] = search.decodes
    return order, makespan, stats
