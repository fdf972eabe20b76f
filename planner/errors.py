"""Errors raised by the planner package.

Every error that reaches the command line carries ``exit_code``: the ``skyrelay`` command prints the
message as one line on stderr and exits with that code, never with a traceback.
"""

from __future__ import annotations

__all__ = ["WorldError", "WorldWarning", "PlanningError", "NoPathError"]


class WorldError(ValueError):
    """A world file or world data that is malformed or impossible.

    The message names the file, the obstacle (index and id) and the field.
    """

    exit_code = 2


class WorldWarning(UserWarning):
    """Something in a world was repaired, for instance an obstacle clipped to the bounds."""


class PlanningError(ValueError):
    """A planning request that cannot be served: start or goal inside an obstacle, out of bounds, ..."""

    exit_code = 2


class NoPathError(PlanningError):
    """The search ended without a path: the goal is unreachable or the budget ran out."""

    exit_code = 3
