"""Particle swarm optimisation over random keys (thesis 2.4.2 and 7.2.3), decoded by Algorithm 9.

A particle's position is one real key per remaining operation; its order is the operations sorted by
key, then repaired (each job's operations in sequence). Velocity and position follow eqs. 2.1 and 2.2
with the adaptive inertia of eq. 2.3, ``w = w_max - (w_max - w_min) k / K``. ``c1 = c2 = 2.25``, the best
value of Table 14. Table 9 (the PSO settings) is lost in our copy of the thesis; we use the GA's budget
(150 particles, 600 iterations, the thesis says both took similar time), ``w_max = 0.9``,
``w_min = 0.4`` (the usual range) and keys in [0, 1) with the velocity clamped to ``v_max = 0.25``
(with c1 + c2 = 4.5 the unclamped swarm diverges). No FJF particle: the thesis' PSO sometimes lost to FJF.
"""

from __future__ import annotations

import time

import numpy as np

from fleet.decoder import Decoder

__all__ = ["pso_orders", "PSO_DEFAULTS"]

PSO_DEFAULTS = {"iterations": 600, "particles": 150, "c1": 2.25, "c2": 2.25, "w_max": 0.9, "w_min": 0.4,
                "v_max": 0.25}


def pso_orders(decoder: Decoder, seed: int = 0, iterations: int = 600, particles: int = 150, c1: float = 2.25,
               c2: float = 2.25, w_max: float = 0.9, w_min: float = 0.4, v_max: float = 0.25,
               stop_at: float = 0.0, time_limit_s: float | None = None) -> tuple[np.ndarray, float, dict]:
    """Run the PSO; returns (best order, its makespan, stats)."""
    rng = np.random.default_rng(seed)
    n = decoder.n
    t0 = time.perf_counter()
    if n == 0:
        return decoder.remaining.copy(), 0.0, {"iterations": 0}
    ops = decoder.remaining
    x = rng.random((particles, n))
    v = rng.uniform(-v_max, v_max, (particles, n))

    def evaluate(keys: np.ndarray) -> np.ndarray:
        return decoder.makespans(ops[np.argsort(keys, axis=1)])

    f = evaluate(x)
    pbest, pbest_f = x.copy(), f.copy()
    g = int(np.argmin(f))
    gbest, gbest_f = x[g].copy(), float(f[g])
    k = 0
    for k in range(1, iterations + 1):
        if gbest_f <= stop_at + 1e-9:
            break
        if time_limit_s is not None and time.perf_counter() - t0 > time_limit_s:
            break
        w = w_max - (w_max - w_min) * k / iterations
        r1, r2 = rng.random((particles, n)), rng.random((particles, n))
        v = w * v + c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x)
        np.clip(v, -v_max, v_max, out=v)
        x = x + v
        f = evaluate(x)
        better = f < pbest_f
        pbest[better], pbest_f[better] = x[better], f[better]
        g = int(np.argmin(pbest_f))
        if pbest_f[g] < gbest_f:
            gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
    order = decoder.repair(ops[np.argsort(gbest)])
    return order, gbest_f, {"iterations": k, "time_s": time.perf_counter() - t0}
