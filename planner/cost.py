"""The energy cost of a flight path (thesis 6.3, equation 5.3, with the turn definition of 5.2.5).

One :class:`EnergyCost` is shared by every planner (search and pruning), the fleet schedulers (leg
durations and battery) and the simulator's battery, so that planned and flown energy agree.

Units: positions are ENU metres; a cost is in *level-metre equivalents*: the energy of flying one metre
in level cruise is ``w_length`` (1.0 by default), so a cost of 1500 is the energy of 1.5 km of level
flight. To get joules multiply by the vehicle's level-cruise energy per metre (J/m), which the
simulator owns.

The cost of a path ``p0, p1, ..., pn`` (segments ``s_i = p_i -> p_{i+1}``) is::

    sum_i  w_length * |s_i|                     (3D length, metres)
         + w_climb  * max(dz_i, 0)              (metres gained)
         + w_descent * max(-dz_i, 0)            (metres lost)
    + sum_turns w_turn * theta_rad              (heading changes above the threshold)

Choices (the thesis leaves the weights to "the drone"):

* Defaults are for a ~2 kg multirotor cruising at 10 m/s (level flight about 18 J/m). Climbing at
  3 m/s adds m*g*v_z/eta ~ 100 W for 1/3 s per metre: about 2 level-metres per metre climbed on top of
  the metre of length, hence ``w_climb = 2.0``. Descending is slower than cruising but does not lift
  the mass, so it costs less: ``w_descent = 0.5``. Braking and re-accelerating for a sharp turn costs
  about twice the kinetic energy (~200 J, ~10 level-metres for a reversal), roughly 3 level-metres per
  radian; we take ``w_turn = 2.0`` per radian so that a 90 degree turn costs ~3.1 m.
* ``w_climb`` and ``w_descent`` are *extra* costs on top of the 3D length (thesis: ``l(s) w1 + dh(s) w2``
  with ``dh`` split by sign, because a drone spends more climbing than descending).
* A turn is a heading change of more than ``turn_threshold_deg`` between consecutive non-degenerate
  segments (thesis 5.2.5: 10 degrees). A turn pays for its whole angle; smaller changes cost nothing
  (thesis 6.3: "ignore minor changes in direction"). Segments shorter than ``1e-9`` m are skipped when
  measuring headings.
* ``move_cost`` is a positively homogeneous convex function of the displacement, so it obeys the
  triangle inequality: a straight line never costs more than a detour, which makes
  ``move_cost(goal - p)`` an admissible and consistent A* heuristic, and makes shortcut pruning sound.

Example:

>>> c = EnergyCost(w_length=1.0, w_climb=2.0, w_descent=0.5, w_turn=0.0)
>>> pc = c.path_cost([[0, 0, 0], [0, 0, 10], [30, 40, 10], [30, 40, 0]])
>>> (pc.length, pc.climb, pc.descent, pc.turns, pc.cost)
(70.0, 10.0, 10.0, 2, 95.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EnergyCost", "PathCost", "LENGTH_ONLY", "turn_angles_deg"]

_EPS_LEN = 1e-9


@dataclass(frozen=True)
class PathCost:
    """The figures of one path: ``cost`` (level-metre equivalents), ``length`` (3D, metres), ``climb`` and
    ``descent`` (metres gained and lost), ``turns`` (count above the threshold) and ``turn_deg`` (sum of
    those turns' angles, degrees)."""

    cost: float
    length: float
    climb: float
    descent: float
    turns: int
    turn_deg: float = 0.0


def turn_angles_deg(path: np.ndarray) -> np.ndarray:
    """Heading changes (degrees, in [0, 180]) at the interior vertices of an (n, 3) path.

    Zero-length segments are dropped first, so a repeated point is not a turn.
    """
    p = np.asarray(path, dtype=float).reshape(-1, 3)
    d = np.diff(p, axis=0)
    n = np.linalg.norm(d, axis=1)
    d, n = d[n > _EPS_LEN], n[n > _EPS_LEN]
    if len(d) < 2:
        return np.zeros(0)
    u = d / n[:, None]
    cos = np.clip(np.einsum("ij,ij->i", u[:-1], u[1:]), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


@dataclass(frozen=True)
class EnergyCost:
    """Weights of the energy model (see the module docstring for units and defaults).

    ``w_length``: cost per metre of 3D path. ``w_climb`` / ``w_descent``: extra cost per metre of
    altitude gained / lost. ``w_turn``: cost per radian of a heading change above
    ``turn_threshold_deg`` (degrees). All weights must be finite and >= 0, and ``w_length`` > 0.
    """

    w_length: float = 1.0
    w_climb: float = 2.0
    w_descent: float = 0.5
    w_turn: float = 2.0
    turn_threshold_deg: float = 10.0

    def __post_init__(self) -> None:
        for name in ("w_length", "w_climb", "w_descent", "w_turn", "turn_threshold_deg"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"EnergyCost.{name} must be a finite number >= 0, got {v!r}")
        if self.w_length <= 0:
            raise ValueError(f"EnergyCost.w_length must be > 0, got {self.w_length!r}")
        if self.turn_threshold_deg >= 180:
            raise ValueError(f"EnergyCost.turn_threshold_deg must be < 180, got {self.turn_threshold_deg!r}")

    @property
    def has_turn_cost(self) -> bool:
        """True when the cost of a move depends on the previous one (the search must track headings)."""
        return self.w_turn > 0

    def move_cost(self, deltas: np.ndarray) -> np.ndarray:
        """Cost of straight moves, turns excluded: (m, 3) displacements in metres -> (m,) costs.

        A single (3,) displacement gives a 0-d array; ``float(...)`` it.
        """
        d = np.asarray(deltas, dtype=float)
        dz = d[..., 2]
        return (self.w_length * np.sqrt(np.einsum("...i,...i->...", d, d))
                + self.w_climb * np.maximum(dz, 0.0) + self.w_descent * np.maximum(-dz, 0.0))

    def turn_cost(self, angle_deg: float) -> float:
        """Penalty of one heading change of ``angle_deg`` degrees: 0 at or under the threshold."""
        if angle_deg <= self.turn_threshold_deg:
            return 0.0
        return self.w_turn * math.radians(angle_deg)

    def turn_costs(self, angles_deg: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`turn_cost`."""
        a = np.asarray(angles_deg, dtype=float)
        return np.where(a > self.turn_threshold_deg, self.w_turn * np.radians(a), 0.0)

    def is_turn(self, angle_deg: float) -> bool:
        """Whether a heading change counts as a turn (thesis 5.2.5)."""
        return angle_deg > self.turn_threshold_deg

    def path_cost(self, path: np.ndarray) -> PathCost:
        """Cost, length, climb, descent and turns of an (n, 3) ENU path (metres); n < 2 costs 0."""
        p = np.asarray(path, dtype=float).reshape(-1, 3)
        if len(p) < 2:
            return PathCost(0.0, 0.0, 0.0, 0.0, 0, 0.0)
        d = np.diff(p, axis=0)
        length = float(np.linalg.norm(d, axis=1).sum())
        climb = float(np.maximum(d[:, 2], 0.0).sum())
        descent = float(np.maximum(-d[:, 2], 0.0).sum())
        angles = turn_angles_deg(p)
        is_turn = angles > self.turn_threshold_deg
        cost = float(self.move_cost(d).sum() + self.turn_costs(angles).sum())
        return PathCost(cost, length, climb, descent, int(is_turn.sum()), float(angles[is_turn].sum()))

    def cost(self, path: np.ndarray) -> float:
        """Just the cost of :meth:`path_cost`."""
        return self.path_cost(path).cost

    def heuristic(self, points: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Admissible, consistent lower bound of the cost from ``points`` (m, 3) to ``goal`` (3,)."""
        return self.move_cost(np.asarray(goal, dtype=float) - np.asarray(points, dtype=float))

    def to_dict(self) -> dict[str, float]:
        return {"w_length": self.w_length, "w_climb": self.w_climb, "w_descent": self.w_descent,
                "w_turn": self.w_turn, "turn_threshold_deg": self.turn_threshold_deg}


#: Path length only (the thesis' experiments and OMPL's path-length objective).
LENGTH_ONLY = EnergyCost(w_length=1.0, w_climb=0.0, w_descent=0.0, w_turn=0.0)
