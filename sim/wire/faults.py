"""Fault switches: what goes wrong on a link and on a vehicle, settable at start and at run time.

Link faults act on UDP datagrams, both ways, in **simulated** time (so a scenario replays the same at
any ``--speedup``):

* ``loss``: probability a datagram is dropped;
* ``delay_s``: fixed one-way latency added to every datagram, plus ``jitter_s`` uniform on top;
* ``duplicate``: probability a datagram is delivered twice;
* ``reorder``: probability a datagram is held back and delivered after the next one;
* ``outages``: ``[(start_s, end_s), ...]`` windows of simulated time in which nothing passes.

Vehicle faults:

* ``battery_failure``: the cell collapses; the remaining energy drops to the emergency threshold
  (the low-battery failsafe lands the vehicle; at zero energy the motors stop);
* ``motor_failure``: thrust is lost, the vehicle falls and crashes (it "comes down");
* ``gps_loss``: no fix (GPS_RAW_INT fix 0, SYS_STATUS GPS unhealthy, no GLOBAL_POSITION_INT); in the air
  the vehicle lands where it is (PX4's position-loss failsafe), on the ground it refuses to arm;
* ``remote_id_failure``: the Remote ID broadcast module fails (its OPEN_DRONE_ID_ARM_STATUS says
  PRE_ARM_FAIL_GENERIC); the autopilot's arming check refuses as PX4 (``COM_ARM_ODID`` 2) or ArduPilot
  (``DID_OPTIONS`` bit 0) would. Its state is the vehicle's Remote ID's (:mod:`sim.vehicle.remote_id`), not a
  field of :class:`VehicleFaults`.

Random draws come from one ``random.Random`` per link, seeded from the swarm seed, so a run is
reproducible for a given seed and traffic.
"""

from __future__ import annotations

import heapq
import math
import random
from dataclasses import dataclass, field, fields

from sim.errors import SimConfigError

__all__ = ["LinkFaults", "VehicleFaults", "FaultyPipe"]


def _check_probability(name: str, v: float) -> float:
    v = float(v)
    if not 0.0 <= v <= 1.0:
        raise SimConfigError(f"fault {name} must be a probability in [0, 1], got {v}")
    return v


@dataclass
class LinkFaults:
    """Faults of one link (see the module docstring); all off by default."""

    loss: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    outages: list[tuple[float, float]] = field(default_factory=list)

    def update(self, **changes) -> None:
        """Change some fields, validated; unknown names raise :class:`SimConfigError`."""
        names = {f.name for f in fields(self)}
        for k, v in changes.items():
            if k not in names:
                raise SimConfigError(f"unknown link fault {k!r} (known: {', '.join(sorted(names))})")
            if k in ("loss", "duplicate", "reorder"):
                v = _check_probability(k, v)
            elif k in ("delay_s", "jitter_s"):
                v = float(v)
                if not 0 <= v < math.inf:
                    raise SimConfigError(f"fault {k} must be a finite number >= 0 seconds, got {v}")
            elif k == "outages":
                v = [(float(a), float(b)) for a, b in v]
                if any(math.isnan(a) or math.isnan(b) or b < a for a, b in v):
                    raise SimConfigError(f"an outage window must end after it starts: {v}")
            setattr(self, k, v)

    def in_outage(self, t_s: float) -> bool:
        return any(a <= t_s < b for a, b in self.outages)

    @property
    def active(self) -> bool:
        return bool(self.loss or self.delay_s or self.jitter_s or self.duplicate or self.reorder
                    or self.outages)

    def to_dict(self) -> dict:
        return {"loss": self.loss, "delay_s": self.delay_s, "jitter_s": self.jitter_s,
                "duplicate": self.duplicate, "reorder": self.reorder,
                "outages": [list(w) for w in self.outages]}


@dataclass
class VehicleFaults:
    """Faults of one vehicle (see the module docstring)."""

    battery_failure: bool = False
    motor_failure: bool = False
    gps_loss: bool = False

    def to_dict(self) -> dict:
        return {"battery_failure": self.battery_failure, "motor_failure": self.motor_failure,
                "gps_loss": self.gps_loss}


class FaultyPipe:
    """One direction of a link: datagrams in, datagrams out when (and if) the faults let them through."""

    def __init__(self, faults: LinkFaults, rng: random.Random) -> None:
        self.faults = faults
        self.rng = rng
        self._queue: list[tuple[float, int, object]] = []
        self._held: dict = {}  # stream key -> (time held, item): reordering is within one stream
        self._n = 0
        self.dropped = 0

    def push(self, t_s: float, item, key=None) -> None:
        """Offer ``item`` at ``t_s``; ``key`` names its stream (destination), the unit of reordering."""
        f = self.faults
        if not f.active:
            self._emit(t_s, item)
            return
        if f.in_outage(t_s) or (f.loss and self.rng.random() < f.loss):
            self.dropped += 1
            return
        copies = 2 if f.duplicate and self.rng.random() < f.duplicate else 1
        release = t_s + f.delay_s + (self.rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        if f.reorder and key not in self._held and self.rng.random() < f.reorder:
            self._held[key] = (t_s, item)
            return
        for _ in range(copies):
            self._emit(release, item)
        if key in self._held:
            _, held = self._held.pop(key)
            self._emit(release, held)

    def _emit(self, release_s: float, item) -> None:
        self._n += 1
        heapq.heappush(self._queue, (release_s, self._n, item))

    @property
    def pending(self) -> bool:
        """Something is still in flight (delayed or held back)."""
        return bool(self._queue) or bool(self._held)

    def due(self, t_s: float) -> list:
        """Items whose release time has come, in release order. Items released in an outage are lost."""
        out = []
        q = self._queue
        while q and q[0][0] <= t_s:
            _, _, item = heapq.heappop(q)
            if self.faults.outages and self.faults.in_outage(t_s):
                self.dropped += 1
                continue
            out.append(item)
        return out

    def flush_held(self, t_s: float, max_hold_s: float = 0.1) -> None:
        """A held-back datagram with nothing after it is released after ``max_hold_s`` anyway."""
        for key, (held_at, held) in list(self._held.items()):
            if t_s - held_at >= max_hold_s:
                del self._held[key]
                self._emit(t_s + self.faults.delay_s, held)
