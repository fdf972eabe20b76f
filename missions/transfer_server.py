"""The vehicle's side of the MAVLink mission protocol, sans-I/O (used by ``sim`` and by tests).

:class:`MissionTransferServer` stores one plan per mission type (0 mission, 1 fence, 2 rally), answers
uploads (it drives them: MISSION_REQUEST_INT, re-requested every 250 ms), downloads (MISSION_COUNT, then
any MISSION_REQUEST_INT with MISSION_ITEM_INT and any legacy MISSION_REQUEST with a float MISSION_ITEM,
in whatever order asked), MISSION_CLEAR_ALL and MISSION_SET_CURRENT. See :mod:`missions.transfer` for
the example.

Behaviour, and why:

* The old plan is kept until the new one is fully received, validated and ACKed ("a new mission should
  be fully uploaded and accepted before the old mission is replaced"); any error, cancel or silence
  leaves it untouched.
* Items out of sequence are dropped and the expected one is asked for again at once (a repeated item
  means the client missed our request), unless we asked less than ``duplicate_window_s`` ago: then
  it is a network duplicate, and answering it would double the traffic for good.
* When the final ACK is lost the client resends its last item: we answer it with the ACK again (as PX4
  does), so the client needs no read-back.
* One upload at a time (like PX4): a MISSION_COUNT from another peer meanwhile gets
  ``MAV_MISSION_DENIED``; a new MISSION_COUNT from the same peer restarts its upload.
* The upload gives up after ``timeouts.silence_s`` (5 s, PX4's value) without a message from the peer,
  silently, so that a late ACK cannot abort the peer's next transfer.
* Messages addressed to another system or component are ignored (target 0 = broadcast is accepted).
* Items are checked one by one as they arrive (``check_item``) and as a whole at the end
  (``check_plan``); the first error is answered with its MAV_MISSION_RESULT and ends the upload.
  A MISSION_COUNT above ``max_items`` is answered with ``MAV_MISSION_NO_SPACE``.
* Two hooks for an ArduPilot-like vehicle: ``store_item`` rewrites each accepted item before it is
  stored (ArduPilot: :func:`missions.ardupilot_storage.stored_item`, and its own home at seq 0), and
  ``legacy_requests=True`` asks for items with MISSION_REQUEST (id 40) as ArduPilot 4.5 does, although
  the items still arrive as MISSION_ITEM_INT.
* MAV_CMD_DO_SET_MISSION_CURRENT arrives as a COMMAND_LONG and belongs to the vehicle's command handler;
  the server only takes the MISSION_SET_CURRENT message and reports :class:`SetCurrentRequested`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from missions.items import MISSION_TYPE_NAMES, ItemFieldError, MissionItem, renumber
from missions.protocol import (
    PlanAccepted,
    PlanCleared,
    SetCurrentRequested,
    Step,
    TransferTimeouts,
    UploadFailed,
    result_name,
)
from missions.validation import check_item, check_plan

__all__ = ["MissionTransferServer", "ItemCheck", "PlanCheck"]

ItemCheck = Callable[[MissionItem], int]
PlanCheck = Callable[[Sequence[MissionItem]], int]
#: The MAV_MISSION_RESULT for an item field that does not fit its wire type (INVALID_PARAM1..7).
_FIELD_RESULTS = {"param1": mavlink.MAV_MISSION_INVALID_PARAM1, "param2": mavlink.MAV_MISSION_INVALID_PARAM2,
                  "param3": mavlink.MAV_MISSION_INVALID_PARAM3, "param4": mavlink.MAV_MISSION_INVALID_PARAM4,
                  "x": mavlink.MAV_MISSION_INVALID_PARAM5_X, "y": mavlink.MAV_MISSION_INVALID_PARAM6_Y,
                  "z": mavlink.MAV_MISSION_INVALID_PARAM7}


@dataclass
class _Upload:
    peer: tuple[int, int]
    mission_type: int
    count: int
    items: list[MissionItem] = field(default_factory=list)
    last_rx_s: float = 0.0
    last_request_s: float = 0.0


@dataclass(frozen=True)
class _Finished:
    peer: tuple[int, int]
    mission_type: int
    count: int
    at_s: float


class MissionTransferServer:
    """Autopilot side of the mission protocol for one vehicle (``system_id``/``component_id``).

    Parameters
    ----------
    system_id, component_id
        Our ids; messages whose target is neither these nor 0 are ignored.
    timeouts
        ``item_s`` is the re-request period, ``silence_s`` the give-up time of an upload.
    max_items
        Largest plan accepted, one int for all types or ``{mission_type: n}``.
    check_item, check_plan
        Validation hooks returning a MAV_MISSION_RESULT (see :mod:`missions.validation`).
    mission_types
        The plan types this vehicle stores; others are answered ``MAV_MISSION_UNSUPPORTED``.
    store_item
        ``f(item) -> item`` applied to every item of an accepted plan before it is stored (None: as sent).
    legacy_requests
        Ask for items with MISSION_REQUEST instead of MISSION_REQUEST_INT.
    """

    def __init__(
        self,
        system_id: int = 1,
        component_id: int = 1,
        *,
        timeouts: TransferTimeouts | None = None,
        max_items: int | Mapping[int, int] = 5000,
        check_item: ItemCheck | None = check_item,
        check_plan: PlanCheck | None = check_plan,
        mission_types: Iterable[int] = (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_FENCE,
                                        mavlink.MAV_MISSION_TYPE_RALLY),
        store_item: Callable[[MissionItem], MissionItem] | None = None,
        legacy_requests: bool = False,
    ) -> None:
        self.system_id = system_id
        self.component_id = component_id
        self.timeouts = timeouts or TransferTimeouts()
        self._max_items = max_items
        self._check_item = check_item
        self._check_plan = check_plan
        self.mission_types = tuple(mission_types)
        self._store_item = store_item
        self._legacy_requests = legacy_requests
        self._plans: dict[int, tuple[MissionItem, ...]] = {t: () for t in self.mission_types}
        self._plan_ids: dict[int, int] = {t: 0 for t in self.mission_types}
        self._next_plan_id = 1
        self._upload: _Upload | None = None
        self._finished: _Finished | None = None

    # -- storage ------------------------------------------------------------------------------
    def plan(self, mission_type: int = 0) -> tuple[MissionItem, ...]:
        """The stored plan of a type (items as received; empty if none)."""
        return self._plans[mission_type]

    def plan_id(self, mission_type: int = 0) -> int:
        """Id of the stored plan of a type (0 = never set), new with every accepted upload or clear."""
        return self._plan_ids[mission_type]

    def set_plan(self, items: Iterable[MissionItem], mission_type: int = 0) -> int:
        """Store a plan directly (no protocol; for a vehicle that boots with a mission). Returns its id."""
        self._plans[mission_type] = renumber(items, mission_type)
        return self._new_plan_id(mission_type)

    @property
    def busy(self) -> bool:
        """True while an upload is being received."""
        return self._upload is not None

    def max_items(self, mission_type: int) -> int:
        if isinstance(self._max_items, Mapping):
            return int(self._max_items.get(mission_type, 0))
        return int(self._max_items)

    # -- protocol -----------------------------------------------------------------------------
    def handle(self, msg, now_s: float) -> Step:
        """Feed one received message; returns replies (addressed to the sender) and events."""
        step = Step()
        kind = msg.get_type()
        handler = self._HANDLERS.get(kind)
        if handler is None or not self._addressed_to_us(msg):
            return step
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        handler(self, msg, peer, now_s, step)
        return step

    def poll(self, now_s: float) -> Step:
        """Advance timers: re-request the expected item, or give up on a silent peer."""
        step = Step()
        up = self._upload
        if up is None:
            return step
        if now_s >= up.last_rx_s + self.timeouts.silence_s:
            self._fail(step, None, f"no message from {up.peer} for {self.timeouts.silence_s:g} s")
        elif now_s >= up.last_request_s + self.timeouts.item_s:
            self._request_next(step, now_s)
        return step

    def next_deadline(self) -> float | None:
        """Time at which :meth:`poll` has something to do (None when idle)."""
        up = self._upload
        if up is None:
            return None
        return min(up.last_request_s + self.timeouts.item_s, up.last_rx_s + self.timeouts.silence_s)

    # -- handlers -----------------------------------------------------------------------------
    def _on_count(self, msg, peer, now_s, step: Step) -> None:
        mtype = int(msg.mission_type)
        up = self._upload
        if mtype not in self._plans:
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype))
            return
        if up is not None and up.peer != peer:
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_DENIED, mtype))
            return
        if up is not None and up.mission_type == mtype and up.count == msg.count and not up.items:
            up.last_rx_s = now_s  # our first request was lost: ask again
            self._request_next(step, now_s)
            return
        if up is not None:
            self._fail(step, None, "restarted by a new MISSION_COUNT", reply=False)
        if msg.count > self.max_items(mtype):
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_NO_SPACE, mtype))
            step.events.append(UploadFailed(mtype, mavlink.MAV_MISSION_NO_SPACE,
                                            f"{msg.count} items > {self.max_items(mtype)}", peer))
            return
        if msg.count == 0:
            self._clear(mtype, peer, step)
            return
        self._upload = _Upload(peer, mtype, int(msg.count), last_rx_s=now_s)
        self._finished = None
        self._request_next(step, now_s)

    def _on_item(self, msg, peer, now_s, step: Step) -> None:
        up = self._upload
        if up is None or up.peer != peer or up.mission_type != int(msg.mission_type):
            done = self._finished
            if (done is not None and done.peer == peer and done.mission_type == int(msg.mission_type)
                    and msg.seq == done.count - 1 and now_s - done.at_s < self.timeouts.silence_s):
                step.messages.append(self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, done.mission_type))
            return
        up.last_rx_s = now_s
        if msg.seq != len(up.items):
            if now_s >= up.last_request_s + self.timeouts.duplicate_window_s:
                self._request_next(step, now_s)  # the client missed our request: ask again at once
            return
        try:
            item = MissionItem.from_message(msg, mission_type=up.mission_type)
        except ItemFieldError as exc:  # e.g. an infinite altitude: refuse it, as PX4 and ArduPilot do
            code = _FIELD_RESULTS.get(exc.field, mavlink.MAV_MISSION_INVALID)
            self._fail(step, code, f"item {msg.seq} rejected: {exc} ({result_name(code)})")
            return
        code = self._check_item(item) if self._check_item is not None else mavlink.MAV_MISSION_ACCEPTED
        if code != mavlink.MAV_MISSION_ACCEPTED:
            self._fail(step, code, f"item {item.seq} rejected: {result_name(code)}")
            return
        up.items.append(item)
        if len(up.items) < up.count:
            self._request_next(step, now_s)
            return
        items = tuple(up.items)
        code = self._check_plan(items) if self._check_plan is not None else mavlink.MAV_MISSION_ACCEPTED
        if code != mavlink.MAV_MISSION_ACCEPTED:
            self._fail(step, code, f"plan rejected: {result_name(code)}")
            return
        self._upload = None
        if self._store_item is not None:
            items = tuple(self._store_item(i) for i in items)
        self._plans[up.mission_type] = items
        plan_id = self._new_plan_id(up.mission_type)
        self._finished = _Finished(peer, up.mission_type, up.count, now_s)
        step.messages.append(self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, up.mission_type))
        step.events.append(PlanAccepted(up.mission_type, items, plan_id, peer))

    def _on_request_list(self, msg, peer, now_s, step: Step) -> None:
        mtype = int(msg.mission_type)
        if mtype not in self._plans:
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype))
            return
        step.messages.append(mavlink.MAVLink_mission_count_message(
            peer[0], peer[1], len(self._plans[mtype]), mtype))

    def _on_request(self, msg, peer, now_s, step: Step) -> None:
        mtype = int(msg.mission_type)
        plan = self._plans.get(mtype)
        if plan is None:
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype))
            return
        if not 0 <= msg.seq < len(plan):
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype))
            return
        item = plan[msg.seq]
        if msg.get_type() == "MISSION_REQUEST_INT":
            step.messages.append(item.to_message(*peer))
        else:
            step.messages.append(item.to_legacy_message(*peer))

    def _on_ack(self, msg, peer, now_s, step: Step) -> None:
        up = self._upload
        if up is not None and up.peer == peer and up.mission_type == int(msg.mission_type):
            if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                self._fail(step, None, f"cancelled by the peer ({result_name(msg.type)})", reply=False)

    def _on_clear(self, msg, peer, now_s, step: Step) -> None:
        mtype = int(msg.mission_type)
        types = self.mission_types if mtype == mavlink.MAV_MISSION_TYPE_ALL else (mtype,)
        if mtype != mavlink.MAV_MISSION_TYPE_ALL and mtype not in self._plans:
            step.messages.append(self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype))
            return
        up = self._upload
        if up is not None and up.mission_type in types:
            self._fail(step, None, "cancelled by MISSION_CLEAR_ALL", reply=False)
        for t in types:
            self._plans[t] = ()
            step.events.append(PlanCleared(t, self._new_plan_id(t), peer))
        step.messages.append(self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, mtype))

    def _on_set_current(self, msg, peer, now_s, step: Step) -> None:
        if 0 <= msg.seq < len(self._plans.get(0, ())):
            step.events.append(SetCurrentRequested(int(msg.seq), peer))
        else:
            text = f"set current: no mission item {msg.seq}".encode()
            step.messages.append(mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_WARNING, text))

    _HANDLERS = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item,
        "MISSION_ITEM": _on_item,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request,
        "MISSION_REQUEST": _on_request,
        "MISSION_ACK": _on_ack,
        "MISSION_CLEAR_ALL": _on_clear,
        "MISSION_SET_CURRENT": _on_set_current,
    }

    # -- internals ----------------------------------------------------------------------------
    def _addressed_to_us(self, msg) -> bool:
        return (getattr(msg, "target_system", 0) in (0, self.system_id)
                and getattr(msg, "target_component", 0) in (0, self.component_id))

    def _ack(self, peer, result: int, mission_type: int):
        return mavlink.MAVLink_mission_ack_message(peer[0], peer[1], result, mission_type)

    def _request_next(self, step: Step, now_s: float) -> None:
        up = self._upload
        request = (mavlink.MAVLink_mission_request_message if self._legacy_requests
                   else mavlink.MAVLink_mission_request_int_message)
        step.messages.append(request(up.peer[0], up.peer[1], len(up.items), up.mission_type))
        up.last_request_s = now_s

    def _fail(self, step: Step, result: int | None, detail: str, reply: bool = True) -> None:
        up = self._upload
        self._upload = None
        if result is not None and reply:
            step.messages.append(self._ack(up.peer, result, up.mission_type))
        name = MISSION_TYPE_NAMES.get(up.mission_type, up.mission_type)
        step.events.append(UploadFailed(up.mission_type, result, f"{name} upload: {detail}", up.peer))

    def _clear(self, mtype: int, peer, step: Step) -> None:
        self._plans[mtype] = ()
        step.messages.append(self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, mtype))
        step.events.append(PlanCleared(mtype, self._new_plan_id(mtype), peer))

    def _new_plan_id(self, mission_type: int) -> int:
        self._plan_ids[mission_type] = self._next_plan_id
        self._next_plan_id += 1
        return self._plan_ids[mission_type]
