"""The one place that imports Ray: an executor (``submit``, ``map``, ``share``) over Ray tasks.

``RayExecutor()`` starts Ray on this machine with all its cores (``ray.init()``), or joins a cluster
when given an address or when ``RAY_ADDRESS`` is set (Ray reads it). Functions are module-level
functions of our packages, run as Ray tasks; ``share(obj)`` puts an object (a leg source with its
world) in the object store once, and tasks given the handle receive the object. Each worker process
deserialises a shared object once and keeps it for the following tasks (the last two objects): the
50,000-building city's leg source with its planning context (120 MB) takes 0.8 s to put and 0.8 s for a
fresh worker to get (the driver loads it in 0.6 s; a fresh worker also pays its first ~34,000 page
faults). ``submit`` returns a :class:`concurrent.futures.Future`, so the libraries that take an
executor (for instance :func:`fleet.plan_legs`) wait on it without knowing Ray. Workers must import
our packages: locally they inherit ``PYTHONPATH`` and the installed package; on a remote cluster
install skyrelay on the nodes.

Each worker fixes glibc's mmap threshold at 64 MB on its first task (:func:`_tune_malloc`). A search
of the 50,000-building city's roadmap allocates arrays of a few MB (one float per vertex); glibc serves
those with fresh ``mmap`` pages, one page fault each, until a large block freed raises its (dynamic)
threshold, and on this machine's VM those faults are costly. Measured on 542 searches of that city in
a fresh worker: 4.8 s in the A* kernel, 0.49 s once the same worker was warm, 0.51 s in a fresh one with
the threshold fixed; the driver, warm from building the context, never paid it (so Ray with 1 CPU was
2.3x the serial CPU time per leg). The same numbers with ``MALLOC_MMAP_THRESHOLD_`` in the
environment; ``mallopt`` is used because it also reaches the workers of a cluster started elsewhere.

Choices: the local object store is capped at 512 MB (plenty for a 50,000-building world and its
planning context, about 120 MB pickled) instead of Ray's 30 % of memory, since the machine is shared;
the dashboard is off. :meth:`shutdown` (also on leaving a ``with`` block) disconnects, and stops Ray
when this executor started it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from typing import Any

import ray

__all__ = ["RayExecutor"]

_LOCAL_STORE_BYTES = 512 * 1024 * 1024
_KEEP = 2
_worker_cache: dict[str, Any] = {}


class _Shared:
    """A handle on an object in the store. The reference sits in a list so that Ray does not resolve
    it for every task: :func:`_call` resolves it once per worker process."""

    def __init__(self, ref: Any) -> None:
        self.refs = [ref]


def _resolve(arg: Any) -> Any:
    if not isinstance(arg, _Shared):
        return arg
    key = arg.refs[0].hex()
    if key not in _worker_cache:
        while len(_worker_cache) >= _KEEP:
            _worker_cache.pop(next(iter(_worker_cache)))
        _worker_cache[key] = ray.get(arg.refs[0])
    return _worker_cache[key]


_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters (malloc.h)
_tuned = False


def _tune_malloc() -> None:
    """Fix glibc's mmap and trim thresholds in this worker (module docstring); nothing elsewhere."""
    global _tuned
    if _tuned:
        return
    _tuned = True
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallopt(_M_MMAP_THRESHOLD, 64 << 20)
        libc.mallopt(_M_TRIM_THRESHOLD, 256 << 20)
    except (OSError, AttributeError):
        pass  # not glibc: its allocator has no such threshold to fix


@ray.remote
def _call(fn: Callable, *args: Any) -> Any:
    """The one Ray task: ``fn(*args)`` with shared handles replaced by their objects."""
    _tune_malloc()
    return fn(*(_resolve(a) for a in args))


class RayExecutor:
    """Ray tasks behind the ``concurrent.futures`` calls (module docstring)."""

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        self._owned = not ray.is_initialized()
        if self._owned:
            kw: dict[str, Any] = {"include_dashboard": False, "logging_level": logging.WARNING,
                                  "log_to_driver": False}
            if address or os.environ.get("RAY_ADDRESS"):
                ray.init(address=address, **kw)
            else:
                ray.init(num_cpus=num_cpus, object_store_memory=_LOCAL_STORE_BYTES, **kw)

    @property
    def workers(self) -> int:
        """CPUs of the cluster (what the tasks run on)."""
        return int(ray.cluster_resources().get("CPU", 0))

    def share(self, obj: Any) -> Any:
        return _Shared(ray.put(obj))

    def submit(self, fn: Callable, *args: Any) -> Future:
        return _call.remote(fn, *args).future()

    def map(self, fn: Callable, *iterables: Iterable[Any]) -> list[Any]:
        futures = [self.submit(fn, *args) for args in zip(*iterables, strict=True)]
        return [f.result() for f in futures]

    def shutdown(self) -> None:
        if self._owned and ray.is_initialized():
            ray.shutdown()

    def __enter__(self) -> RayExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()
