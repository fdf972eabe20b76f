"""When a sampling run stops (thesis Table 6 and 5.4.1), and why.

A run stops, in this order of precedence, when

* ``converged``: a path exists and ``extra_after_first`` more samples (Table 6: "x + N samples", x the
  samples it took to find the first path) or inserted nodes (5.4.1) have been spent on improving it;
  with ``extra_after_first = 0`` (RRT) it stops at the first path;
* ``time``: the wall-clock limit (the smaller of the settings' and the call's :class:`Budget`) is reached;
* ``samples``: ``max_samples`` samples have been drawn;
* ``nodes``: the trees hold ``max_nodes`` vertices (the memory guard).

A run that stops for a budget with a path returns it (``status = "budget"``); without one it fails with
:class:`~planner.errors.NoPathError` whose message names the budget (:meth:`Termination.failure`).
"""

from __future__ import annotations

import time

from planner.sampling.settings import SamplingSettings

__all__ = ["Termination"]


class Termination:
    """Counters of one run and the stop rule above."""

    def __init__(self, settings: SamplingSettings, time_limit_s: float, t0: float | None = None):
        self.settings = settings
        self.time_limit_s = float(time_limit_s)
        self.t0 = time.perf_counter() if t0 is None else t0
        self.deadline = self.t0 + self.time_limit_s
        self.samples = 0
        self.nodes = 0
        self.first_path_sample: int | None = None
        self.first_path_nodes: int | None = None
        self.first_path_time_s: float | None = None
        self.reason: str | None = None

    def path_found(self) -> None:
        """Record the first path (later calls do nothing)."""
        if self.first_path_sample is None:
            self.first_path_sample = self.samples
            self.first_path_nodes = self.nodes
            self.first_path_time_s = time.perf_counter() - self.t0

    @property
    def has_path(self) -> bool:
        return self.first_path_sample is not None

    def stop(self) -> bool:
        """True when the run must end; :attr:`reason` then says why."""
        s = self.settings
        if self.first_path_sample is not None:
            if s.extra_counts == "samples":
                spent = self.samples - self.first_path_sample
            else:
                spent = self.nodes - self.first_path_nodes
            if spent >= s.extra_after_first:
                self.reason = "converged"
                return True
        if time.perf_counter() >= self.deadline:
            self.reason = "time"
        elif self.samples >= s.max_samples:
            self.reason = "samples"
        elif self.nodes >= s.max_nodes:
            self.reason = "nodes"
        return self.reason is not None

    def failure(self) -> str:
        """The message of a run that ended without a path."""
        s = self.settings
        what = {"time": f"the time limit of {self.time_limit_s:g} s was reached",
                "samples": f"the sample budget of {s.max_samples} samples ran out",
                "nodes": f"the node budget of {s.max_nodes} tree nodes was reached"}
        return f"no path found: {what.get(self.reason, 'the search ended')} ({self.samples} samples, " \
               f"{self.nodes} tree nodes)"
