"""The ground station's side of the MAVLink mission protocol, sans-I/O.

:class:`MissionClientTransfer` runs one operation at a time against one vehicle (``target_system``,
``target_component``): upload, download, clear, set-current, for the mission, fence and rally types.
Start an operation with ``start_*`` (returns the first :class:`~missions.protocol.Step`), then feed every
received message to :meth:`~MissionClientTransfer.handle` and call :meth:`~MissionClientTransfer.poll`
when :meth:`~MissionClientTransfer.next_deadline` passes. The operation ends with exactly one
``TransferDone`` or ``TransferFailed`` event. See :mod:`missions.transfer` for the example.

Behaviour, and why:

* Upload: MISSION_COUNT is resent every ``default_s`` (1.5 s, up to ``max_retries`` = 5) until the first
  request arrives. Each MISSION_REQUEST_INT, and each legacy MISSION_REQUEST, is answered with the
  MISSION_ITEM_INT asked for, whatever its order, repeated requests included (but not a copy of the
  request answered within ``duplicate_window_s``). While the vehicle is silent for ``resend_s``
  (0.125 s) we resend the last item sent: the vehicle then re-asks or re-ACKs, so a lost request or a
  lost final ACK costs one period. We give up after ``silence_s`` without a message.
* An ACCEPTED ACK before every item was sent once is a protocol error (as in MAVSDK); any other
  MAV_MISSION_RESULT fails with that code (``TransferFailed.error()`` gives the named exception).
* Download: MISSION_REQUEST_LIST (resent like MISSION_COUNT), then MISSION_REQUEST_INT for each item in
  order, re-requested every ``item_s``; both MISSION_ITEM_INT and legacy float MISSION_ITEM are taken;
  the final MISSION_ACK ACCEPTED is sent by us (the side that received the data).
* Clear: MISSION_CLEAR_ALL resent every ``default_s`` until its ACK.
* Set current: MAV_CMD_DO_SET_MISSION_CURRENT (COMMAND_LONG) or, with ``set_current_message=True``, the
  older MISSION_SET_CURRENT; success is the vehicle's MISSION_CURRENT showing the seq (the spec has no
  ACK for it); a COMMAND_ACK refusal fails with ``MAV_MISSION_DENIED``.
* Only messages from the target (component 0 = any) addressed to us or to everyone are used.
"""

from __future__ import annotations

from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionError
from missions.items import MAX_PLAN_ITEMS, MISSION_TYPE_NAMES, ItemFieldError, MissionItem
from missions.protocol import (
    FailReason,
    Step,
    TransferDone,
    TransferFailed,
    TransferOp,
    TransferProgress,
    TransferTimeouts,
    result_name,
)

__all__ = ["MissionClientTransfer"]



class MissionClientTransfer:
    """Client side of the mission protocol for one vehicle; one operation at a time.

    ``own_system`` / ``own_component`` are our ids as the transport sends them (only used to drop
    replies meant for someone else); ``target_system`` / ``target_component`` address the vehicle.
    """

    def __init__(
        self,
        target_system: int = 1,
        target_component: int = 1,
        *,
        own_system: int = 255,
        own_component: int = 190,
        timeouts: TransferTimeouts | None = None,
        set_current_message: bool = False,
    ) -> None:
        self.target_system = target_system
        self.target_component = target_component
        self.own_system = own_system
        self.own_component = own_component
        self.timeouts = timeouts or TransferTimeouts()
        self.set_current_message = set_current_message
        self._op: TransferOp | None = None
        self._mtype = mavlink.MAV_MISSION_TYPE_MISSION
        self._opening = None  # message resent until the first answer
        self._retries = 0
        self._last_tx_s = 0.0
        self._last_rx_s = 0.0
        self._answered = False  # the opening message got its first answer
        self._items: list[MissionItem] = []  # upload: what we send; download: what we got
        self._count = 0
        self._sent_max = -1
        self._last_sent: int | None = None
        self._answered_s = -1e9  # when we last answered a request (duplicate filter)
        self._set_seq = 0

    # -- state --------------------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self._op is not None

    @property
    def op(self) -> TransferOp | None:
        return self._op

    @property
    def mission_type(self) -> int:
        return self._mtype

    def next_deadline(self) -> float | None:
        """When :meth:`poll` should next be called (None when idle)."""
        if self._op is None:
            return None
        if not self._answered or self._op in (TransferOp.CLEAR, TransferOp.SET_CURRENT):
            return self._last_tx_s + self.timeouts.default_s
        period = self.timeouts.resend_s if self._op is TransferOp.UPLOAD else self.timeouts.item_s
        return min(self._last_tx_s + period, self._last_rx_s + self.timeouts.silence_s)

    # -- starting operations ------------------------------------------------------------------
    def start_upload(self, items: Sequence[MissionItem], now_s: float, mission_type: int | None = None) -> Step:
        """Upload a plan. Items must have seq 0..n-1 and one ``mission_type`` (taken from them when
        ``mission_type`` is None; 0 for an empty list). An empty upload clears that type."""
        items = list(items)
        mtype = (items[0].mission_type if items else 0) if mission_type is None else mission_type
        if len(items) > MAX_PLAN_ITEMS:
            raise MissionError(f"upload: {len(items)} items; MISSION_COUNT holds at most {MAX_PLAN_ITEMS}")
        for i, item in enumerate(items):
            if item.seq != i:
                raise MissionError(f"upload: item {i} has seq {item.seq}; items must be numbered 0..n-1")
            if item.mission_type != mtype:
                raise MissionError(f"upload: item {i} has mission_type {item.mission_type}, not {mtype}")
        self._begin(TransferOp.UPLOAD, mtype, now_s)
        self._items, self._count = items, len(items)
        self._opening = mavlink.MAVLink_mission_count_message(*self._target, len(items), mtype)
        return self._send_opening(now_s)

    def start_download(self, mission_type: int, now_s: float) -> Step:
        """Download the plan of a type; ends with ``TransferDone.items``."""
        self._begin(TransferOp.DOWNLOAD, mission_type, now_s)
        self._opening = mavlink.MAVLink_mission_request_list_message(*self._target, mission_type)
        return self._send_opening(now_s)

    def start_clear(self, mission_type: int, now_s: float) -> Step:
        """Clear a plan type (255 = all)."""
        self._begin(TransferOp.CLEAR, mission_type, now_s)
        self._opening = mavlink.MAVLink_mission_clear_all_message(*self._target, mission_type)
        return self._send_opening(now_s)

    def start_set_current(self, seq: int, now_s: float) -> Step:
        """Make mission item ``seq`` the current one; done when MISSION_CURRENT shows it."""
        self._begin(TransferOp.SET_CURRENT, 0, now_s)
        self._set_seq = int(seq)
        if self.set_current_message:
            self._opening = mavlink.MAVLink_mission_set_current_message(*self._target, seq)
        else:
            self._opening = mavlink.MAVLink_command_long_message(
                *self._target, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 0, float(seq), 0, 0, 0, 0, 0, 0)
        return self._send_opening(now_s)

    def cancel(self, now_s: float) -> Step:
        """Abandon the operation: tell the vehicle (MISSION_ACK OPERATION_CANCELLED) and report it."""
        step = Step()
        if self._op is None:
            return step
        if self._op in (TransferOp.UPLOAD, TransferOp.DOWNLOAD):
            step.messages.append(self._ack(mavlink.MAV_MISSION_OPERATION_CANCELLED))
        return self._finish_failed(step, FailReason.CANCELLED, detail="cancelled by the caller")

    # -- driving ------------------------------------------------------------------------------
    def handle(self, msg, now_s: float) -> Step:
        """Feed one received message; returns what to send and what happened."""
        step = Step()
        if self._op is None or not self._from_target(msg):
            return step
        kind = msg.get_type()
        if self._op is TransferOp.SET_CURRENT:
            self._handle_set_current(msg, kind, step)
            return step
        if kind not in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT",
                        "MISSION_ITEM_INT", "MISSION_ITEM"):
            return step
        if int(msg.mission_type) != self._mtype and not (
                self._op is TransferOp.CLEAR and self._mtype == mavlink.MAV_MISSION_TYPE_ALL):
            return step
        self._last_rx_s = now_s
        if self._op is TransferOp.UPLOAD:
            self._handle_upload(msg, kind, now_s, step)
        elif self._op is TransferOp.DOWNLOAD:
            self._handle_download(msg, kind, now_s, step)
        elif kind == "MISSION_ACK":
            self._finish_by_ack(msg, step)
        return step

    def poll(self, now_s: float) -> Step:
        """Advance the timers: resend, or fail after the retries / the silence."""
        step = Step()
        if self._op is None:
            return step
        if not self._answered or self._op in (TransferOp.CLEAR, TransferOp.SET_CURRENT):
            if now_s >= self._last_tx_s + self.timeouts.default_s:
                if self._retries >= self.timeouts.max_retries:
                    what = self._opening.get_type()
                    return self._finish_failed(
                        step, FailReason.TIMEOUT,
                        detail=f"no answer to {what} after {self._retries + 1} tries")
                self._retries += 1
                step.messages.append(self._opening)
                self._last_tx_s = now_s
            return step
        if now_s >= self._last_rx_s + self.timeouts.silence_s:
            where = (f"after item {self._last_sent} of {self._count}" if self._op is TransferOp.UPLOAD
                     else f"at item {len(self._items)} of {self._count}")
            return self._finish_failed(step, FailReason.TIMEOUT,
                                       detail=f"vehicle silent for {self.timeouts.silence_s:g} s {where}")
        period = self.timeouts.resend_s if self._op is TransferOp.UPLOAD else self.timeouts.item_s
        if now_s >= self._last_tx_s + period:
            if self._op is TransferOp.UPLOAD and self._last_sent is not None:
                step.messages.append(self._items[self._last_sent].to_message(*self._target))
            elif self._op is TransferOp.DOWNLOAD:
                step.messages.append(self._request(len(self._items)))
            self._last_tx_s = now_s
        return step

    # -- per operation ------------------------------------------------------------------------
    def _handle_upload(self, msg, kind: str, now_s: float, step: Step) -> None:
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            seq = int(msg.seq)
            if not 0 <= seq < self._count:
                return  # a leftover of an older, longer transfer
            self._answered = True
            if seq == self._last_sent and now_s < self._answered_s + self.timeouts.duplicate_window_s:
                return  # a duplicate of the request we just answered
            step.messages.append(self._items[seq].to_message(*self._target))
            self._last_sent, self._last_tx_s, self._answered_s = seq, now_s, now_s
            if seq > self._sent_max:
                self._sent_max = seq
                step.events.append(TransferProgress(self._op, self._mtype, seq + 1, self._count))
        elif kind == "MISSION_ACK":
            if msg.type == mavlink.MAV_MISSION_ACCEPTED and self._count > 0 and not self._answered:
                return  # a late re-ACK of the previous upload: nothing of this one was asked for yet
            if msg.type == mavlink.MAV_MISSION_ACCEPTED and self._sent_max < self._count - 1:
                self._finish_failed(step, FailReason.PROTOCOL,
                                    detail=f"ACCEPTED after {self._sent_max + 1} of {self._count} items")
            else:
                self._finish_by_ack(msg, step)

    def _handle_download(self, msg, kind: str, now_s: float, step: Step) -> None:
        if kind == "MISSION_COUNT" and not self._answered:
            self._answered = True
            self._count = int(msg.count)
            if self._count == 0:
                step.messages.append(self._ack(mavlink.MAV_MISSION_ACCEPTED))
                self._finish_done(step, items=())
                return
            step.messages.append(self._request(0))
            self._last_tx_s = now_s
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and self._answered:
            if int(msg.seq) != len(self._items):
                return
            try:
                item = MissionItem.from_message(msg, mission_type=self._mtype)
            except ItemFieldError as exc:
                step.messages.append(self._ack(mavlink.MAV_MISSION_INVALID))
                self._finish_failed(step, FailReason.PROTOCOL, detail=f"the vehicle sent an item that does not "
                                    f"fit MISSION_ITEM_INT: {exc}")
                return
            self._items.append(item)
            step.events.append(TransferProgress(self._op, self._mtype, len(self._items), self._count))
            if len(self._items) == self._count:
                step.messages.append(self._ack(mavlink.MAV_MISSION_ACCEPTED))
                self._finish_done(step, items=tuple(self._items))
                return
            step.messages.append(self._request(len(self._items)))
            self._last_tx_s = now_s
        elif kind == "MISSION_ACK" and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            self._finish_by_ack(msg, step)

    def _handle_set_current(self, msg, kind: str, step: Step) -> None:
        if kind == "MISSION_CURRENT" and int(msg.seq) == self._set_seq:
            self._finish_done(step)
        elif (kind == "COMMAND_ACK" and msg.command == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT
              and msg.result not in (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_IN_PROGRESS)):
            self._finish_failed(step, FailReason.RESULT, mavlink.MAV_MISSION_DENIED,
                                detail=f"COMMAND_ACK result {msg.result} for seq {self._set_seq}")

    # -- helpers ------------------------------------------------------------------------------
    @property
    def _target(self) -> tuple[int, int]:
        return (self.target_system, self.target_component)

    def _begin(self, op: TransferOp, mission_type: int, now_s: float) -> None:
        if self._op is not None:
            raise MissionError(f"a {self._op.value} is already running on system {self.target_system}")
        self._op, self._mtype = op, int(mission_type)
        self._retries, self._answered = 0, False
        self._items, self._count, self._sent_max, self._last_sent = [], 0, -1, None
        self._answered_s = -1e9
        self._last_rx_s = now_s

    def _send_opening(self, now_s: float) -> Step:
        self._last_tx_s = now_s
        return Step(messages=[self._opening])

    def _from_target(self, msg) -> bool:
        if msg.get_srcSystem() != self.target_system:
            return False
        if self.target_component not in (0, msg.get_srcComponent()):
            return False
        return (getattr(msg, "target_system", 0) in (0, self.own_system)
                and getattr(msg, "target_component", 0) in (0, self.own_component))

    def _request(self, seq: int):
        return mavlink.MAVLink_mission_request_int_message(*self._target, seq, self._mtype)

    def _ack(self, result: int):
        return mavlink.MAVLink_mission_ack_message(*self._target, result, self._mtype)

    def _finish_by_ack(self, msg, step: Step) -> None:
        if msg.type == mavlink.MAV_MISSION_ACCEPTED:
            self._finish_done(step)
        else:
            self._finish_failed(step, FailReason.RESULT, int(msg.type),
                                detail=f"vehicle answered {result_name(msg.type)}")

    def _finish_done(self, step: Step, items: tuple[MissionItem, ...] | None = None) -> Step:
        step.events.append(TransferDone(self._op, self._mtype, items))
        self._op = None
        return step

    def _finish_failed(self, step: Step, reason: FailReason, result: int | None = None,
                       detail: str = "") -> Step:
        all_sent = self._op is TransferOp.UPLOAD and self._sent_max >= self._count - 1
        name = MISSION_TYPE_NAMES.get(self._mtype, self._mtype)
        step.events.append(TransferFailed(self._op, self._mtype, reason, result,
                                          f"{detail} (system {self.target_system}, {name})", all_sent))
        self._op = None
        return step
