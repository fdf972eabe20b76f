"""Free UDP ports on 127.0.0.1, for swarms started by tests, benchmarks and the demo."""

from __future__ import annotations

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


def free_udp_base(count: int, start: int = 20000, stop: int = 60000) -> int:
    """A port number p such that UDP ports p .. p + count - 1 on 127.0.0.1 are free right now."""
    p = start
    while p + count < stop:
        if ports_free(list(range(p, p + count))):
            return p
        p += count + 7
    raise RuntimeError(f"no {count} consecutive free UDP ports between {start} and {stop}")
