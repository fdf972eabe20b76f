"""The batteries of every vehicle (:class:`BatteryArray`), drained by the planner's :class:`~planner.cost.EnergyCost`.

Energy per step, joules::

    SIM_J_PER_M * (EnergyCost.move_cost(air displacement) + turn costs)    (the cost of moving)
  + SIM_HOVER_W * dt                                                       (the cost of staying up)

so ``planned = SIM_J_PER_M * EnergyCost.path_cost(path).cost + SIM_HOVER_W * duration`` is what a flight
along ``path`` drains (up to the corners the controller cuts). The displacement is air-relative: a
headwind costs more.

Turns: the cost charges a turn when the direction of travel (3D, as in ``turn_angles_deg``) has
moved more than ``turn_threshold_deg`` away from the direction of the last turn; it charges the whole
angle and takes the new direction as the reference. A sharp turn at a waypoint thus pays about its
full angle in threshold-sized pieces (``turn_cost`` is linear above the threshold), and a slow drift
below the threshold pays nothing until it adds up to one.

Capacity: ``BAT_N_CELLS * 3.7 V * BAT1_CAPACITY mAh`` (4S 5000 mAh: 266 kJ, about 25 minutes at
180 W). Voltage is linear in charge, 3.5 V (empty) to 4.2 V (full) per cell. Recharge: ``SIM_CHARGE_W``
while landed and disarmed on a charging station.
"""

from __future__ import annotations

import numpy as np

from planner.cost import EnergyCost

__all__ = ["BatteryArray", "capacity_j"]

_MIN_MOVE_M = 1e-3


def capacity_j(n_cells: float, capacity_mah: float) -> float:
    """Stored energy of a pack, joules (3.7 V nominal per cell)."""
    return float(n_cells) * 3.7 * float(capacity_mah) * 3.6


class BatteryArray:
    """Energy state of ``n`` batteries plus the split of what was used (move, turn, hover), joules."""

    def __init__(self, n: int, capacity: np.ndarray, cost: EnergyCost | None = None) -> None:
        self.cost = cost or EnergyCost()
        self.capacity = np.asarray(capacity, dtype=float).reshape(n).copy()
        self.energy = self.capacity.copy()
        self.j_per_m = np.full(n, 6.0)
        self.hover_w = np.full(n, 150.0)
        self.charge_w = np.full(n, 500.0)
        self.n_cells = np.full(n, 4.0)
        self.low_thr = np.full(n, 0.15)
        self.crit_thr = np.full(n, 0.07)
        self.emergency_thr = np.full(n, 0.05)
        self.move_j = np.zeros(n)
        self.turn_j = np.zeros(n)
        self.hover_j = np.zeros(n)
        self.charged_j = np.zeros(n)
        self.distance_m = np.zeros(n)
        self._ref_dir = np.full((n, 3), np.nan)

    @property
    def fraction(self) -> np.ndarray:
        """Remaining charge, 0..1."""
        return np.clip(self.energy / self.capacity, 0.0, 1.0)

    def voltage(self) -> np.ndarray:
        """Pack voltage, volts."""
        return self.n_cells * (3.5 + 0.7 * self.fraction)

    def drain(self, air_disp: np.ndarray, airborne: np.ndarray, dt: float) -> None:
        """Charge one step: ``air_disp`` (n, 3) metres, ``airborne`` (n,) bool, ``dt`` seconds."""
        if not airborne.any():
            self._ref_dir[:] = np.nan
            return
        move = self.cost.move_cost(air_disp) * airborne
        length = np.sqrt(np.einsum("ij,ij->i", air_disp, air_disp))
        moving = airborne & (length > _MIN_MOVE_M)
        turn = np.zeros_like(move)
        if moving.any():
            u = np.zeros_like(air_disp)
            u[moving] = air_disp[moving] / length[moving, None]
            ref = self._ref_dir
            fresh = moving & np.isnan(ref[:, 0])
            ref[fresh] = u[fresh]
            cos = np.clip(np.einsum("ij,ij->i", np.nan_to_num(ref), u), -1.0, 1.0)
            angle = np.degrees(np.arccos(cos))
            turned = moving & ~fresh & (angle > self.cost.turn_threshold_deg)
            if turned.any():
                turn[turned] = self.cost.turn_costs(angle[turned])
                ref[turned] = u[turned]
        self._ref_dir[~airborne] = np.nan
        move_j = move * self.j_per_m
        turn_j = turn * self.j_per_m
        hover_j = self.hover_w * dt * airborne
        self.move_j += move_j
        self.turn_j += turn_j
        self.hover_j += hover_j
        self.distance_m += length * airborne
        self.energy = np.maximum(self.energy - move_j - turn_j - hover_j, 0.0)

    def recharge(self, charging: np.ndarray, dt: float) -> None:
        """Add ``charge_w * dt`` to the batteries in ``charging`` (n,) bool, up to capacity."""
        if charging.any():
            room = self.capacity - self.energy
            add = np.minimum(self.charge_w * dt, room) * charging
            self.energy += add
            self.charged_j += add

    def report(self, i: int) -> dict:
        """Energy figures of vehicle ``i``: joules, metres and the remaining fraction."""
        return {"capacity_j": float(self.capacity[i]), "energy_j": float(self.energy[i]),
                "fraction": float(self.fraction[i]), "move_j": float(self.move_j[i]),
                "turn_j": float(self.turn_j[i]), "hover_j": float(self.hover_j[i]),
                "used_j": float(self.move_j[i] + self.turn_j[i] + self.hover_j[i]),
                "charged_j": float(self.charged_j[i]), "air_distance_m": float(self.distance_m[i])}
