"""Vocabulary shared by both sides of the mission transfer: timeouts, steps, events, message tests.

The state machines in :mod:`missions.transfer_client` and :mod:`missions.transfer_server` return a
:class:`Step` from every ``handle(msg, now_s)`` and ``poll(now_s)``: the pymavlink messages to send (not
packed, not sent: the caller's transport packs them with its own system/component id) and the events
that happened. Times are seconds on any monotonic clock the caller chooses.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from missions.errors import (
    RESULT_NAMES,
    MissionCancelledError,
    MissionError,
    MissionProtocolError,
    MissionTimeoutError,
    error_for_result,
)
from missions.items import MISSION_TYPE_NAMES, MissionItem

__all__ = [
    "TransferTimeouts",
    "Step",
    "TransferOp",
    "FailReason",
    "TransferProgress",
    "TransferDone",
    "TransferFailed",
    "PlanAccepted",
    "PlanCleared",
    "UploadFailed",
    "SetCurrentRequested",
    "MISSION_MESSAGE_TYPES",
    "result_name",
]

#: The message types the mission protocol uses (what a transport should feed to ``handle``).
MISSION_MESSAGE_TYPES = frozenset({
    "MISSION_COUNT", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ITEM_INT", "MISSION_ITEM",
    "MISSION_ACK", "MISSION_REQUEST_LIST", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT",
    "MISSION_CURRENT", "COMMAND_ACK",
})


def result_name(code: int) -> str:
    """``MAV_MISSION_RESULT`` code -> its common.xml name."""
    return RESULT_NAMES.get(int(code), f"MAV_MISSION_RESULT({code})")


@dataclass(frozen=True)
class TransferTimeouts:
    """Timers of a transfer, seconds.

    ``default_s`` (1.5 s) and ``max_retries`` (5) are the spec's values for the opening message
    (MISSION_COUNT, MISSION_REQUEST_LIST, MISSION_CLEAR_ALL, set-current) and the final ACK; ``item_s``
    (0.25 s) is the spec's per-item timeout: a silent peer gets the last item (or request) again.

    Choice, against a literal "5 retries per item": during the item phase we give up only after
    ``silence_s`` without *any* mission message from the peer (PX4's 5 s). A peer that keeps asking is
    alive, and counting repetitions instead is what makes MAVSDK fail most uploads at 30 % loss
    (reference note "lossy-mission-upload").

    ``resend_s`` (0.125 s): during an upload the vehicle drives and the spec gives the ground station
    no timer of its own; we resend our last item after this much silence, half the vehicle's period, so
    a lost exchange costs about 0.125 s instead of 0.25 s (100 items at 30 % loss both ways: 14 s
    instead of 23 s in the in-memory model).

    Duplicates: a request for the item we answered less than ``duplicate_window_s`` ago, and (server
    side) an old item arriving less than that after our last request, are taken as network duplicates
    and not answered; answering them makes every duplicate permanent and the traffic grow without bound.
    """

    default_s: float = 1.5
    item_s: float = 0.25
    max_retries: int = 5
    silence_s: float = 5.0
    resend_s: float = 0.125
    duplicate_window_s: float = 0.05


@dataclass
class Step:
    """What one ``handle`` / ``poll`` call produced: messages to send, then events, in order."""

    messages: list = field(default_factory=list)
    events: list = field(default_factory=list)

    def extend(self, other: Step) -> Step:
        self.messages.extend(other.messages)
        self.events.extend(other.events)
        return self


class TransferOp(enum.Enum):
    UPLOAD = "upload"
    DOWNLOAD = "download"
    CLEAR = "clear"
    SET_CURRENT = "set_current"


class FailReason(enum.Enum):
    RESULT = "result"  # the vehicle answered a MAV_MISSION_RESULT error
    TIMEOUT = "timeout"  # the vehicle stopped answering
    PROTOCOL = "protocol"  # the vehicle broke the protocol
    CANCELLED = "cancelled"  # we cancelled


@dataclass(frozen=True)
class TransferProgress:
    """Client side: ``done`` of ``total`` items transferred (upload: sent once; download: received)."""

    op: TransferOp
    mission_type: int
    done: int
    total: int


@dataclass(frozen=True)
class TransferDone:
    """Client side: the operation succeeded. ``items`` is the downloaded plan (download only)."""

    op: TransferOp
    mission_type: int
    items: tuple[MissionItem, ...] | None = None


@dataclass(frozen=True)
class TransferFailed:
    """Client side: the operation failed; :meth:`error` gives the named exception.

    ``items_all_sent`` is True when an upload had sent every item once before it failed (the vehicle
    may then hold the plan although its ACK was lost: the caller can read it back).
    """

    op: TransferOp
    mission_type: int
    reason: FailReason
    result: int | None = None
    detail: str = ""
    items_all_sent: bool = False

    def error(self) -> MissionError:
        what = f"{self.op.value} of {MISSION_TYPE_NAMES.get(self.mission_type, self.mission_type)}"
        text = f"{what} failed: {self.detail}" if self.detail else f"{what} failed"
        if self.reason is FailReason.RESULT and self.result is not None:
            name = result_name(self.result)
            return error_for_result(self.result, text if name in text else f"{text} ({name})")
        if self.reason is FailReason.TIMEOUT:
            return MissionTimeoutError(text)
        if self.reason is FailReason.CANCELLED:
            return MissionCancelledError(text)
        return MissionProtocolError(text)


@dataclass(frozen=True)
class PlanAccepted:
    """Server side: a plan was fully received, validated, stored and acknowledged.

    ``plan_id`` increases with every stored plan of any type (a stand-in for MAVLink's opaque ids).
    """

    mission_type: int
    items: tuple[MissionItem, ...]
    plan_id: int
    peer: tuple[int, int]


@dataclass(frozen=True)
class PlanCleared:
    """Server side: a plan type was cleared (MISSION_CLEAR_ALL, or an upload of 0 items)."""

    mission_type: int
    plan_id: int
    peer: tuple[int, int]


@dataclass(frozen=True)
class UploadFailed:
    """Server side: an upload was abandoned; the previous plan is kept. ``result`` is what we answered
    (None when the peer went silent or cancelled)."""

    mission_type: int
    result: int | None
    detail: str
    peer: tuple[int, int]


@dataclass(frozen=True)
class SetCurrentRequested:
    """Server side: a MISSION_SET_CURRENT for a valid seq; the vehicle should jump there and broadcast
    MISSION_CURRENT (the protocol has no ACK for it)."""

    seq: int
    peer: tuple[int, int]
