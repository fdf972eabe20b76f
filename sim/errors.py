"""Errors raised by the simulator package.

Every error that reaches the command line carries ``exit_code`` (2: bad input), and its message names the
file, field or vehicle at fault.
"""

from __future__ import annotations

__all__ = ["SimError", "SimConfigError", "ControlError"]


class SimError(Exception):
    """Base class of the simulator's errors."""

    exit_code = 2


class SimConfigError(SimError, ValueError):
    """A bad simulator option: a homes file, a signing key file, a fault value, a port."""


class ControlError(SimError):
    """A control-channel request the simulator cannot serve (unknown op, bad vehicle, bad field)."""
