"""One entry point for every scheduler: an instance (or a decoder) in, a :class:`Schedule` out."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fleet.decoder import Decoder
from fleet.errors import FleetError
from fleet.instance import Instance
from fleet.schedule import Schedule, from_decoded
from fleet.schedulers.bound import lower_bound
from fleet.schedulers.ga import ga_orders
from fleet.schedulers.greedy import fcfs_order, fjf_order
from fleet.schedulers.memetic import memetic_orders
from fleet.schedulers.pso import pso_orders

__all__ = ["ALGORITHMS", "solve", "solve_decoder"]

ALGORITHMS = ("fcfs", "fjf", "pso", "ga", "ga-ls")


def solve_decoder(decoder: Decoder, algorithm: str = "ga", seed: int = 0, **params: Any
                  ) -> tuple[np.ndarray, float, dict]:
    """(order, makespan in s, stats) of ``algorithm`` over the decoder's remaining operations.

    ``params`` go to the search (``generations``, ``population``, ``mutation``, ``crossover``, ``elite``,
    ``stop_at``, ``time_limit_s`` for the GA; ``iterations``, ``particles``, ``c1``, ``c2``, ... for PSO;
    ``tries`` too for ga-ls).
    """
    first = decoder.decode(fcfs_order(decoder))  # raises ScheduleError when an operation has no drone left
    if algorithm == "fcfs":
        return first["order"], first["makespan"], {}
    if algorithm == "fjf":
        order = decoder.repair(fjf_order(decoder))
        return order, decoder.decode(order)["makespan"], {}
    if algorithm == "ga":
        return ga_orders(decoder, seed=seed, **params)
    if algorithm == "ga-ls":
        return memetic_orders(decoder, seed=seed, **params)
    if algorithm == "pso":
        return pso_orders(decoder, seed=seed, **params)
    raise FleetError(f"unknown algorithm {algorithm!r}; choose one of {', '.join(ALGORITHMS)}")


def solve(instance: Instance, algorithm: str = "ga", seed: int = 0, **params: Any) -> Schedule:
    """Schedule every job of ``instance`` with ``algorithm`` (one of :data:`ALGORITHMS`), seeded.

    The lower bound (:func:`fleet.schedulers.bound.lower_bound`) is computed first; the searches stop
    early when they reach it. The returned schedule carries it, the run time and the search's stats.
    """
    t0 = time.perf_counter()
    table = instance.table()
    bound = lower_bound(table, instance.handoff)
    decoder = Decoder(table, instance.handoff, None, 0.0, instance.charge_while_idle)
    if algorithm in ("ga", "ga-ls", "pso"):
        params.setdefault("stop_at", bound)
    order, _, stats = solve_decoder(decoder, algorithm, seed, **params)
    if stats.get("energy_weight"):
        decoder = Decoder(table, instance.handoff, None, stats["energy_weight"], instance.charge_while_idle)
    decoded = decoder.decode(order)
    stats["time_s"] = time.perf_counter() - t0
    stats["speed"] = instance.speed_mps
    return from_decoded(table, instance.handoff, decoded, algorithm=algorithm, seed=seed, lower_bound=bound,
                        stats=stats, charge_while_idle=instance.charge_while_idle)
