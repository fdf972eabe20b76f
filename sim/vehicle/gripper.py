"""The parcel gripper (DO_GRIPPER) of one vehicle: an object the vehicle holds, owning the parcel held.

Grab (action 1) takes the nearest free parcel within ``SIM_GRAB_RAD`` metres horizontally while at
most ``SIM_GRAB_ALT`` metres above the ground; release (action 0) drops the held one straight down to
the ground under the vehicle. Every change goes to the host's custody ledger. The gripper is given
the state it reads (the host, row ``i`` of the swarm's kinematics, the parameters) and the vehicle's
event sink; it knows nothing else of the vehicle.
"""

from __future__ import annotations

import numpy as np

from sim.vehicle.host import EventSink, VehicleHost
from sim.vehicle.physics import KinematicArray
from sim.wire.params import ParameterTable

__all__ = ["Gripper"]


class Gripper:
    """One parcel at a time, for system ``sysid`` at row ``i`` of ``kin`` (ENU metres)."""

    def __init__(self, host: VehicleHost, kin: KinematicArray, i: int, sysid: int, params: ParameterTable,
                 event: EventSink) -> None:
        self._host = host
        self._kin = kin
        self._i = i
        self._sysid = sysid
        self._params = params
        self._event = event
        self.parcel: str | None = None
        """The parcel held, or None."""

    def do_gripper(self, action: int) -> bool:
        """DO_GRIPPER: 1 grab the nearest parcel in reach, 0 release the one held. False if nothing to do."""
        if action == 1:
            return self._grab()
        if self.parcel is None:
            self._event("gripper: nothing to release", "warning")
            return False
        parcel = self.parcel
        self.drop()
        self._event(f"released parcel {parcel}")
        return True

    def _grab(self) -> bool:
        if self.parcel is not None:
            self._event(f"gripper: already holding {self.parcel}", "warning")
            return False
        host, p = self._host, self._kin.pos[self._i]
        agl = p[2] - self._kin.ground[self._i]
        parcel = host.custody_ledger.grab(self._sysid, p, agl, host.t, self._params["SIM_GRAB_RAD"],
                                          self._params["SIM_GRAB_ALT"], host.geodetic_of(p))
        if parcel is None:
            self._event("gripper: no parcel in reach", "warning")
            return False
        self.parcel = parcel
        self._event(f"grabbed parcel {parcel}")
        return True

    def drop(self, how: str = "") -> None:
        """Let go of the parcel held (if any): it falls straight down to the ground under the vehicle
        (``how``: the ledger's note, "crash" when the vehicle crashed)."""
        if self.parcel is None:
            return
        host, p = self._host, self._kin.pos[self._i]
        ground = np.array([p[0], p[1], self._kin.ground[self._i]])
        host.custody_ledger.release(self._sysid, self.parcel, p, ground, host.t, host.geodetic_of(ground), how=how)
        self.parcel = None
