"""The dispatcher: fly a schedule on MAVLink vehicles, hand parcels over at stations, survive failures.

Modules by concern (imports flow down this list, never up):

* :mod:`~fleet.dispatch.driver` - :class:`Dispatcher`, the one event loop over the vehicle links, and
  the API (``run``, ``submit``, ``add_no_fly``, ``status``, ``stop``, ``resume``);
* :mod:`~fleet.dispatch.core` - the sans-I/O core: ``handle(event, now_s) -> actions`` plus store writes,
  composed of the collaborators below;
* :mod:`~fleet.dispatch.departures` (with :mod:`~fleet.dispatch.late_legs`) - the take-offs by the
  timetable; :mod:`~fleet.dispatch.first_come` - the first-come path;
* :mod:`~fleet.dispatch.take_off` - the one take-off of both paths;
* :mod:`~fleet.dispatch.recovery` - failures, lost parcels, re-scheduling, resume, new orders and zones;
* :mod:`~fleet.dispatch.leg_planning` - a leg built and reserved its take-off;
* :mod:`~fleet.dispatch.run_timetable` - the run's timetable (entries, phase, link times);
* :mod:`~fleet.dispatch.run_state` - the run's state in memory shared by the collaborators;
* :mod:`~fleet.dispatch.timetable` - the rules the timetable and the prediction are planned by;
* :mod:`~fleet.dispatch.assignment` - insertion and local search over the drones' queues;
* :mod:`~fleet.dispatch.operation` - one leg: its mission built once, and :class:`LegWatch`;
* :mod:`~fleet.dispatch.homes` - one vehicle per drone on its home pad (for whoever starts the vehicles);
* :mod:`~fleet.dispatch.parcels` - pickup and drop-off spots, where a fallen parcel lies;
* :mod:`~fleet.dispatch.events` - the events in and actions out of the core;
* :mod:`~fleet.dispatch.read_model` - the immutable read model the loop publishes each turn for other
  threads (the HTTP service);
* :mod:`~fleet.dispatch.store` - SQLite, the one source of truth;
* :mod:`~fleet.dispatch.options` - options, the vehicle mapping, parcel spots;
* :mod:`~fleet.dispatch.inputs` - the stations, jobs and vehicles files of ``skyrelay dispatch``;
* :mod:`~fleet.dispatch.report` - ``report.json`` and the files of ``--out``, from the store alone.
"""

from fleet.dispatch.core import DispatchCore
from fleet.dispatch.driver import Dispatcher
from fleet.dispatch.events import (
    CancelOrder,
    IoDone,
    NewOrder,
    NewOrders,
    NoFly,
    Notify,
    ReadBack,
    Snapshot,
    Start,
    Tick,
    Upload,
)
from fleet.dispatch.homes import charging_pads, fleet_homes
from fleet.dispatch.inputs import read_instance, read_stations, read_vehicles
from fleet.dispatch.operation import LegWatch, PlannedLeg, build_leg
from fleet.dispatch.options import DispatchError, DispatchOptions, RunFinished, assign_vehicles, parcel_spot
from fleet.dispatch.parcels import home_pads
from fleet.dispatch.read_model import ReadModel, StraightLegs
from fleet.dispatch.store import Custody, DispatchStore, EventRow, JobRow, OperationRow, StoreError, VehicleRow

__all__ = [
    "Dispatcher", "DispatchCore", "DispatchOptions", "DispatchError", "RunFinished", "parcel_spot", "assign_vehicles",
    "home_pads", "fleet_homes", "charging_pads", "read_instance", "read_stations", "read_vehicles",
    "ReadModel", "StraightLegs",
    "DispatchStore", "StoreError", "Custody", "JobRow", "OperationRow", "VehicleRow", "EventRow",
    "PlannedLeg", "LegWatch", "build_leg",
    "Snapshot", "Start", "IoDone", "NewOrder", "NewOrders", "CancelOrder", "NoFly", "Tick", "Upload", "ReadBack",
    "Notify",
]
