"""Seeded generators of the benchmark environments: the thesis' (6.2) and harder families it lacks.

Every generator is deterministic for a given ``seed`` (numpy ``default_rng``) and returns an
:class:`Environment`: a :class:`~planner.world.World` plus the start and goal (ENU metres).

* :func:`thesis_boxes`: ``n`` non-overlapping boxes in ``size x size x 100`` m, base sides integers in
  [5, 20], heights integers in [1, 80] (or one of five distinct heights with ``five_heights``), bases on
  the floor, start and goal at opposite base corners at 10 m. The thesis places a box by drawing a
  corner and redrawing until it does not overlap; we do the same, and keep boxes 5 m away from start and
  goal so that both stay free after inflation.
* :data:`TABLE7`: the (obstacles, size) pairs of thesis Table 7, read off its path lengths: 2000 at
  1500, 4000 at 3000, 6000 and 8000 at 4000, 10000 at 5500 metres.
* :func:`dense_city`: at least 30 % of the floor covered, half of the buildings taller than the 120 m
  ceiling (so they cannot be overflown), the rest 10-100 m.
* :func:`maze`: parallel walls up to the ceiling, each with one gap at alternating ends, which forces a
  serpentine detour several times the straight distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.geo import Origin
from planner.world import Bounds, Prism, World

__all__ = ["Environment", "thesis_boxes", "dense_city", "maze", "TABLE7", "THESIS_COUNTS", "ORIGIN"]

#: An arbitrary but fixed geodetic origin for the synthetic worlds.
ORIGIN = Origin(47.397742, 8.545594, 488.0)
THESIS_COUNTS = (100, 250, 400, 550, 700, 850, 1000)
TABLE7 = ((2000, 1500.0), (4000, 3000.0), (6000, 4000.0), (8000, 4000.0), (10000, 5500.0))
FIVE_HEIGHTS = (16, 32, 48, 64, 80)


@dataclass(frozen=True)
class Environment:
    """A benchmark case: its name, world, start and goal (ENU metres)."""

    name: str
    world: World
    start: tuple[float, float, float]
    goal: tuple[float, float, float]


class _Occupancy:
    """Uniform grid of placed rectangles for O(1) overlap tests while placing boxes."""

    def __init__(self, cell: float):
        self.cell = cell
        self.cells: dict[tuple[int, int], list[tuple[float, float, float, float]]] = {}

    def _keys(self, r):
        c = self.cell
        for i in range(int(r[0] // c), int(r[2] // c) + 1):
            for j in range(int(r[1] // c), int(r[3] // c) + 1):
                yield (i, j)

    def overlaps(self, r) -> bool:
        for k in self._keys(r):
            for q in self.cells.get(k, ()):
                if r[0] < q[2] and q[0] < r[2] and r[1] < q[3] and q[1] < r[3]:
                    return True
        return False

    def add(self, r) -> None:
        for k in self._keys(r):
            self.cells.setdefault(k, []).append(r)


def _place(rng, n, size, side_lo, side_hi, heights, keep_free, gap=0.0, max_tries=200):
    occ = _Occupancy(cell=max(2.0 * side_hi, 10.0))
    for p in keep_free:
        occ.add((p[0] - 5.0, p[1] - 5.0, p[0] + 5.0, p[1] + 5.0))
    boxes = []
    for idx in range(n):
        w, d = rng.integers(side_lo, side_hi + 1, size=2)
        h = heights(rng)
        for _ in range(max_tries):
            x, y = rng.uniform(0, size - w), rng.uniform(0, size - d)
            x, y = float(np.floor(x)), float(np.floor(y))
            r = (x, y, x + float(w), y + float(d))
            if not occ.overlaps((r[0] - gap, r[1] - gap, r[2] + gap, r[3] + gap)):
                occ.add(r)
                boxes.append(Prism.box(r[0], r[1], 0.0, r[2], r[3], float(h), id=f"b{idx}"))
                break
    return tuple(boxes)


def thesis_boxes(n: int, size: float = 1500.0, seed: int = 0, five_heights: bool = False,
                 height: float = 100.0) -> Environment:
    """The random environments of thesis 6.2 (see the module docstring)."""
    rng = np.random.default_rng(seed)
    start, goal = (0.0, 0.0, 10.0), (float(size), float(size), 10.0)
    if five_heights:
        def heights(r):
            return int(r.choice(FIVE_HEIGHTS))
    else:
        def heights(r):
            return int(r.integers(1, 81))
    boxes = _place(rng, n, size, 5, 20, heights, (start, goal))
    world = World(ORIGIN, Bounds(0.0, 0.0, 0.0, float(size), float(size), float(height)), boxes)
    tag = "-5h" if five_heights else ""
    return Environment(f"thesis-{n}{tag}-{int(size)}", world, start, goal)


def dense_city(size: float = 600.0, coverage: float = 0.32, seed: int = 0, ceiling: float = 120.0) -> Environment:
    """Blocks covering ``coverage`` of the floor, half of them taller than the ceiling."""
    rng = np.random.default_rng(seed)
    start, goal = (2.0, 2.0, 10.0), (size - 2.0, size - 2.0, 10.0)
    mean_area = 17.5 ** 2
    n = int(coverage * size * size / mean_area * 1.02)

    def heights(r):
        return float(ceiling + 30.0) if r.random() < 0.5 else float(r.integers(10, 101))

    boxes = _place(rng, n, size, 10, 25, heights, (start, goal), gap=4.0, max_tries=400)
    clipped = tuple(Prism.box(*b.bbox[:5], min(b.zmax, ceiling), id=b.id) for b in boxes)
    world = World(ORIGIN, Bounds(0.0, 0.0, 0.0, size, size, ceiling), clipped)
    return Environment(f"dense-{int(size)}", world, start, goal)


def maze(size: float = 800.0, walls: int = 4, gap: float = 30.0, thickness: float = 4.0,
         ceiling: float = 100.0, seed: int = 0, clutter: int = 60) -> Environment:
    """Walls across the world up to the ceiling, one gap each at alternating ends, plus clutter boxes."""
    rng = np.random.default_rng(seed)
    prisms = []
    spacing = size / (walls + 1)
    for w in range(walls):
        y = spacing * (w + 1)
        if w % 2 == 0:
            prisms.append(Prism.box(0.0, y, 0.0, size - gap, y + thickness, ceiling, id=f"wall{w}"))
        else:
            prisms.append(Prism.box(gap, y, 0.0, size, y + thickness, ceiling, id=f"wall{w}"))
    start, goal = (size / 2, 5.0, 10.0), (size / 2, size - 5.0, 10.0)
    occ = _Occupancy(cell=50.0)
    for p in prisms:
        x0, y0, _, x1, y1, _ = p.bbox
        occ.add((x0 - 6, y0 - 6, x1 + 6, y1 + 6))
    for p in (start, goal):
        occ.add((p[0] - 8, p[1] - 8, p[0] + 8, p[1] + 8))
    for i in range(clutter):
        w, d = rng.integers(5, 21, size=2)
        x, y = float(np.floor(rng.uniform(0, size - w))), float(np.floor(rng.uniform(0, size - d)))
        r = (x, y, x + float(w), y + float(d))
        if not occ.overlaps(r):
            occ.add(r)
            prisms.append(Prism.box(r[0], r[1], 0.0, r[2], r[3], float(rng.integers(1, 81)), id=f"c{i}"))
    world = World(ORIGIN, Bounds(0.0, 0.0, 0.0, size, size, ceiling), tuple(prisms))
    return Environment(f"maze-{walls}", world, start, goal)
