"""The parcel gripper (DO_GRIPPER), a mixin of :class:`~sim.vehicle.vehicle.Vehicle`.

Grab (action 1) takes the nearest free parcel within ``SIM_GRAB_RAD`` metres horizontally while at
most ``SIM_GRAB_ALT`` metres above the ground; release (action 0) drops the held one straight down to
the ground under the vehicle. Every change goes to the host's custody ledger.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Gripper"]


class Gripper:
    """Mixin of :class:`~sim.vehicle.vehicle.Vehicle`: one parcel at a time."""

    def gripper(self, action: int) -> bool:
        """DO_GRIPPER: 1 grab the nearest parcel in reach, 0 release the one held. False if nothing to do."""
        ledger, p, host = self.host.custody_ledger, self.kin.pos[self.i], self.host
        if action == 1:
            if self.parcel is not None:
                self.event(f"gripper: already holding {self.parcel}", "warning")
                return False
            agl = p[2] - self.kin.ground[self.i]
            parcel = ledger.grab(self.sysid, p, agl, host.t, self.params["SIM_GRAB_RAD"],
                                 self.params["SIM_GRAB_ALT"], host.geodetic_of(p))
            if parcel is None:
                self.event("gripper: no parcel in reach", "warning")
                return False
            self.parcel = parcel
            self.event(f"grabbed parcel {parcel}")
            return True
        if self.parcel is None:
            self.event("gripper: nothing to release", "warning")
            return False
        ground = np.array([p[0], p[1], self.kin.ground[self.i]])
        ledger.release(self.sysid, self.parcel, p, ground, host.t, host.geodetic_of(ground))
        self.event(f"released parcel {self.parcel}")
        self.parcel = None
        return True
