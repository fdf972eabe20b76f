"""The real simulator for the missions tests: a swarm on free UDP ports of 127.0.0.1.

Ports come from a random base that was free a moment ago (retried if taken meanwhile), never PX4's
defaults, because other helpers' tests run on this machine at the same time. Our client listens
(``udpin``) on the vehicle's API remote port, as a MAVSDK program listens on 14540.
"""

from __future__ import annotations

import os
import random
import time

from sim import Swarm, SwarmConfig
from sim.errors import SimConfigError
from sim.process import ports_free

_rng = random.Random(os.getpid() ^ int(time.time() * 1000) ^ 0x6D15)

#: Enough storage for the 1,000-item tests (the simulator's default is 500 per plan type).
MAX_ITEMS = 2000




def open_swarm(vehicles: int = 1, **options) -> Swarm:
    """A started swarm on free ports: remotes at base..base+10, GCS links from base+20, API after."""
    params = {"MIS_MAX_ITEMS": MAX_ITEMS, **options.pop("params", {})}
    for _ in range(50):
        base = _rng.randrange(21000, 59000 - 2 * vehicles, 10)
        ports = list(range(base, base + 20 + 2 * vehicles))
        if not ports_free(ports):
            continue
        cfg = SwarmConfig(vehicles=vehicles, gcs_remote_port=base, api_remote_base=base + 1,
                          gcs_port_base=base + 20, api_port_base=base + 20 + vehicles, params=params,
                          **{"speedup": 50.0, **options})
        try:
            return Swarm(cfg).start()
        except SimConfigError:
            continue
    raise RuntimeError("no free UDP port range found")


def api_url(swarm: Swarm, i: int = 0, scheme: str = "udpin:") -> str:
    """Where vehicle ``i``'s API link sends: ``udpin:127.0.0.1:PORT`` (``udpin://`` for MAVSDK)."""
    return f"{scheme}127.0.0.1:{swarm.ports(i)['api_remote']}"
