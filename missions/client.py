"""The mission-protocol client: one :class:`MissionClient` per MAVLink connection, any number of vehicles.

Each vehicle (system id) on the connection gets its own :class:`~missions.transfer.MissionClientTransfer`;
the connection's reader thread drives them all, so 100 vehicles upload at once from one process. Every
operation has a ``*_async`` form returning a :class:`concurrent.futures.Future` (``await
asyncio.wrap_future(f)`` in asyncio code) and a blocking form; both are thread-safe. One transfer at a
time per vehicle (a second one raises :class:`~missions.errors.MissionError`).

Upload, and why it is built this way (see the reference note on lossy uploads):

* Items go through the vehicle's :class:`~missions.autopilot.AutopilotProfile` (ArduPilot's home at
  seq 0 added on upload, removed on download).
* If the transfer times out after every item was sent once, the final ACK may be all that was lost: we
  read the plan back and call the upload good if it matches.
* After a failed upload we send MISSION_ACK(OPERATION_CANCELLED) so that the vehicle stops its side at
  once and its leftover requests cannot leak into the next upload.
* ``verify=True`` downloads the plan after the ACK and raises :class:`~missions.errors.MissionVerifyError`
  naming the first item that differs from what the vehicle should store (its profile's
  :meth:`~missions.autopilot.AutopilotProfile.as_stored`: ArduPilot reads unused parameters back as 0).
* A vehicle that is not ready (ArduPilot while booting answers MISSION_COUNT with NO_SPACE and the
  STATUSTEXT "Only 0 items are supported", ``MissionItemProtocol::handle_mission_count``) gets the
  count again every ``ready_retry_s`` until ``ready_timeout_s``, reported through ``waiting(text,
  seconds_left)``; then :class:`~missions.errors.MissionNotReadyError` "vehicle not ready: <its text>".
  A vehicle that says it supports N > 0 items fails at once with NO_SPACE and its text.

Flying: :meth:`MissionClient.start_flight` starts an uploaded mission the way each family wants it (PX4:
arm, AUTO.MISSION; ArduCopter: GUIDED, arm, AUTO, MAV_CMD_MISSION_START, and EXTENDED_SYS_STATE asked
for); :meth:`MissionClient.follow` ends with the mission, or fails with
:class:`~missions.errors.MissionFlightError` as soon as :class:`~missions.flight_watch.FlightWatch`
sees a failsafe, a fence breach, a failure or a landing the vehicle reports, or a disarm.

Progress callbacks, ``progress(done, total)`` for transfers and ``progress(MissionProgress)`` for
:meth:`MissionClient.follow`, run in the reader thread: keep them short.

>>> with MissionClient("udpin:127.0.0.1:14540") as client:          # doctest: +SKIP
...     sysid = client.wait_vehicle()
...     client.upload(path_to_mission(path, world.origin), verify=True)
...     client.arm(); client.start_mission(); client.follow(timeout_s=600)
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future

from pymavlink.dialects.v20 import common as mavlink

from missions.autopilot import AutopilotProfile, profile_for
from missions.client_flight import FlightCommands
from missions.client_state import TransferProgressCallback, VehicleSession
from missions.connection import MavlinkConnection
from missions.errors import (
    MissionConnectionError,
    MissionError,
    MissionNoSpaceError,
    MissionNotReadyError,
    MissionVerifyError,
)
from missions.items import MISSION_TYPE_NAMES, MissionItem, items_match
from missions.modes import is_armed
from missions.plan_file import MissionPlan
from missions.progress import MissionProgress
from missions.protocol import FailReason, Step, TransferDone, TransferFailed, TransferProgress, TransferTimeouts
from missions.transfer import MissionClientTransfer

__all__ = ["MissionClient", "MissionProgress"]

#: what "clear all" clears, one type after the other (see MissionClient.clear_async)
_EACH_TYPE = [mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY]


_CAPACITY_TEXT = re.compile(r"Only (\d+) items are supported")


class MissionClient(FlightCommands):
    """Mission operations for the vehicles on one MAVLink connection (string or open connection).

    ``system`` arguments default to the only vehicle heard (waiting up to 10 s for one);
    ``target_component`` is the autopilot's component id (1, MAV_COMP_ID_AUTOPILOT1).
    ``command_timeout_s`` / ``command_retries`` pace COMMAND_LONG (MAVSDK's 0.5 s and 1 + 3 tries).
    """

    def __init__(self, connection: str | MavlinkConnection, *, source_system: int = 255,
                 source_component: int = 190, target_component: int = 1,
                 timeouts: TransferTimeouts | None = None, command_timeout_s: float = 0.5,
                 command_retries: int = 3, signing_key: bytes | None = None) -> None:
        if isinstance(connection, MavlinkConnection):
            self.conn, self._owns_conn = connection, False
        else:
            self.conn = MavlinkConnection(connection, source_system=source_system,
                                          source_component=source_component, signing_key=signing_key)
            self._owns_conn = True
        self.timeouts = timeouts or TransferTimeouts()
        self.target_component = target_component
        self.command_timeout_s, self.command_retries = command_timeout_s, command_retries
        self._vehicles: dict[int, VehicleSession] = {}
        self.conn.subscribe(self._on_message)
        self.conn.add_ticker(self._on_tick)
        self.conn.on_failure(self._on_failure)

    def __enter__(self) -> MissionClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop; pending operations fail with MissionError. Closes the connection if we opened it."""
        with self.conn.lock:
            for v in self._vehicles.values():
                self._fail_pending(v, MissionError(f"client closed (system {v.system})"))
        if self._owns_conn:
            self.conn.close()

    def _fail_pending(self, v: VehicleSession, exc: MissionError) -> None:
        """Fail every operation pending on a vehicle (transfer, command, retry, followers); lock held."""
        fut, v.future, v.progress, v.retry, v.watch = v.future, None, None, None, None
        command, v.command = v.command, None
        if v.transfer.busy:
            v.transfer.cancel(time.monotonic())  # its messages are not sent: the link is suspect
        for f in [fut] + [command["future"] for command in [command] if command]:
            if f is not None and not f.done():
                f.set_exception(exc)
        v.tracker.fail_all(exc)

    def _on_failure(self, exc: BaseException) -> None:
        for v in list(self._vehicles.values()):
            self._fail_pending(v, MissionConnectionError(
                f"system {v.system}: the connection's reader failed ({type(exc).__name__}: {exc})"))

    # -- vehicles -----------------------------------------------------------------------------
    def wait_vehicle(self, system: int | None = None, timeout_s: float = 10.0) -> int:
        """Wait for a vehicle's HEARTBEAT; returns its system id and learns its autopilot."""
        sysid = self.conn.wait_heartbeat(system, timeout_s)
        self._vehicle(sysid)
        return sysid

    def profile(self, system: int | None = None) -> AutopilotProfile:
        return self._vehicle(self._system(system)).profile

    def mission_progress(self, system: int | None = None) -> MissionProgress:
        with self.conn.lock:
            return self._vehicle(self._system(system)).tracker.snapshot()

    # -- transfers ----------------------------------------------------------------------------
    def upload_async(self, items: Sequence[MissionItem], *, system: int | None = None,
                     mission_type: int | None = None, progress: TransferProgressCallback | None = None,
                     verify: bool = False, home: tuple[float, float, float] | None = None,
                     ready_timeout_s: float = 10.0, ready_retry_s: float = 1.0,
                     waiting: Callable[[str, float], None] | None = None) -> Future:
        """Upload one plan (items numbered 0..n-1, one mission_type); the future resolves to None.

        ``ready_timeout_s`` bounds the wait for a vehicle that is not ready yet (see the module
        docstring); ``waiting(text, seconds_left)`` is called before each retry (reader thread)."""
        sysid = self._system(system)
        mtype = mission_type
        if mtype is None:
            mtype = items[0].mission_type if items else mavlink.MAV_MISSION_TYPE_MISSION
        v = self._vehicle(sysid)
        if mtype == mavlink.MAV_MISSION_TYPE_MISSION:
            v.commands = tuple(i.command for i in items)
        work = _Upload(self, v, sysid, tuple(items), mtype, home, verify, progress,
                       time.monotonic() + ready_timeout_s, ready_timeout_s, ready_retry_s, waiting)
        work.attempt()
        return work.outer

    def upload(self, items: Sequence[MissionItem], **kwargs) -> None:
        """Blocking :meth:`upload_async`; raises the named error of the failure."""
        self.upload_async(items, **kwargs).result()

    def download_async(self, mission_type: int = 0, *, system: int | None = None,
                       progress: TransferProgressCallback | None = None) -> Future:
        """Download one plan; the future resolves to a tuple of items as planned."""
        v = self._vehicle(self._system(system))
        outer: Future = Future()
        home = 1 if v.profile.home_at_seq0 and mission_type == 0 else 0
        f = self._transfer(v, lambda t, now: t.start_download(mission_type, now), _planned_progress(progress, home))
        f.add_done_callback(lambda f: outer.set_exception(f.exception()) if f.exception() else outer.set_result(
            v.profile.from_vehicle(f.result().items, mission_type)))
        return outer

    def download(self, mission_type: int = 0, **kwargs) -> tuple[MissionItem, ...]:
        return self.download_async(mission_type, **kwargs).result()

    def clear_async(self, mission_type: int = 0, *, system: int | None = None) -> Future:
        """Clear one plan type (255: all); resolves to the (last) TransferDone event.

        All (255) is the mission, the fence and the rally points cleared one after the other, each its
        own MISSION_CLEAR_ALL, never one of type 255: ArduCopter 4.5.7 answers that
        MAV_MISSION_UNSUPPORTED (``GCS_MAVLINK::handle_mission_clear_all`` has no protocol for it), and
        PX4 v1.15.4 accepts it but logs "WPM: _count out of bounds (255)" and its navigator keeps the old
        geofence ("Geofence invalid, doesn't contain Home position" and every mission refused after a
        clear of all); both seen on their SITLs."""
        v = self._vehicle(self._system(system))
        if mission_type != mavlink.MAV_MISSION_TYPE_ALL:
            return self._transfer(v, lambda t, now: t.start_clear(mission_type, now), None)
        out: Future = Future()

        def clear_next(remaining: list[int], previous: Future | None) -> None:
            if previous is not None and previous.exception() is not None:
                out.set_exception(previous.exception())
                return
            if not remaining:
                out.set_result(previous.result())
                return
            try:
                nxt = self._transfer(v, lambda t, now: t.start_clear(remaining[0], now), None)
            except Exception as exc:  # noqa: BLE001 - the caller's future says it
                out.set_exception(exc)
                return
            nxt.add_done_callback(lambda f: clear_next(remaining[1:], f))

        clear_next(list(_EACH_TYPE), None)
        return out

    def clear(self, mission_type: int = 0, **kwargs) -> None:
        self.clear_async(mission_type, **kwargs).result()

    def set_current_async(self, seq: int, *, system: int | None = None) -> Future:
        """Make planned item ``seq`` current; done when the vehicle's MISSION_CURRENT shows it."""
        v = self._vehicle(self._system(system))
        return self._transfer(v, lambda t, now: t.start_set_current(v.profile.vehicle_seq(seq), now), None)

    def set_current(self, seq: int, **kwargs) -> None:
        self.set_current_async(seq, **kwargs).result()

    def upload_plan(self, plan: MissionPlan, *, system: int | None = None, verify: bool = False,
                    progress: TransferProgressCallback | None = None) -> None:
        """Upload mission, fence and rally of a :class:`MissionPlan` (an empty one clears that type)."""
        for mtype, items in ((0, plan.mission), (1, plan.fence), (2, plan.rally)):
            self.upload(items, system=system, mission_type=mtype, verify=verify, progress=progress, home=plan.home)

    def download_plan(self, *, system: int | None = None) -> MissionPlan:
        return MissionPlan(mission=self.download(0, system=system), fence=self.download(1, system=system),
                           rally=self.download(2, system=system))

    # -- internals ----------------------------------------------------------------------------
    def _system(self, system: int | None) -> int:
        if system is not None:
            return system
        with self.conn.lock:
            known = [s for s, seen in self.conn.systems.items() if seen.heartbeat is not None]
        if len(known) == 1:
            return known[0]
        if len(known) > 1:
            raise MissionError(f"several vehicles ({sorted(known)}) on {self.conn.url}: say which system")
        return self.wait_vehicle()

    def _vehicle(self, system: int) -> VehicleSession:
        with self.conn.lock:
            v = self._vehicles.get(system)
            if v is None:
                t = MissionClientTransfer(system, self.target_component, own_system=self.conn.source_system,
                                          own_component=self.conn.source_component, timeouts=self.timeouts)
                v = self._vehicles[system] = VehicleSession(system, t)
            seen = self.conn.systems.get(system)
            if seen is not None and seen.heartbeat is not None:
                v.profile = profile_for(seen.heartbeat.autopilot)
            return v

    def _transfer(self, v: VehicleSession, start: Callable[[MissionClientTransfer, float], Step],
                  progress: TransferProgressCallback | None) -> Future:
        with self.conn.lock:
            if v.future is not None:
                raise MissionError(f"a mission transfer is already running on system {v.system}")
            fut: Future = Future()
            step = start(v.transfer, time.monotonic())
            v.future, v.progress = fut, progress
            try:
                self._apply(v, step)
            except Exception as exc:  # noqa: BLE001 - a message that cannot be sent ends the transfer
                self._fail_pending(v, MissionError(f"system {v.system}: cannot send ({type(exc).__name__}: {exc})"))
        return fut

    def _send(self, v: VehicleSession, msg) -> None:
        self.conn.send(msg, v.system)

    def _apply(self, v: VehicleSession, step: Step) -> None:
        for msg in step.messages:
            self._send(v, msg)
        for ev in step.events:
            if isinstance(ev, TransferProgress) and v.progress is not None:
                v.progress(ev.done, ev.total)
            elif isinstance(ev, TransferDone | TransferFailed):
                fut, v.future, v.progress = v.future, None, None
                if fut is None:
                    continue
                if isinstance(ev, TransferDone):
                    fut.set_result(ev)
                else:
                    exc = ev.error()
                    exc.event = ev
                    fut.set_exception(exc)

    def _on_message(self, msg, now: float) -> None:
        v = self._vehicles.get(msg.get_srcSystem())
        if v is None:
            return
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
            v.profile = profile_for(msg.autopilot)
            v.tracker.on_heartbeat(is_armed(msg))
        elif kind == "STATUSTEXT":
            text = msg.text.rstrip("\x00") if isinstance(msg.text, str) else str(msg.text)
            v.tracker.on_text(text)
            if v.command is not None:  # the autopilot's own reason, should it refuse the command
                texts = v.command["texts"]
                if getattr(msg, "id", 0) and getattr(msg, "chunk_seq", 0) and texts:
                    texts[-1] += text  # the next chunk of a long text (PX4 splits them: "...firs" + "t")
                else:
                    texts.append(text)
            capacity = _CAPACITY_TEXT.search(text)
            if capacity is not None:
                v.capacity = (int(capacity.group(1)), text)
        if v.watch is not None:
            self._feed_watch(v, msg)
        if v.transfer.busy:
            self._apply(v, v.transfer.handle(msg, now))
        if kind == "COMMAND_ACK":
            self._on_command_ack(v, msg)
        elif kind == "MISSION_CURRENT":
            # ``total`` does not count ArduPilot's home (the recording: total 7 for 8 stored items)
            v.tracker.on_mission_current(v.profile.mission_seq(msg.seq), int(getattr(msg, "total", 0)),
                                         int(getattr(msg, "mission_state", 0)))
        elif kind == "MISSION_ITEM_REACHED":
            v.tracker.on_item_reached(v.profile.mission_seq(msg.seq))

    def _on_tick(self, now: float) -> None:
        for v in list(self._vehicles.values()):
            if v.retry is not None and now >= v.retry[0]:
                retry, v.retry = v.retry[1], None
                retry()
            deadline = v.transfer.next_deadline()
            if deadline is not None and now >= deadline:
                self._apply(v, v.transfer.poll(now))
            self._tick_command(v, now)


class _Upload:
    """One upload, a work item owning its steps (MAVSDK's mission transfer has one class per work item):
    send the plan, on a NO_SPACE answer of a vehicle not ready wait ``ready_retry_s`` and send it again
    until ``ready_deadline`` (monotonic seconds), and with ``verify`` read the plan back and compare it
    with what the vehicle stores (``profile.as_stored``). ``outer`` resolves to None or the named error.
    Runs on the client's reader thread, as the transfers' callbacks do."""

    def __init__(self, client: MissionClient, v: VehicleSession, sysid: int, items: tuple[MissionItem, ...],
                 mtype: int, home: tuple[float, float, float] | None, verify: bool,
                 progress: TransferProgressCallback | None, ready_deadline: float, ready_timeout_s: float,
                 ready_retry_s: float, waiting: Callable[[str, float], None] | None) -> None:
        self.client, self.v, self.sysid, self.items, self.mtype = client, v, sysid, items, mtype
        self.wire = v.profile.to_vehicle(items, mtype, home)
        self.progress = _planned_progress(progress, len(self.wire) - len(items))
        self.verify = verify
        self.ready_deadline = ready_deadline
        self.ready_timeout_s = ready_timeout_s
        self.ready_retry_s = ready_retry_s
        self.waiting = waiting
        self.outer: Future = Future()

    def attempt(self) -> None:
        self.v.capacity = None
        transfer = self.client._transfer(self.v, lambda t, now: t.start_upload(self.wire, now, self.mtype),
                                         self.progress)
        transfer.add_done_callback(self._uploaded)

    def _uploaded(self, f: Future) -> None:
        exc = f.exception()
        if exc is None:
            if self.verify:
                self._read_back(lambda got: self._compare(got, None))
            else:
                self.outer.set_result(None)
            return
        event = getattr(exc, "event", None)
        if isinstance(event, TransferFailed) and event.reason is FailReason.TIMEOUT and event.items_all_sent:
            self._read_back(lambda got: self._compare(got, exc))  # only the final ACK may be lost
            return
        if isinstance(exc, MissionNoSpaceError) and len(self.wire) > 0:
            # the STATUSTEXT follows the ACK, so the decision waits until the retry is due
            self.v.retry = (time.monotonic() + self.ready_retry_s, lambda: self._retry(exc))
            return
        self.client._send(self.v, mavlink.MAVLink_mission_ack_message(
            self.sysid, self.v.transfer.target_component, mavlink.MAV_MISSION_OPERATION_CANCELLED, self.mtype))
        if not self.v.profile.atomic_upload and self.mtype == mavlink.MAV_MISSION_TYPE_MISSION:
            exc = type(exc)(f"{exc}; {self.v.profile.name} may now hold a mix of the old and new mission")
        self.outer.set_exception(exc)

    def _retry(self, exc: Exception) -> None:
        cap = self.v.capacity
        if cap is not None and cap[0] > 0:
            self.outer.set_exception(type(exc)(f"{exc}: {cap[1]}"))
            return
        left = self.ready_deadline - time.monotonic()
        if cap is None or left <= 0:
            self.outer.set_exception(MissionNotReadyError(
                f"vehicle not ready: {cap[1]} (system {self.sysid}, still after {self.ready_timeout_s:g} s)")
                if cap is not None else exc)
            return
        if self.waiting is not None:
            self.waiting(cap[1], left)
        self.attempt()

    def _read_back(self, then: Callable[[tuple[MissionItem, ...]], None]) -> None:
        f = self.client._transfer(self.v, lambda t, now: t.start_download(self.mtype, now), None)

        def done(f: Future) -> None:
            if f.exception():
                self.outer.set_exception(f.exception())
            else:
                then(self.v.profile.from_vehicle(f.result().items, self.mtype))

        f.add_done_callback(done)

    def _compare(self, got: tuple[MissionItem, ...], failure: Exception | None) -> None:
        profile = self.v.profile
        tol = {"xy_tolerance": profile.verify_xy_tolerance, "z_tolerance_m": profile.verify_z_tolerance_m}
        expected = profile.as_stored(self.items, self.mtype)  # e.g. ArduPilot reads a NaN yaw back as 0.0
        if items_match(got, expected, **tol):
            self.outer.set_result(None)
        else:
            self.outer.set_exception(failure or MissionVerifyError(
                _difference(expected, got, self.sysid, self.mtype, tol)))


def _difference(expected: Sequence[MissionItem], got: Sequence[MissionItem], system: int, mtype: int,
                tol: dict) -> str:
    name = MISSION_TYPE_NAMES.get(mtype, mtype)
    if len(expected) != len(got):
        return f"verify: system {system} holds {len(got)} {name} items, {len(expected)} were sent"
    for a, b in zip(expected, got, strict=True):
        if not a.matches(b, **tol):
            return f"verify: system {system} {name} item {a.seq} differs: sent (as stored) {a}, vehicle has {b}"
    return f"verify: system {system} {name} plan differs"


def _planned_progress(progress: TransferProgressCallback | None, extra: int) -> TransferProgressCallback | None:
    """``progress`` counted in planned items: the first ``extra`` items on the wire (ArduPilot's home
    at seq 0) are the vehicle's, not the caller's, so they are left out of ``done`` and ``total``."""
    if progress is None or extra <= 0:
        return progress

    def planned(done: int, total: int) -> None:
        if done > extra or (total == extra and done == total):
            progress(max(0, done - extra), max(0, total - extra))

    return planned
