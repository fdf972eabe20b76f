"""The kinematics of every vehicle at once (:class:`KinematicArray`): numpy arrays, one row per vehicle.

The model, honestly simple: each vehicle is a point mass whose velocity follows a position controller.

* Frame: the swarm's local ENU frame in metres (x east, y north, z up); ``ground`` is each vehicle's
  ground height (its home altitude: the ground is taken flat at the altitude the vehicle booted at).
* Controller: toward ``target`` the desired horizontal speed is ``min(cruise, sqrt(2 a d))`` (arrive
  without overshoot), the desired vertical speed ``sqrt(2 a_z |dz|)`` clipped to the climb rate (up) or
  the descent rate (down; the land speed in the last ``land_alt`` metres while landing). Below 1 m above
  the ground a vehicle that must climb does not move horizontally (it takes off first).
* Limits: the velocity moves toward the desired one by at most ``acc_h * dt`` horizontally and
  ``acc_z * dt`` vertically; the air speed is at most ``vmax_h``.
* Wind (east, north) m/s: the controller holds ground velocity, so wind changes only the air velocity
  (and so the energy) and lowers the reachable ground speed into a headwind.
* Heading (NED, radians from north, clockwise) turns toward the ground track at ``yaw_rate``.
* A vehicle with ``falling`` set has no thrust: gravity, drag to a 20 m/s terminal speed, no control.
* Inactive vehicles (disarmed or landed) sit still.

:meth:`KinematicArray.step` advances all rows by ``dt`` seconds and returns the air-relative displacement
of each vehicle over the step (for the battery).
"""

from __future__ import annotations

import numpy as np

__all__ = ["KinematicArray", "GRAVITY"]

GRAVITY = 9.81
_TERMINAL_FALL = 20.0


class KinematicArray:
    """State and limits of ``n`` vehicles; every field is an array with one row per vehicle."""

    def __init__(self, n: int, start: np.ndarray) -> None:
        start = np.asarray(start, dtype=float).reshape(n, 3)
        self.n = n
        self.pos = start.copy()
        self.vel = np.zeros((n, 3))
        self.heading = np.zeros(n)
        self.ground = start[:, 2].copy()
        self.target = start.copy()
        self.active = np.zeros(n, dtype=bool)      # controller engaged (armed and flying)
        self.falling = np.zeros(n, dtype=bool)     # no thrust
        self.frozen = np.zeros(n, dtype=bool)      # crashed: never moves again
        self.landing = np.zeros(n, dtype=bool)     # use the land speed near the ground
        self.cruise = np.full(n, 5.0)
        self.vmax_h = np.full(n, 12.0)
        self.acc_h = np.full(n, 3.0)
        self.acc_z = np.full(n, 4.0)
        self.v_up = np.full(n, 3.0)
        self.v_down = np.full(n, 1.5)
        self.v_land = np.full(n, 0.7)
        self.land_alt = np.full(n, 10.0)
        self.yaw_rate = np.full(n, np.radians(45.0))
        self.wind = np.zeros(3)

    # ---- queries ------------------------------------------------------------------------------------
    def agl(self) -> np.ndarray:
        """Height above the ground, metres."""
        return self.pos[:, 2] - self.ground

    def horizontal_error(self) -> np.ndarray:
        d = self.target[:, :2] - self.pos[:, :2]
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    # ---- the step -----------------------------------------------------------------------------------
    def step(self, dt: float) -> np.ndarray:
        """Advance every vehicle by ``dt`` seconds; returns (n, 3) air-relative displacements, metres."""
        pos, vel = self.pos, self.vel
        err = self.target - pos
        ex, ey, ez = err[:, 0], err[:, 1], err[:, 2]
        dist = np.sqrt(ex * ex + ey * ey)
        speed = np.minimum(self.cruise, np.sqrt(2.0 * self.acc_h * dist))
        scale = speed / np.maximum(dist, 1e-6)
        scale[dist <= 1e-6] = 0.0
        want = np.empty((self.n, 3))
        want[:, 0] = ex * scale
        want[:, 1] = ey * scale
        # take off before moving sideways
        must_climb = (pos[:, 2] - self.ground < 1.0) & (ez > 0.5)
        if must_climb.any():
            want[must_climb, :2] = 0.0
        vz = np.sign(ez) * np.sqrt(2.0 * self.acc_z * np.abs(ez))
        down = self.v_down
        if self.landing.any():
            down = np.where(self.landing & (pos[:, 2] - self.ground < self.land_alt), self.v_land, down)
        want[:, 2] = np.minimum(np.maximum(vz, -down), self.v_up)
        # air speed limit with wind
        air = want[:, :2] - self.wind[:2]
        air_speed = np.sqrt(air[:, 0] ** 2 + air[:, 1] ** 2)
        over = air_speed > self.vmax_h
        if over.any():
            air[over] *= (self.vmax_h[over] / air_speed[over])[:, None]
            want[over, :2] = air[over] + self.wind[:2]
        # acceleration limits
        dv = want - vel
        dvh = np.sqrt(dv[:, 0] ** 2 + dv[:, 1] ** 2)
        lim = self.acc_h * dt
        k = np.minimum(1.0, lim / np.maximum(dvh, 1e-12))
        dv[:, 0] *= k
        dv[:, 1] *= k
        lim_z = self.acc_z * dt
        dv[:, 2] = np.minimum(np.maximum(dv[:, 2], -lim_z), lim_z)
        new_vel = vel + dv
        # no thrust: fall
        if self.falling.any():
            f = self.falling
            fv = vel[f].copy()
            fv[:, :2] *= max(0.0, 1.0 - 0.5 * dt)
            fv[:, 2] = np.maximum(fv[:, 2] - GRAVITY * dt, -_TERMINAL_FALL)
            new_vel[f] = fv
        still = ~(self.active | self.falling) | self.frozen
        new_vel[still] = 0.0
        vel[:] = new_vel
        pos += vel * dt
        # the ground stops everything
        below = pos[:, 2] < self.ground
        if below.any():
            pos[below, 2] = self.ground[below]
            vel[below, 2] = np.maximum(vel[below, 2], 0.0)
        self._turn_heading(dt)
        air_disp = (vel - self.wind) * dt
        air_disp[still] = 0.0
        return air_disp

    def _turn_heading(self, dt: float) -> None:
        v = self.vel
        moving = (v[:, 0] ** 2 + v[:, 1] ** 2) > 0.25
        if not moving.any():
            return
        want = np.arctan2(v[:, 0], v[:, 1])  # NED heading: 0 north, clockwise
        diff = (want - self.heading + np.pi) % (2 * np.pi) - np.pi
        lim = self.yaw_rate * dt
        step = np.minimum(np.maximum(diff, -lim), lim)
        self.heading = np.where(moving, (self.heading + step) % (2 * np.pi), self.heading)
