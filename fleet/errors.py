"""Errors raised by the fleet package.

Every error that reaches the command line carries ``exit_code`` (2: bad input): ``skyrelay`` prints the
message as one line and exits with that code. Messages name the file, the job, the station or the field.
"""

from __future__ import annotations

__all__ = ["FleetError", "InstanceError", "LegError", "ScheduleError", "FleetWarning"]


class FleetError(ValueError):
    """Base class of the fleet package's errors: a request that cannot be served as given."""

    exit_code = 2


class InstanceError(FleetError):
    """A delivery instance that is malformed or impossible: a destination outside every cell, a leg
    longer than a full charge, a station with no drones, a bad field in an instance file."""


class LegError(InstanceError):
    """A leg the leg source cannot fly (e.g. the planner finds no path); that drone home is skipped."""


class ScheduleError(FleetError):
    """A schedule that cannot be built or re-built, e.g. an operation no remaining drone can fly."""


class FleetWarning(UserWarning):
    """Something in the cell model was repaired, e.g. a station moved out of a building."""
