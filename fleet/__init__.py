"""The delivery fleet: hexagonal cells and charging stations, jobs and operations, Algorithm 9 and the
schedulers of thesis chapter 7 (FCFS, FJF, PSO, GA, and our GA with local search), re-scheduling.

Typical use::

    from fleet import thesis_instance, solve
    schedule = solve(thesis_instance(n_jobs=50, k=5, seed=1), "ga", seed=0)
    schedule.makespan, schedule.idle_drones_pct
    schedule.save("schedule.json")
"""

from fleet.cells import THESIS_REGION, THESIS_SIDE, Cell, CellModel, Depot, Station, hex_side_for_flight
from fleet.decoder import HANDOFF, Decoder, DecoderState, initial_state
from fleet.errors import FleetError, FleetWarning, InstanceError, ScheduleError
from fleet.instance import Instance, random_jobs, thesis_instance, world_instance
from fleet.jobs import Job, Operation, OperationOption, OperationTable, StationGraph, build_operations, retime
from fleet.leg_matrix import LegFailure, LegMatrixReport, MatrixLegs, needed_legs, plan_leg_matrix, plan_legs
from fleet.legs import CachedLegSource, EuclideanLegs, LegEstimate, LegSource, PathLegs, Trip, battery_seconds
from fleet.remote_id import OperatorBroadcast, OperatorInfo, RemoteIdSeen, remote_id_fault
from fleet.schedule import Schedule, ScheduledOperation, from_decoded
from fleet.schedulers import ALGORITHMS, lower_bound, reschedule, retime_schedule, solve, solve_decoder
from fleet.timing import FlightTimeline, delivery_timeline, flight_energy_j, flight_timeline

__all__ = [
    "Cell", "CellModel", "Depot", "Station", "hex_side_for_flight", "THESIS_REGION", "THESIS_SIDE",
    "Decoder", "DecoderState", "initial_state", "HANDOFF",
    "FleetError", "FleetWarning", "InstanceError", "ScheduleError",
    "Instance", "random_jobs", "thesis_instance", "world_instance",
    "Job", "Operation", "OperationOption", "OperationTable", "StationGraph", "build_operations", "retime",
    "LegEstimate", "Trip", "LegSource", "CachedLegSource", "EuclideanLegs", "PathLegs", "battery_seconds",
    "FlightTimeline", "flight_timeline", "flight_energy_j", "delivery_timeline",
    "plan_leg_matrix", "plan_legs", "needed_legs", "LegFailure", "LegMatrixReport", "MatrixLegs",
    "Schedule", "ScheduledOperation", "from_decoded",
    "RemoteIdSeen", "remote_id_fault", "OperatorInfo", "OperatorBroadcast",
    "ALGORITHMS", "solve", "solve_decoder", "lower_bound", "reschedule", "retime_schedule",
]
