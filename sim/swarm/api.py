"""The public methods of :class:`~sim.swarm.swarm.Swarm` for tests, the CLI's control channel and the dispatcher.

Vehicles are named by their **0-based index** ``i`` (system id ``i + 1``). Positions are ENU metres of
the swarm frame (the world's origin, else vehicle 0's home) or lat/lon degrees with altitude metres
AMSL where the name says ``lat``. Every method is safe to call from any thread while the swarm runs
(it executes inside the loop between ticks).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

import numpy as np

from sim.errors import ControlError, SimConfigError

__all__ = ["SwarmApi"]

_LINKS = {"gcs": 0, "api": 1}


class SwarmApi:
    """Mixin of :class:`~sim.swarm.swarm.Swarm`: queries, fault switches, parcels, stations, missions."""

    # ---- identity and ports ------------------------------------------------------------------------
    def vehicle(self, i: int):
        """The :class:`~sim.vehicle.vehicle.Vehicle` at index ``i`` (for reading in the loop thread only)."""
        if not 0 <= int(i) < self.n:
            raise ControlError(f"no vehicle {i}: the swarm has vehicles 0..{self.n - 1}")
        return self.vehicles[int(i)]

    def ports(self, i: int) -> dict[str, int]:
        """Bound and remote UDP ports of vehicle ``i``: gcs, gcs_remote, api, api_remote (and tcp, the
        TCP server port, when the swarm has one)."""
        v = self.vehicle(i)
        out = {"gcs": v.links[0].port, "gcs_remote": v.links[0].remote[1],
               "api": v.links[1].port, "api_remote": v.links[1].remote[1]}
        if len(v.links) > 2:
            out["tcp"] = v.links[2].port
        return out

    # ---- state -------------------------------------------------------------------------------------
    def state(self, i: int) -> dict:
        """A snapshot of vehicle ``i``: mode, armed, position, battery, mission progress, faults."""
        return self.call(lambda: self._state(i))

    def _state(self, i: int) -> dict:
        v = self.vehicle(i)
        lat, lon, alt = (float(x) for x in self.geodetic(v.i))
        pos = v.kin.pos[v.i]
        return {
            "sysid": v.sysid, "t_s": round(self.t, 3), "mode": v.personality.mode_name(v), "armed": v.armed,
            "airborne": bool(self.airborne[v.i]), "landed_state": v.landed_state(), "crashed": v.crashed,
            "enu": [float(x) for x in pos], "lat": lat, "lon": lon, "alt": alt,
            "relative_alt": float(pos[2] - v.home_enu[2]), "speed_mps": float(np.linalg.norm(v.kin.vel[v.i])),
            "battery": self.batteries.report(v.i), "parcel": v.parcel,
            "mission": {"count": len(v.nav.items), "current": v.nav.current, "reached": v.nav.reached,
                        "state": v.mission_state()},
            "fence_zones": len(v.fence.exclusion) + sum(len(g) for g in v.fence.inclusion.values()),
            "faults": {**v.faults.to_dict(), "remote_id_failure": not v.remote_id.healthy,
                       "links": {ln.name: ln.faults.to_dict() for ln in v.links}},
            "remote_id": self._remote_id_state(v),
            "home": list(v.home_geo),
        }

    @staticmethod
    def _remote_id_state(v) -> dict:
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

    def time_s(self) -> float:
        """Simulated seconds since start."""
        return self.t

    def event_log(self, sysid: int | None = None) -> list[str]:
        """Every event so far as text lines, optionally of one system id."""
        return self.call(lambda: [str(e) for e in self.events if sysid is None or e.sysid == sysid])

    def encounters(self) -> list[dict]:
        """Every loss of separation so far (see :mod:`sim.swarm.proximity`): ``t_s``, ``vehicles`` (sysids),
        ``min_horizontal_m``, ``min_vertical_m``, ``min_3d_m``, ``kind`` ("near-miss" | "collision")."""
        return self.call(lambda: [e.to_dict([v.sysid for v in self.vehicles]) for e in self.proximity.records()])

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float = 30.0, poll_s: float = 0.02) -> bool:
        """Poll ``predicate()`` (run inside the loop) until true or ``timeout_s`` wall seconds pass."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.call(predicate):
                return True
            time.sleep(poll_s)
        return bool(self.call(predicate))

    # ---- faults ------------------------------------------------------------------------------------
    def set_link_faults(self, vehicle: int | None = None, link: str | None = None, **faults) -> None:
        """Set link faults (``loss``, ``delay_s``, ``jitter_s``, ``duplicate``, ``reorder``, ``outages``)
        on one vehicle or all (``vehicle=None``), one link ("gcs", "api") or both. Outage windows
        are absolute simulated times ``[(start_s, end_s), ...]``."""
        self.call(lambda: self._set_link_faults(vehicle, link, faults))

    def _set_link_faults(self, vehicle, link, faults) -> None:
        if link is not None and link not in _LINKS:
            raise ControlError(f"unknown link {link!r}: use 'gcs' or 'api'")
        for v in self._select(vehicle):
            for ln in v.links:
                if link is None or ln.name == link:
                    ln.faults.update(**faults)

    def set_vehicle_faults(self, vehicle: int | None = None, *, battery_failure: bool | None = None,
                           motor_failure: bool | None = None, gps_loss: bool | None = None,
                           remote_id_failure: bool | None = None) -> None:
        """Switch vehicle faults on (or off) for one vehicle or all; takes effect at the next tick.
        ``remote_id_failure``: the Remote ID module reports PRE_ARM_FAIL_GENERIC (:mod:`sim.vehicle.remote_id`)."""
        self.call(lambda: [self._vehicle_faults(v, battery_failure, motor_failure, gps_loss, remote_id_failure)
                           for v in self._select(vehicle)])

    def _vehicle_faults(self, v, battery_failure, motor_failure, gps_loss, remote_id_failure=None) -> None:
        if remote_id_failure is not None and bool(remote_id_failure) == v.remote_id.healthy:
            v.remote_id.set_failed(bool(remote_id_failure))
            v.event("Remote ID failure" if remote_id_failure else "Remote ID healthy", "warning", wire=False)
        f = v.faults
        if battery_failure is not None:
            if battery_failure and not f.battery_failure:
                b = self.batteries
                b.energy[v.i] = min(b.energy[v.i], b.capacity[v.i] * v.params["BAT_EMERGEN_THR"] * 0.99)
                v.event("battery failure", "emergency")
            f.battery_failure = bool(battery_failure)
        if motor_failure is not None:
            if motor_failure and not f.motor_failure:
                v.motor_failure()
            f.motor_failure = bool(motor_failure)
        if gps_loss is not None:
            if gps_loss and not f.gps_loss:
                f.gps_loss = True
                v.lose_gps()
            elif not gps_loss and f.gps_loss:
                v.event("GPS fix regained")
            f.gps_loss = bool(gps_loss)

    def _select(self, vehicle: int | None) -> list:
        return list(self.vehicles) if vehicle is None else [self.vehicle(vehicle)]

    # ---- parcels and stations ----------------------------------------------------------------------
    def add_parcel(self, parcel: str, lat: float | None = None, lon: float | None = None,
                   enu: Iterable[float] | None = None) -> None:
        """Put parcel ``parcel`` on the ground at lat/lon (degrees) or at an ENU point (metres)."""
        self.call(lambda: self._add_parcel(str(parcel), lat, lon, enu))

    def _add_parcel(self, parcel, lat, lon, enu) -> None:
        if enu is not None:
            p = np.asarray(list(enu), dtype=float)[:3]
        elif lat is not None and lon is not None:
            p = self.to_enu([[lat, lon, self.origin.alt]])[0]
            p[2] = self._ground_at(p)
        else:
            raise ControlError("add_parcel needs lat and lon, or enu")
        self.custody_ledger.place(parcel, p, self.t, self.geodetic_of(p))

    def _ground_at(self, p) -> float:
        d = np.hypot(self.kin.pos[:, 0] - p[0], self.kin.pos[:, 1] - p[1])
        return float(self.kin.ground[int(np.argmin(d))])

    def add_station(self, lat: float, lon: float, radius_m: float = 5.0) -> None:
        """A charging station: a vehicle landed and disarmed within ``radius_m`` metres recharges."""
        if not radius_m > 0:
            raise SimConfigError(f"a station radius must be > 0 m, got {radius_m}")

        def add() -> None:
            p = self.to_enu([[lat, lon, self.origin.alt]])[0]
            self.stations = np.vstack([self.stations, [p[0], p[1], radius_m]])

        self.call(add)

    def custody(self, parcel: str | None = None) -> list[dict]:
        """The chain of custody (events, oldest first) of one parcel, or of all."""
        return self.call(lambda: self.custody_ledger.chain(parcel))

    def parcels(self) -> dict[str, dict]:
        """Every parcel's current holder (system id or None) and ENU position."""
        return self.call(self.custody_ledger.parcels)

    # ---- missions and energy -----------------------------------------------------------------------
    def load_mission(self, i: int, items, mission_type: int = 0) -> None:
        """Store a plan (``missions.items.MissionItem`` list) on vehicle ``i`` without the protocol."""
        self.call(lambda: self.vehicle(i).load_plan(list(items), mission_type))

    def command(self, i: int, fn: Callable) -> object:
        """Run ``fn(vehicle)`` inside the loop (for in-process tests and benchmarks)."""
        return self.call(lambda: fn(self.vehicle(i)))

    def energy(self, i: int) -> dict:
        """Battery figures of vehicle ``i`` (joules, see :mod:`sim.vehicle.battery`)."""
        return self.call(lambda: self.batteries.report(self.vehicle(i).i))
