"""Errors raised by the missions package.

One family, rooted at :class:`MissionError` (``exit_code`` 2, printed by the ``skyrelay`` command as one
line). Every ``MAV_MISSION_RESULT`` a vehicle can answer has its own class, found with
:func:`error_for_result`; transport failures are :class:`MissionTimeoutError` (exit code 4) and
:class:`MissionProtocolError`; a failed verify step is :class:`MissionVerifyError`; a bad file is
:class:`MissionFileError`, whose message names the file and the line or field.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

__all__ = [
    "MissionError",
    "MissionFileError",
    "MissionFileWarning",
    "MissionBuildError",
    "MissionTimeoutError",
    "MissionProtocolError",
    "MissionVerifyError",
    "MissionConnectionError",
    "MissionCommandError",
    "MissionFlightError",
    "MissionNotReadyError",
    "MissionResultError",
    "MissionGenericError",
    "MissionUnsupportedFrameError",
    "MissionUnsupportedError",
    "MissionNoSpaceError",
    "MissionInvalidError",
    "MissionInvalidParam1Error",
    "MissionInvalidParam2Error",
    "MissionInvalidParam3Error",
    "MissionInvalidParam4Error",
    "MissionInvalidParam5XError",
    "MissionInvalidParam6YError",
    "MissionInvalidParam7Error",
    "MissionInvalidSequenceError",
    "MissionDeniedError",
    "MissionCancelledError",
    "error_for_result",
    "RESULT_NAMES",
]

#: MAV_MISSION_RESULT values and their common.xml names: pymavlink's table, without its ``*_ENUM_END``.
RESULT_NAMES = {code: entry.name for code, entry in mavlink.enums["MAV_MISSION_RESULT"].items()
                if code != mavlink.MAV_MISSION_RESULT_ENUM_END}


class MissionError(Exception):
    """Base of every missions error; the message says what failed and where."""

    exit_code = 2


class MissionFileError(MissionError, ValueError):
    """A mission, fence or rally file that cannot be read: the message names file and line/field."""


class MissionBuildError(MissionError, ValueError):
    """A path or world that cannot become a mission (too few points, a point outside the world...)."""


class MissionConnectionError(MissionError):
    """No vehicle answered on the connection, or the connection string is unusable."""

    exit_code = 4


class MissionTimeoutError(MissionError):
    """The vehicle stopped answering during a transfer (after the spec's retries)."""

    exit_code = 4


class MissionProtocolError(MissionError):
    """The vehicle broke the protocol (for instance an early MISSION_ACK ACCEPTED)."""

    exit_code = 4


class MissionVerifyError(MissionError):
    """After an upload, the plan read back from the vehicle differs from what was sent."""

    exit_code = 4


class MissionFlightError(MissionError):
    """The vehicle gave up on its mission: a failsafe, a fence breach, a failure it reports, a landing
    or a disarm before the end (the message names what it reported)."""

    exit_code = 4


class MissionNotReadyError(MissionError):
    """The vehicle is not ready for a mission transfer yet (ArduPilot while booting: "Only 0 items are
    supported") and did not get ready in time."""

    exit_code = 4


class MissionCommandError(MissionError):
    """The vehicle refused a command (COMMAND_ACK with a MAV_RESULT other than ACCEPTED)."""

    exit_code = 4

    def __init__(self, message: str, result: int | None = None) -> None:
        super().__init__(message)
        self.result = result


class MissionResultError(MissionError):
    """The vehicle answered with a MAV_MISSION_RESULT other than ACCEPTED.

    ``result`` holds the numeric code, ``result_name`` its common.xml name.
    """

    exit_code = 4
    result = mavlink.MAV_MISSION_ERROR

    def __init__(self, message: str, result: int | None = None) -> None:
        super().__init__(message)
        if result is not None:
            self.result = result

    @property
    def result_name(self) -> str:
        return RESULT_NAMES.get(self.result, f"MAV_MISSION_RESULT({self.result})")


def _result_class(name: str, code: int, meaning: str = "") -> type[MissionResultError]:
    """The exception class of one MAV_MISSION_RESULT; its docstring is the result's name and meaning."""
    doc = RESULT_NAMES[code] + (f": {meaning}" if meaning else ".")
    return type(name, (MissionResultError,), {"result": code, "__doc__": doc})


MissionGenericError = _result_class("MissionGenericError", mavlink.MAV_MISSION_ERROR, "generic error.")
MissionUnsupportedFrameError = _result_class(
    "MissionUnsupportedFrameError", mavlink.MAV_MISSION_UNSUPPORTED_FRAME, "the frame is not supported.")
MissionUnsupportedError = _result_class(
    "MissionUnsupportedError", mavlink.MAV_MISSION_UNSUPPORTED, "a command is not supported.")
MissionNoSpaceError = _result_class(
    "MissionNoSpaceError", mavlink.MAV_MISSION_NO_SPACE, "more items than the vehicle can store.")
MissionInvalidError = _result_class("MissionInvalidError", mavlink.MAV_MISSION_INVALID, "an invalid item.")
MissionInvalidParam1Error = _result_class("MissionInvalidParam1Error", mavlink.MAV_MISSION_INVALID_PARAM1)
MissionInvalidParam2Error = _result_class("MissionInvalidParam2Error", mavlink.MAV_MISSION_INVALID_PARAM2)
MissionInvalidParam3Error = _result_class("MissionInvalidParam3Error", mavlink.MAV_MISSION_INVALID_PARAM3)
MissionInvalidParam4Error = _result_class("MissionInvalidParam4Error", mavlink.MAV_MISSION_INVALID_PARAM4)
MissionInvalidParam5XError = _result_class(
    "MissionInvalidParam5XError", mavlink.MAV_MISSION_INVALID_PARAM5_X, "x / latitude out of range.")
MissionInvalidParam6YError = _result_class(
    "MissionInvalidParam6YError", mavlink.MAV_MISSION_INVALID_PARAM6_Y, "y / longitude out of range.")
MissionInvalidParam7Error = _result_class(
    "MissionInvalidParam7Error", mavlink.MAV_MISSION_INVALID_PARAM7, "z / altitude out of range.")
MissionInvalidSequenceError = _result_class(
    "MissionInvalidSequenceError", mavlink.MAV_MISSION_INVALID_SEQUENCE, "item out of sequence.")
MissionDeniedError = _result_class("MissionDeniedError", mavlink.MAV_MISSION_DENIED, "the vehicle refused.")
MissionCancelledError = _result_class(
    "MissionCancelledError", mavlink.MAV_MISSION_OPERATION_CANCELLED, "the transfer was cancelled.")

_BY_CODE = {cls.result: cls for cls in (
    MissionGenericError, MissionUnsupportedFrameError, MissionUnsupportedError, MissionNoSpaceError,
    MissionInvalidError, MissionInvalidParam1Error, MissionInvalidParam2Error, MissionInvalidParam3Error,
    MissionInvalidParam4Error, MissionInvalidParam5XError, MissionInvalidParam6YError,
    MissionInvalidParam7Error, MissionInvalidSequenceError, MissionDeniedError, MissionCancelledError)}


def error_for_result(result: int, message: str) -> MissionResultError:
    """The named exception for a MAV_MISSION_RESULT code (unknown codes give MissionResultError)."""
    cls = _BY_CODE.get(int(result))
    return cls(message) if cls is not None else MissionResultError(message, int(result))


class MissionFileWarning(UserWarning):
    """Something in a mission file was skipped or repaired (a survey item, an unknown version...)."""
