"""A vehicle's failsafes and accidents (a mixin of :class:`~sim.vehicle.vehicle.Vehicle`).

Checked by the swarm on its arrays every tick, acted on here: low battery (warning at ``BAT_LOW_THR``;
at ``BAT_CRIT_THR`` RTL when ``COM_LOW_BAT_ACT`` is 3, land when 2; at ``BAT_EMERGEN_THR`` land; at
zero energy the motors stop), GPS loss in the air (land), geofence breach (``GF_ACTION``: 2 hold,
3 RTL, 5 land), motor failure (the vehicle falls), crash (hit a building, another vehicle, or the
ground without thrust: it stops for good and drops its parcel where it is).
"""

from __future__ import annotations

import numpy as np

from sim.wire import modes

__all__ = ["Failsafes"]

class Failsafes:
    """Mixin of :class:`~sim.vehicle.vehicle.Vehicle`: battery, fence, GPS, motor failure, crash."""

    def check_battery(self, fraction: float) -> None:
        """The battery fell to ``fraction`` (0..1): warn or act once per level reached."""
        level = 0
        p = self.params
        if fraction <= p["BAT_EMERGEN_THR"]:
            level = 3
        elif fraction <= p["BAT_CRIT_THR"]:
            level = 2
        elif fraction <= p["BAT_LOW_THR"]:
            level = 1
        if level <= self._battery_level:
            if level == 0:
                self._battery_level = 0
            return
        self._battery_level = level
        self.event(self.personality.battery_text(self, level, fraction), "critical" if level > 1 else "warning")
        if not (self.armed and self.airborne):
            return
        action = int(p["COM_LOW_BAT_ACT"])
        if level == 3 and action in (2, 3) and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="battery emergency")
        elif level == 2 and action == 3 and self.mode not in (modes.AUTO_RTL, modes.AUTO_LAND):
            self.set_mode(modes.AUTO_RTL, reason="battery critical")
        elif level == 2 and action == 2 and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="battery critical")

    def battery_recharged(self) -> None:
        self._battery_level = 0

    def fence_breached(self, what: str) -> None:
        action = int(self.params["GF_ACTION"])
        self.event(f"geofence breached: {what}", "critical")
        if action == 2 and self.mode != modes.AUTO_LOITER:
            self.set_mode(modes.AUTO_LOITER, reason="geofence")
        elif action == 3 and self.mode not in (modes.AUTO_RTL, modes.AUTO_LAND):
            self.set_mode(modes.AUTO_RTL, reason="geofence")
        elif action == 5 and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="geofence")

    def lose_gps(self) -> None:
        self.event("GPS lost: no position fix", "critical")
        if self.armed and self.airborne and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="position lost")

    def motor_failure(self) -> None:
        self.event("motor failure: vehicle coming down", "emergency")
        self.kin.falling[self.i] = True
        self.kin.active[self.i] = False

    def crash(self, what: str) -> None:
        """Stop for good: hit a building or another vehicle, or hit the ground without thrust."""
        if self.crashed:
            return
        self.crashed = True
        i = self.i
        self.host.unwatch(i)
        self.kin.frozen[i] = True
        self.kin.falling[i] = False
        self.kin.active[i] = False
        self.kin.vel[i] = 0.0
        self.event(f"crashed: {what}", "emergency")
        self.armed = False
        if self.parcel is not None:
            p = self.kin.pos[i]
            ground = np.array([p[0], p[1], self.kin.ground[i]])
            self.host.custody_ledger.release(self.sysid, self.parcel, p, ground, self.host.t,
                                             self.host.geodetic_of(ground), how="crash")
            self.parcel = None
        self.heartbeat_now()
