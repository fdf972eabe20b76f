"""What the swarm's public API reports of a vehicle and switches on it: functions over explicit state.

:class:`~sim.swarm.swarm.Swarm`'s thread-safe methods (``state``, ``set_link_faults``,
``set_vehicle_faults``, ``ports``) and the control channel's ops (:mod:`sim.swarm.control`) run these
inside the loop. Positions are ENU metres of the swarm frame or lat/lon degrees with altitude metres
AMSL where the name says ``lat``; batteries in joules (:mod:`sim.vehicle.battery`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from sim.errors import ControlError
from sim.vehicle.battery import BatteryArray
from sim.vehicle.vehicle import Vehicle

__all__ = ["vehicle_state", "remote_id_state", "vehicle_ports", "set_link_faults", "set_vehicle_faults", "LINKS"]

#: the UDP links a fault can name, by their index in ``Vehicle.links``
LINKS = {"gcs": 0, "api": 1}


def vehicle_ports(v: Vehicle) -> dict[str, int]:
    """Bound and remote UDP ports of ``v``: gcs, gcs_remote, api, api_remote (and tcp, the TCP server
    port, when the swarm has one)."""
    out = {"gcs": v.links[0].port, "gcs_remote": v.links[0].remote[1],
           "api": v.links[1].port, "api_remote": v.links[1].remote[1]}
    if len(v.links) > 2:
        out["tcp"] = v.links[2].port
    return out


def vehicle_state(v: Vehicle, t_s: float, geo: np.ndarray, airborne: bool, batteries: BatteryArray) -> dict:
    """A snapshot of ``v`` at simulated time ``t_s``: mode, armed, position (``geo``: its lat, lon deg,
    alt m AMSL now), battery, mission progress, faults, Remote ID."""
    lat, lon, alt = (float(x) for x in geo)
    pos = v.kin.pos[v.i]
    return {
        "sysid": v.sysid, "t_s": round(t_s, 3), "mode": v.personality.mode_name(v), "armed": v.armed,
        "airborne": airborne, "landed_state": v.landed_state(), "crashed": v.crashed,
        "enu": [float(x) for x in pos], "lat": lat, "lon": lon, "alt": alt,
        "relative_alt": float(pos[2] - v.home_enu[2]), "speed_mps": float(np.linalg.norm(v.kin.vel[v.i])),
        "battery": batteries.report(v.i), "parcel": v.gripper.parcel,
        "mission": {"count": len(v.nav.items), "current": v.nav.current, "reached": v.nav.reached,
                    "state": v.mission_state()},
        "fence_zones": len(v.fence.exclusion) + sum(len(g) for g in v.fence.inclusion.values()),
        "faults": {**v.faults.to_dict(), "remote_id_failure": not v.remote_id.healthy,
                   "links": {ln.name: ln.faults.to_dict() for ln in v.links}},
        "remote_id": remote_id_state(v),
        "home": list(v.home_geo),
    }


def remote_id_state(v: Vehicle) -> dict:
    """The vehicle's Remote ID: serial, health, and what the ground last sent it (operator id, the
    operator's position in degrees and metres AMSL)."""
    rid = v.remote_id
    system, op = rid.system_rx, rid.operator_id_rx
    text = None if op is None else op.operator_id
    return {"serial": rid.serial, "healthy": rid.healthy, "enabled": rid.enabled,
            "operator_id": (text.decode("ascii", "replace") if isinstance(text, bytes) else text),
            "operator": None if system is None else [system.operator_latitude / 1e7,
                                                     system.operator_longitude / 1e7,
                                                     system.operator_altitude_geo]}


def set_link_faults(vehicles: Iterable[Vehicle], link: str | None, faults: dict) -> None:
    """Set link faults (``loss``, ``delay_s``, ``jitter_s``, ``duplicate``, ``reorder``, ``outages``) on
    the links of ``vehicles``: one link ("gcs", "api") or all (``link=None``)."""
    if link is not None and link not in LINKS:
        raise ControlError(f"unknown link {link!r}: use 'gcs' or 'api'")
    for v in vehicles:
        for ln in v.links:
            if link is None or ln.name == link:
                ln.faults.update(**faults)


def set_vehicle_faults(v: Vehicle, batteries: BatteryArray, battery_failure: bool | None = None,
                       motor_failure: bool | None = None, gps_loss: bool | None = None,
                       remote_id_failure: bool | None = None) -> None:
    """Switch vehicle faults on (or off) for ``v`` (None: leave it as it is). A battery failure drops
    the energy to just under ``BAT_EMERGEN_THR``; ``remote_id_failure``: the Remote ID module reports
    PRE_ARM_FAIL_GENERIC (:mod:`sim.vehicle.remote_id`)."""
    if remote_id_failure is not None and bool(remote_id_failure) == v.remote_id.healthy:
        v.remote_id.set_failed(bool(remote_id_failure))
        v.event("Remote ID failure" if remote_id_failure else "Remote ID healthy", "warning", wire=False)
    f = v.faults
    if battery_failure is not None:
        if battery_failure and not f.battery_failure:
            batteries.energy[v.i] = min(batteries.energy[v.i],
                                        batteries.capacity[v.i] * v.params["BAT_EMERGEN_THR"] * 0.99)
            v.event("battery failure", "emergency")
        f.battery_failure = bool(battery_failure)
    if motor_failure is not None:
        if motor_failure and not f.motor_failure:
            v.failsafes.motor_failure()
        f.motor_failure = bool(motor_failure)
    if gps_loss is not None:
        if gps_loss and not f.gps_loss:
            f.gps_loss = True
            v.failsafes.lose_gps()
        elif not gps_loss and f.gps_loss:
            v.event("GPS fix regained")
        f.gps_loss = bool(gps_loss)
