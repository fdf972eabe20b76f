"""Vehicles meeting in the air: collisions and losses of separation, for all vehicles at once.

Every physics step the swarm hands this monitor the positions (ENU metres, one row per vehicle) and
the rows that count (airborne, not crashed). Two tests, as numpy expressions over candidate pairs:

* **collision**: 3D distance below the sum of the two radii (0.5 m each by default);
* **loss of separation (near miss)**: horizontal distance below ``horizontal_m`` (10 m) *and*
  vertical distance below ``vertical_m`` (5 m), the minima of the airspace issue.

Candidate pairs (a Verlet list): a k-d tree (``scipy.spatial.cKDTree``) over all positions with the
height scaled so that the separation cylinder plus a ``skin`` of 2 m on every axis fits in a cube,
``query_pairs`` with the max-norm. The list is rebuilt only when two vehicles may have moved more
than the skin relative to each other on some axis (the spread of the displacements since the last
build exceeds it), so no pair can come within the minima unseen in between; each step then costs
one compiled pass over the candidates (numba: no Python loop over pairs, and no O(n^2) array: the
candidates grow with the local density, not with the square of the swarm).

An encounter is one pair from the step its separation is lost to the step it is regained: one
:class:`Encounter` with the closest horizontal, vertical and 3D distances seen (kept in arrays and
written into the record when it ends or is read). A collision is an encounter whose kind becomes
``"collision"``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

__all__ = ["Encounter", "ProximityMonitor"]

_SKIN_M = 2.0


@dataclass
class Encounter:
    """One loss of separation between vehicle rows ``a < b``: start time (simulated s), the closest
    distances seen (metres), and whether it became a collision."""

    t_s: float
    a: int
    b: int
    min_horizontal_m: float
    min_vertical_m: float
    min_3d_m: float
    kind: str = "near-miss"

    def to_dict(self, sysids) -> dict:
        d = asdict(self)
        d["vehicles"] = [int(sysids[self.a]), int(sysids[self.b])]
        del d["a"], d["b"]
        return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in d.items()}


@njit(cache=True)
def _scan(pos, a, b, h2, v2, touch2, mask, active, was_hit, min2, near, hit) -> int:
    """The exact tests over every candidate pair, in one compiled pass: fills ``near`` and ``hit``,
    keeps the closest squared distances (horizontal, 3D, vertical) of continuing encounters in
    ``min2`` and starts those of new ones; returns 1 if an encounter began or ended, 2 if a pair
    newly touches, 3 for both, 0 for neither."""
    flags = 0
    for k in range(a.shape[0]):
        i, j = a[k], b[k]
        dx, dy, dz = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
        dh2, dv2 = dx * dx + dy * dy, dz * dz
        d32 = dh2 + dv2
        nr = dh2 < h2 and dv2 < v2 and mask[i] and mask[j]
        ht = nr and d32 < touch2[k]
        near[k], hit[k] = nr, ht
        if nr != active[k]:
            flags |= 1
        if ht and not was_hit[k]:
            flags |= 2
        if nr and active[k]:
            min2[k, 0] = min(min2[k, 0], dh2)
            min2[k, 1] = min(min2[k, 1], d32)
            min2[k, 2] = min(min2[k, 2], dv2)
        elif nr:
            min2[k, 0], min2[k, 1], min2[k, 2] = dh2, d32, dv2
    return flags


class ProximityMonitor:
    """Separation minima (metres) and one radius per vehicle row; :meth:`step` once per tick. Two
    radii must fit within both minima (a collision is always also a loss of separation)."""

    def __init__(self, n: int, radius_m: float = 0.5, horizontal_m: float = 10.0, vertical_m: float = 5.0) -> None:
        if not (horizontal_m > 0 and vertical_m > 0 and 0 <= 2 * radius_m <= min(horizontal_m, vertical_m)):
            raise ValueError("separation minima must be > 0 m and hold two vehicle radii")
        self.n = n
        self.radius = np.full(n, float(radius_m))
        self.horizontal_m = float(horizontal_m)
        self.vertical_m = float(vertical_m)
        # the cube of half-side ``_reach`` in the z-scaled frame holds the cylinder plus the skin
        self._reach = self.horizontal_m + _SKIN_M
        self._zscale = self._reach / (self.vertical_m + _SKIN_M)
        self.encounters: list[Encounter] = []
        self._h2, self._v2 = self.horizontal_m ** 2, self.vertical_m ** 2
        self._built_at: np.ndarray | None = None  # positions at the last build of the candidate list
        self._a = self._b = np.zeros(0, dtype=np.intp)  # candidate pairs, a < b
        self._touch2 = np.zeros(0)                # per candidate: the squared sum of the two radii
        self._active = np.zeros(0, dtype=bool)    # per candidate: in an encounter now
        self._rec = np.zeros(0, dtype=np.intp)    # its index in ``encounters``
        self._min2 = np.zeros((0, 3))             # closest horizontal, 3D, vertical so far, squared
        self._hit = np.zeros(0, dtype=bool)       # the encounter is a collision

    def step(self, t_s: float, pos: np.ndarray, mask: np.ndarray) -> tuple[list[Encounter], list[Encounter]]:
        """Check the rows in ``mask`` at positions ``pos`` (n, 3); returns the encounters that began
        this step and the collisions that happened this step (each pair once)."""
        if self._built_at is None or self._moved_apart(pos):
            self._rebuild(pos)
        if not len(self._a):
            return [], []
        near = np.empty(len(self._a), dtype=np.bool_)
        hit = np.empty(len(self._a), dtype=np.bool_)
        flags = _scan(pos, self._a, self._b, self._h2, self._v2, self._touch2, mask, self._active, self._hit,
                      self._min2, near, hit)
        if not flags:  # nothing began, ended or touched: the kernel updated the closest distances
            self._active = near
            return [], []
        active = self._active
        for k in np.flatnonzero(active & ~near).tolist():  # separation regained: final distances
            self._write(k)
            self._hit[k] = False
        began = []
        for k in np.flatnonzero(near & ~active).tolist():
            self._rec[k] = len(self.encounters)
            h, d3, v = (math.sqrt(float(x)) for x in self._min2[k])
            e = Encounter(round(t_s, 3), int(self._a[k]), int(self._b[k]), h, v, d3)
            self.encounters.append(e)
            began.append(e)
        collided = []
        for k in np.flatnonzero(hit & ~self._hit).tolist():
            self._hit[k] = True
            e = self.encounters[self._rec[k]]
            e.kind = "collision"
            collided.append(e)
        self._active = near
        return began, collided

    def _moved_apart(self, pos: np.ndarray) -> bool:
        """Whether two vehicles may have moved more than the skin relative to each other (per axis)
        since the last build: the spread of the displacements, not their size, so a swarm moving
        together (a formation, a shared wind) needs no rebuild."""
        if len(pos) < 2:
            return False
        return bool((np.ptp(pos - self._built_at, axis=0) > _SKIN_M).any())

    def _rebuild(self, pos: np.ndarray) -> None:
        """New candidate pairs; the state of the pairs in an encounter carries over."""
        scaled = pos.copy()
        scaled[:, 2] *= self._zscale
        pairs = cKDTree(scaled).query_pairs(self._reach, p=np.inf, output_type="ndarray")
        pairs = pairs.reshape(-1, 2).astype(np.intp)  # query_pairs gives i < j
        keys = pairs[:, 0] * self.n + pairs[:, 1]
        order = np.argsort(keys)
        keys, pairs = keys[order], pairs[order]
        m = len(keys)
        active, hit, rec = np.zeros(m, dtype=bool), np.zeros(m, dtype=bool), np.zeros(m, dtype=np.intp)
        mins = np.full((m, 3), np.inf)
        old = np.flatnonzero(self._active)
        if len(old):  # an encounter is within the reach, so its pair is among the new candidates
            at = np.searchsorted(keys, self._a[old] * self.n + self._b[old])
            active[at], hit[at], rec[at] = True, self._hit[old], self._rec[old]
            mins[at] = self._min2[old]
        self._a, self._b = pairs[:, 0], pairs[:, 1]
        self._touch2 = (self.radius[self._a] + self.radius[self._b]) ** 2
        self._active, self._hit, self._rec = active, hit, rec
        self._min2 = mins
        self._built_at = pos.copy()

    def _write(self, k: int) -> None:
        e = self.encounters[self._rec[k]]
        h, d3, v = (math.sqrt(float(x)) for x in self._min2[k])
        e.min_horizontal_m, e.min_vertical_m, e.min_3d_m = h, v, d3

    def records(self) -> list[Encounter]:
        """Every encounter so far, oldest first, with its closest distances up to now."""
        for k in np.flatnonzero(self._active).tolist():
            self._write(k)
        return self.encounters

    @property
    def near_misses(self) -> int:
        return sum(1 for e in self.encounters if e.kind == "near-miss")

    @property
    def collisions(self) -> int:
        return sum(1 for e in self.encounters if e.kind == "collision")
