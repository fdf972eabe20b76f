"""Commands and flight for :class:`~missions.client.MissionClient`: COMMAND_LONG with retries, modes,
arming, starting a mission the way each autopilot family wants it, and following it to its end.

:class:`FlightCommands` is a mixin; it uses the client's connection, vehicle table and send path
(``conn``, ``_vehicle``, ``_system``, ``_send``, ``target_component``, ``command_timeout_s``,
``command_retries``) and is not used on its own. See :mod:`missions.client` for the behaviour.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future

from pymavlink.dialects.v20 import common as mavlink

from missions.client_state import VehicleSession
from missions.errors import MissionCommandError, MissionError, MissionFlightError, MissionTimeoutError
from missions.flight_watch import FlightWatch
from missions.modes import ARDUPILOT, FlightMode, Meaning, decode, decode_mode, mode_command
from missions.progress import MissionProgress

__all__ = ["FlightCommands"]

#: seconds the STATUSTEXTs after a refusing COMMAND_ACK are still taken as its reason
REFUSAL_TEXT_S = 0.5
#: seconds between tries of a command the vehicle answered MAV_RESULT_TEMPORARILY_REJECTED, while its
#: ``patience_s`` lasts
TEMPORARY_RETRY_S = 1.0
#: how long starting a mission waits out MAV_RESULT_TEMPORARILY_REJECTED to the mission-mode switch.
#: PX4 v1.15.4 answers DO_SET_MODE to AUTO.MISSION with it ("Switching to Mission is currently not
#: available") until its navigator has checked the mission just uploaded: ``MissionBase::
#: check_mission_valid`` runs only once ``canRunMissionFeasibility()`` sees the geofence loaded
#: (``geofence_status`` READY with the mission's ``geofence_id``), and commander's ``MissionChecks``
#: keeps ``auto_mission_missing`` set until then (navigator/mission_base.cpp, commander/
#: HealthAndArmingChecks/checks/missionCheck.cpp). Seen on its SITL after a clear and an upload; the
#: MAVLink spec says of this result "Retrying later should work".
MISSION_MODE_PATIENCE_S = 5.0
#: how long starting a mission waits out MAV_RESULT_TEMPORARILY_REJECTED to the arm command. PX4 v1.15.4
#: answers it so, with "Arming denied: Resolve system health failures first", while a health check fails
#: for a while after a landing ("Preflight Fail: height estimate not stable", "... vertical velocity
#: unstable", "... Yaw estimate error", each clearing by itself; seen on its SITL in the mission suite's
#: third flight); ArduCopter answers a failed pre-arm check FAILED or DENIED, which is not waited out.
ARM_PATIENCE_S = 15.0


def _enum_name(enum: str, value: int) -> str:
    """pymavlink's name of ``value`` in the MAVLink enum ``enum`` ("MAV_RESULT_DENIED"), or the number."""
    entry = mavlink.enums.get(enum, {}).get(int(value))
    return entry.name if entry is not None else str(value)


class FlightCommands:
    """Commands and flight of the mission client (a mixin of :class:`~missions.client.MissionClient`)."""

    def command_async(self, command: int, params: Sequence[float] = (), *, system: int | None = None,
                      patience_s: float = 0.0) -> Future:
        """COMMAND_LONG with up to 7 params, resent until COMMAND_ACK; resolves to the MAV_RESULT (0).

        ``patience_s`` (seconds): for that long a MAV_RESULT_TEMPORARILY_REJECTED is not the answer: the
        command is sent again every :data:`TEMPORARY_RETRY_S` until the vehicle accepts it, refuses it
        otherwise, or the patience is over (then the refusal, with every distinct text heard)."""
        v = self._vehicle(self._system(system))
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        with self.conn.lock:
            if v.command is not None:
                raise MissionError(f"a command is already pending on system {v.system}")
            fut: Future = Future()
            now = time.monotonic()
            v.command = {"command": command, "params": p, "future": fut, "tries": 0, "next_s": 0.0, "texts": [],
                         "patient_until_s": now + patience_s}
            self._send_command(v, now)
        return fut

    def command(self, command: int, params: Sequence[float] = (), **kwargs) -> int:
        return self.command_async(command, params, **kwargs).result()

    def arm(self, *, system: int | None = None, patience_s: float = 0.0) -> None:
        """Arm; ``patience_s``: as :meth:`command_async`."""
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1,), system=system, patience_s=patience_s)

    def disarm(self, *, system: int | None = None) -> None:
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0,), system=system)

    def start_mission(self, *, system: int | None = None) -> None:
        """Switch to the autopilot's mission mode (PX4 AUTO.MISSION, ArduPilot AUTO)."""
        self.set_mode(Meaning.MISSION, system=system)

    def pause_mission(self, *, system: int | None = None) -> None:
        """Hold where the vehicle is (PX4 AUTO.LOITER, ArduPilot LOITER); start_mission resumes."""
        self.set_mode(Meaning.HOLD, system=system)

    def set_mode(self, mode: str | Meaning, *, system: int | None = None, patience_s: float = 0.0) -> None:
        """MAV_CMD_DO_SET_MODE to a mode of the vehicle's family: a :class:`~missions.modes.Meaning` or a
        pymavlink mode name (``"GUIDED"``, ``"AUTO.LOITER"``); see :func:`missions.modes.mode_command`.
        ``patience_s``: as :meth:`command_async`."""
        v = self._vehicle(self._system(system))
        cmd = mode_command(v.profile.family, mode)
        with self.conn.lock:
            if v.watch is not None:  # our own switch is no failsafe
                ardupilot = cmd.family == ARDUPILOT
                autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if ardupilot else mavlink.MAV_AUTOPILOT_PX4
                v.watch.expect_mode(decode(autopilot, cmd.base_mode, cmd.custom_mode).meaning)
        self.command(mavlink.MAV_CMD_DO_SET_MODE, cmd.set_mode_params, system=v.system, patience_s=patience_s)

    def mode(self, system: int | None = None) -> FlightMode | None:
        """The vehicle's mode from its last HEARTBEAT (None before one arrived)."""
        with self.conn.lock:
            seen = self.conn.systems.get(self._system(system))
            return decode_mode(seen.heartbeat) if seen is not None and seen.heartbeat is not None else None

    def start_flight(self, *, system: int | None = None) -> None:
        """Arm and start the uploaded mission the way the vehicle's family wants it.

        PX4: arm (waiting out "temporarily rejected" for :data:`ARM_PATIENCE_S` while a health check
        settles), then AUTO.MISSION (waiting it out for :data:`MISSION_MODE_PATIENCE_S` while PX4 checks
        the new mission). ArduCopter (it refuses to arm in AUTO by default): EXTENDED_SYS_STATE
        asked for at 1 Hz (it sends none unless asked; refusals ignored), GUIDED, arm, AUTO, then
        MAV_CMD_MISSION_START (on the ground and armed in AUTO a mission waits for it).
        """
        sysid = self._system(system)
        if self.profile(sysid).family != ARDUPILOT:
            self.arm(system=sysid, patience_s=ARM_PATIENCE_S)
            self.set_mode(Meaning.MISSION, system=sysid, patience_s=MISSION_MODE_PATIENCE_S)
            return
        try:
            self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 1e6),
                         system=sysid)
        except MissionCommandError:
            pass  # the landed check then relies on HEARTBEAT system_status
        self.set_mode(Meaning.GUIDED, system=sysid)
        self.arm(system=sysid)
        self.start_mission(system=sysid)
        self.command(mavlink.MAV_CMD_MISSION_START, (0, 0), system=sysid)

    def follow_async(self, *, system: int | None = None,
                     progress: Callable[[MissionProgress], None] | None = None) -> Future:
        """Resolves to the final :class:`MissionProgress` when the mission is complete (MISSION_CURRENT
        state COMPLETE after the vehicle was seen flying it, or the last item reached); fails with
        :class:`~missions.errors.MissionFlightError` when the vehicle reports a failsafe, a fence breach,
        a failure or a landing before the end (:mod:`missions.flight_watch`), or disarms.

        A new watch starts from the vehicle's last HEARTBEAT: a failsafe that strikes before the next
        one (1 Hz) is then a mode switch it sees, not a first mode with nothing before it."""
        v = self._vehicle(self._system(system))
        with self.conn.lock:
            fresh = v.watch is None
            if fresh:
                v.watch = FlightWatch(v.system, v.commands)
                v.watch.on_current(v.tracker.current)
            fut = v.tracker.follow(progress)
            seen = self.conn.systems.get(v.system)
            if fresh and seen is not None and seen.heartbeat is not None:
                self._feed_watch(v, seen.heartbeat)
            return fut

    def follow(self, *, system: int | None = None, progress=None, timeout_s: float = 3600.0) -> MissionProgress:
        fut = self.follow_async(system=system, progress=progress)
        try:
            return fut.result(timeout=timeout_s)
        except TimeoutError:
            who = self._system(system)
            raise MissionTimeoutError(f"mission of system {who} not finished in {timeout_s:g} s") from None

    # -- internals used by the client's reader callbacks --------------------------------------
    def _send_command(self, v: VehicleSession, now: float) -> None:
        c = v.command
        c["tries"] += 1
        c["next_s"] = now + self.command_timeout_s
        self._send(v, mavlink.MAVLink_command_long_message(v.system, self.target_component, c["command"],
                                                           c["tries"] - 1, *c["params"]))

    def _tick_command(self, v: VehicleSession, now: float) -> None:
        c = v.command
        if c is not None and "refused" in c:
            if now >= c["refused"]["until_s"]:
                v.command = None
                self._refuse(v, c)
            return
        if c is not None and now >= c["next_s"]:
            if c["tries"] > self.command_retries:
                v.command = None
                c["future"].set_exception(MissionTimeoutError(
                    f"no COMMAND_ACK for command {c['command']} from system {v.system} after {c['tries']} tries"))
            else:
                self._send_command(v, now)

    def _on_command_ack(self, v: VehicleSession, msg) -> None:
        """A refusal names the command and the result by pymavlink's enum names and the vehicle's own
        words: the STATUSTEXTs heard from sending the command until :data:`REFUSAL_TEXT_S` after the
        refusing ACK. ArduCopter 4.5.7 sends its reason just after the ACK ("Arm: Need Position
        Estimate", seen on its SITL); PX4 v1.15.4 denies MISSION_START (result 2) saying "Mission start
        denied! No valid mission" (``px4-v1.15.4-sitl-wire.md``). The command stays pending for that
        short while, so the next command waits for it."""
        c = v.command
        if (c is None or msg.command != c["command"] or msg.result == mavlink.MAV_RESULT_IN_PROGRESS
                or "refused" in c):
            return
        now = time.monotonic()
        if msg.result == mavlink.MAV_RESULT_ACCEPTED:
            v.command = None
            c["future"].set_result(msg.result)
        elif (msg.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
              and now + TEMPORARY_RETRY_S < c["patient_until_s"]):
            c["tries"] = 0  # a new round of tries, sent by _tick_command at next_s
            c["next_s"] = now + TEMPORARY_RETRY_S
        else:
            c["refused"] = {"result": int(msg.result), "until_s": now + REFUSAL_TEXT_S}

    def _refuse(self, v: VehicleSession, c: dict) -> None:
        result, texts = c["refused"]["result"], list(dict.fromkeys(c["texts"]))  # each text once
        said = f": {'; '.join(texts)}" if texts else ""
        c["future"].set_exception(MissionCommandError(
            f"system {v.system} refused command {c['command']} ({_enum_name('MAV_CMD', c['command'])}): "
            f"MAV_RESULT {result} ({_enum_name('MAV_RESULT', result)}){said}", result))

    def _feed_watch(self, v: VehicleSession, msg) -> None:
        if msg.get_type() == "MISSION_CURRENT":
            v.watch.on_current(v.profile.mission_seq(msg.seq))
        problem = v.watch.on_message(msg)
        if problem is not None:
            v.tracker.fail_all(MissionFlightError(problem))
        if problem is not None or not v.tracker.following:
            v.watch = None
