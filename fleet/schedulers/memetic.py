"""Ours, beyond the thesis: the GA with an energy-aware decoder and a local search (a memetic GA).

**Energy-aware decoding.** Algorithm 9 gives an operation to the drone that finishes it first, even when
that drone's round trip is much longer than another's that finishes a little later; at k = 1 the depot
cell's six drones are the bottleneck and their energy is what runs out. The decoder can instead
minimise ``finish + energy_weight * energy`` (:class:`fleet.decoder.Decoder`); ``energy_weight`` is
chosen per instance from :data:`ENERGY_WEIGHTS` by decoding the same probe population (FJF plus random
orders) with each and keeping the best (0, plain Algorithm 9, is among them).

**Local search.** Every generation the best chromosome gets ``tries`` moves, each kept only when the decoded makespan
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

__all__ = ["memetic_orders", "LocalSearch", "pick_energy_weight", "ENERGY_WEIGHTS"]

ENERGY_WEIGHTS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)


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


def pick_energy_weight(decoder: Decoder, seed: int = 0, probes: int = 150,
                       weights: tuple[float, ...] = ENERGY_WEIGHTS) -> float:
    """The weight in ``weights`` whose decoder gives the best makespan over one probe population."""
    from fleet.schedulers.greedy import fjf_order

    rng = np.random.default_rng(seed + 7919)
    pop = np.empty((probes, decoder.n), dtype=np.int64)
    for i in range(probes):
        pop[i] = rng.permutation(decoder.remaining)
    pop[0] = fjf_order(decoder)
    best_w, best_f = 0.0, np.inf
    for w in weights:
        probe = Decoder(decoder.table, decoder.handoff, decoder.state, w, decoder.charge_while_idle)
        spans = probe.makespans(pop.copy())
        spans = spans[spans >= 0]
        if len(spans) and spans.min() < best_f - 1e-9:
            best_w, best_f = w, float(spans.min())
    return best_w


def memetic_orders(decoder: Decoder, seed: int = 0, tries: int = 24, energy_weight: float | None = None,
                   **ga_params) -> tuple[np.ndarray, float, dict]:
    """The GA (``ga_params`` as :func:`fleet.schedulers.ga.ga_orders`) with :class:`LocalSearch`, over
    a decoder with ``energy_weight`` (chosen by :func:`pick_energy_weight` when None). The order is
    meant for a decoder with that weight: the stats name it."""
    if energy_weight is None:
        energy_weight = pick_energy_weight(decoder, seed)
    weighted = Decoder(decoder.table, decoder.handoff, decoder.state, energy_weight, decoder.charge_while_idle)
    search = LocalSearch(weighted, tries)
    order, makespan, stats = ga_orders(weighted, seed=seed, improve=search, **ga_params)
    stats["local_search_decodes"] = search.decodes
    stats["energy_weight"] = energy_weight
    return order, makespan, stats
