"""The genetic algorithm of thesis 7.2.2 over operation orders, decoded by Algorithm 9.

* **Chromosome**: an order of the remaining operation ids, repaired (:meth:`Decoder.repair`) so each
  job's operations come in sequence. The initial population is random orders plus one FJF order.
* **Fitness** ``1 / F`` (F the decoded makespan); **roulette-wheel** parent selection proportional to it;
  the ``elite`` best chromosomes pass unchanged to the next generation.
* **Slice crossover** (probability ``crossover``): a random slice (random start, random length) of the
  first parent goes to the same positions of the child, the other positions take the remaining
  operations in the second parent's order; otherwise the child is a copy of the first parent.
* **Swap mutation** (probability ``mutation`` per child): two positions swap; the repair that follows
  puts each job's operations back in sequence, so the swap is precedence-safe (it exchanges which job
  is served at those two positions).
* Defaults of Table 8: 600 generations, 150 chromosomes, mutation 0.01, crossover 0.9. Table 8's elite
  count is lost in our copy of the thesis; we use 2.
* Seeded (numpy ``default_rng(seed)``): the same seed gives the same schedule. Children that are plain
  copies are not decoded again, and the run stops early once the best makespan reaches ``stop_at``
  (by default the lower bound), which cannot change the result.
"""

from __future__ import annotations

import time

import numpy as np

from fleet.decoder import Decoder, njit
from fleet.schedulers.greedy import fjf_order

__all__ = ["ga_orders", "GA_DEFAULTS", "breed", "roulette"]

GA_DEFAULTS = {"generations": 600, "population": 150, "mutation": 0.01, "crossover": 0.9, "elite": 2}


@njit(cache=True)
def _breed(pop, pa, pb, cross, cut_start, cut_len, mutate, mi, mj, n_total, out):
    n = pop.shape[1]
    mark = np.zeros(n_total, dtype=np.bool_)
    for c in range(out.shape[0]):
        a = pop[pa[c]]
        if cross[c]:
            b = pop[pb[c]]
            s = cut_start[c]
            e = s + cut_len[c]
            if e > n:
                e = n
            for i in range(s, e):
                mark[a[i]] = True
                out[c, i] = a[i]
            k = 0
            for i in range(n):
                if k == s:
                    k = e
                if k >= n:
                    break
                if not mark[b[i]]:
                    out[c, k] = b[i]
                    k += 1
            for i in range(s, e):
                mark[a[i]] = False
        else:
            for i in range(n):
                out[c, i] = a[i]
        if mutate[c]:
            t = out[c, mi[c]]
            out[c, mi[c]] = out[c, mj[c]]
            out[c, mj[c]] = t


def roulette(rng: np.random.Generator, makespans: np.ndarray, size: int) -> np.ndarray:
    """Indices drawn with probability proportional to fitness 1 / F."""
    fit = 1.0 / makespans
    return rng.choice(len(makespans), size=size, p=fit / fit.sum())


def breed(rng: np.random.Generator, pop: np.ndarray, makespans: np.ndarray, children: int,
          crossover: float, mutation: float, n_total: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``children`` new orders (roulette parents, slice crossover, swap mutation) and which of them
    differ from their first parent (those need decoding), and their first parents."""
    n = pop.shape[1]
    pa = roulette(rng, makespans, children)
    pb = roulette(rng, makespans, children)
    cross = rng.random(children) < crossover
    start = rng.integers(0, n, children)
    length = rng.integers(1, n + 1, children)
    mutate = rng.random(children) < mutation
    mi = rng.integers(0, n, children)
    mj = rng.integers(0, n, children)
    out = np.empty((children, n), dtype=np.int64)
    _breed(pop, pa, pb, cross, start, length, mutate, mi, mj, n_total, out)
    return out, cross | mutate, pa


def ga_orders(decoder: Decoder, seed: int = 0, generations: int = 600, population: int = 150,
              mutation: float = 0.01, crossover: float = 0.9, elite: int = 2, stop_at: float = 0.0,
              seeds: list[np.ndarray] | None = None, improve=None, time_limit_s: float | None = None
              ) -> tuple[np.ndarray, float, dict]:
    """Run the GA; returns (best order, its makespan, stats). ``seeds`` are extra initial orders (FJF
    is always one); ``improve(order, makespan, rng) -> (order, makespan)`` is applied to the best
    chromosome each generation when given (the local search of :mod:`fleet.schedulers.memetic`)."""
    rng = np.random.default_rng(seed)
    n = decoder.n
    t0 = time.perf_counter()
    if n == 0:
        return decoder.remaining.copy(), 0.0, {"generations": 0, "decodes": 0}
    pop = np.empty((population, n), dtype=np.int64)
    for i in range(population):
        pop[i] = rng.permutation(decoder.remaining)
    initial = [fjf_order(decoder)] + list(seeds or [])
    for i, s in enumerate(initial[:population]):
        pop[i] = s
    span = decoder.makespans(pop)
    decodes = population
    history = [float(span.min())]
    done = 0
    for _ in range(generations):
        if span.min() <= stop_at + 1e-9:
            break
        if time_limit_s is not None and time.perf_counter() - t0 > time_limit_s:
            break
        order = np.argsort(span, kind="stable")
        keep = order[:elite]
        kids, needs, parent = breed(rng, pop, span, population - elite, crossover, mutation, decoder.table.n_ops)
        kid_span = span[parent].copy()
        decoder.makespans(kids, needs, kid_span)
        decodes += int(needs.sum())
        pop = np.concatenate([pop[keep], kids])
        span = np.concatenate([span[keep], kid_span])
        if improve is not None:
            b = int(np.argmin(span))
            pop[b], span[b] = improve(pop[b], float(span[b]), rng)
        history.append(float(span.min()))
        done += 1
    b = int(np.argmin(span))
    return pop[b].copy(), float(span[b]), {"generations": done, "decodes": decodes, "history": history,
                                           "time_s": time.perf_counter() - t0}
