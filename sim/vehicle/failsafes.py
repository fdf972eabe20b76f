"""A vehicle's failsafes and accidents: an object the vehicle holds, owning the battery level it has warned of.

Checked by the swarm on its arrays every tick, acted on here: low battery (warning at ``BAT_LOW_THR``;
at ``BAT_CRIT_THR`` RTL when ``COM_LOW_BAT_ACT`` is 3, land when 2; at ``BAT_EMERGEN_THR`` land; at
zero energy the motors stop), GPS loss in the air (land), geofence breach (``GF_ACTION``: 2 hold,
3 RTL, 5 land), motor failure (the vehicle falls), crash (hit a building, another vehicle, or the
ground without thrust: it stops for good and drops its parcel where it is).
"""

from __future__ import annotations

from typing import Protocol

from sim.vehicle.gripper import Gripper
from sim.vehicle.host import EventSink, VehicleHost
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.wire import modes
from sim.wire.params import ParameterTable

__all__ = ["Failsafes", "FailsafeVehicle"]


class FailsafeVehicle(Protocol):
    """What the failsafes read and change of their vehicle (:class:`~sim.vehicle.vehicle.Vehicle`)."""

    i: int
    sysid: int
    host: VehicleHost
    kin: KinematicArray
    params: ParameterTable
    personality: Px4
    gripper: Gripper
    mode: modes.Mode
    armed: bool
    crashed: bool
    event: EventSink

    @property
    def airborne(self) -> bool: ...

    def set_mode(self, mode: modes.Mode, reason: str = "", commanded: int | None = None) -> None: ...

    def heartbeat_now(self) -> None: ...


class Failsafes:
    """Battery, fence, GPS, motor failure and crash of one vehicle."""

    def __init__(self, vehicle: FailsafeVehicle) -> None:
        self._v = vehicle
        self.battery_level = 0
        """The battery level last acted on: 0 ok, 1 low, 2 critical, 3 emergency."""

    def check_battery(self, fraction: float) -> None:
        """The battery fell to ``fraction`` (0..1): warn or act once per level reached."""
        v = self._v
        level = 0
        p = v.params
        if fraction <= p["BAT_EMERGEN_THR"]:
            level = 3
        elif fraction <= p["BAT_CRIT_THR"]:
            level = 2
        elif fraction <= p["BAT_LOW_THR"]:
            level = 1
        if level <= self.battery_level:
            if level == 0:
                self.battery_level = 0
            return
        self.battery_level = level
        v.event(v.personality.battery_text(v, level, fraction), "critical" if level > 1 else "warning")
        if not (v.armed and v.airborne):
            return
        action = int(p["COM_LOW_BAT_ACT"])
        if level == 3 and action in (2, 3) and v.mode != modes.AUTO_LAND:
            v.set_mode(modes.AUTO_LAND, reason="battery emergency")
        elif level == 2 and action == 3 and v.mode not in (modes.AUTO_RTL, modes.AUTO_LAND):
            v.set_mode(modes.AUTO_RTL, reason="battery critical")
        elif level == 2 and action == 2 and v.mode != modes.AUTO_LAND:
            v.set_mode(modes.AUTO_LAND, reason="battery critical")

    def battery_recharged(self) -> None:
        self.battery_level = 0

    def fence_breached(self, what: str) -> None:
        v = self._v
        action = int(v.params["GF_ACTION"])
        v.event(f"geofence breached: {what}", "critical")
        if action == 2 and v.mode != modes.AUTO_LOITER:
            v.set_mode(modes.AUTO_LOITER, reason="geofence")
        elif action == 3 and v.mode not in (modes.AUTO_RTL, modes.AUTO_LAND):
            v.set_mode(modes.AUTO_RTL, reason="geofence")
        elif action == 5 and v.mode != modes.AUTO_LAND:
            v.set_mode(modes.AUTO_LAND, reason="geofence")

    def lose_gps(self) -> None:
        v = self._v
        v.event("GPS lost: no position fix", "critical")
        if v.armed and v.airborne and v.mode != modes.AUTO_LAND:
            v.set_mode(modes.AUTO_LAND, reason="position lost")

    def motor_failure(self) -> None:
        v = self._v
        v.event("motor failure: vehicle coming down", "emergency")
        v.kin.falling[v.i] = True
        v.kin.active[v.i] = False

    def crash(self, what: str) -> None:
        """Stop for good: hit a building or another vehicle, or hit the ground without thrust."""
        v = self._v
        if v.crashed:
            return
        v.crashed = True
        i, kin = v.i, v.kin
        v.host.unwatch(i)
        kin.frozen[i] = True
        kin.falling[i] = False
        kin.active[i] = False
        kin.vel[i] = 0.0
        v.event(f"crashed: {what}", "emergency")
        v.armed = False
        v.gripper.drop(how="crash")
        v.heartbeat_now()
