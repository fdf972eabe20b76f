"""The two fixed-order schedulers of thesis 7.2.3: first come first served and furthest job first.

Both produce an order of the remaining operations that Algorithm 9 (:class:`fleet.decoder.Decoder`)
decodes; neither searches.

* **FCFS**: the operations in the order they are given: job by job as the instance lists them, each
  job's operations in sequence.
* **FJF**: job by job, the jobs sorted by the straight-line distance of their destination from their
  depot, furthest first (ties: instance order); the furthest jobs need the most hand-offs (Figure 29).
"""

from __future__ import annotations

import math

import numpy as np

from fleet.decoder import Decoder

__all__ = ["fcfs_order", "fjf_order"]


def fcfs_order(decoder: Decoder) -> np.ndarray:
    """The remaining operation ids job by job, in instance order."""
    return decoder.remaining.copy()


def fjf_order(decoder: Decoder) -> np.ndarray:
    """The remaining operation ids job by job, furthest destination from its depot first."""
    t = decoder.table
    depots = {d.id: d for d in t.model.depots}
    dist = np.array([math.hypot(j.destination[0] - depots[j.depot].x, j.destination[1] - depots[j.depot].y)
                     for j in t.jobs])
    rank = np.argsort(-dist, kind="stable")
    pos = np.empty(len(t.jobs), dtype=np.int64)
    pos[rank] = np.arange(len(t.jobs))
    ops = decoder.remaining
    keys = np.lexsort((ops, pos[t.op_job[ops]]))
    return ops[keys]
