"""Free UDP ports on 127.0.0.1, for swarms started by tests, benchmarks and the demo."""

from __future__ import annotations

import random
import socket

__all__ = ["ports_free", "free_udp_base"]


def ports_free(ports: list[int], host: str = "127.0.0.1") -> bool:
    """Whether every UDP port in ``ports`` can be bound on ``host`` right now."""
    socks = []
    try:
        for p in ports:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            socks.append(s)
            s.bind((host, p))
        return True
    except OSError:
        return False
    finally:
        for s in socks:
            s.close()


def free_udp_base(count: int, start: int | None = None, stop: int = 32000) -> int:
    """A port number p such that UDP ports p .. p + count - 1 on 127.0.0.1 are free right now.

    Without ``start`` the search begins at a random port in 20000 .. ``stop``, wrapping round: two
    harnesses that look at once (two test workers, two CI jobs on one machine) would otherwise both
    find the same free block at 20000 and the second swarm could not bind it. ``stop`` stays below
    Linux's ephemeral range (32768 ..), where a client's socket could take a port between this check
    and the bind."""
    first = 20000
    if start is None:
        start = first + random.randrange(max(1, stop - first - count))
    step = count + 7
    for p in [*range(start, stop - count, step), *range(first, min(start, stop - count), step)]:
        if ports_free(list(range(p, p + count))):
            return p
    raise RuntimeError(f"no {count} consecutive free UDP ports between {first} and {stop}")
