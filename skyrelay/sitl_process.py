"""Real autopilots as child processes: PX4 v1.15 SITL (SIH quadrotor) and ArduCopter 4.5 SITL, built from
their source (``../shared/reference/real-autopilots-sitl.md``), for tests that need the real thing.

The binaries are found through ``SKYRELAY_PX4_SITL`` (the ``px4`` binary of ``build/px4_sitl_default``)
and ``SKYRELAY_ARDUPILOT_SITL`` (the ``arducopter`` binary of ``build/sitl``); :func:`sitl_binary` says
why one is missing, for a test's skip reason. No registry ships either, so CI has neither.

Each instance runs in its own temporary folder (PX4 writes its parameters, dataman and logs there;
ArduCopter its eeprom.bin and logs) and is stopped by its own handle (SIGINT, then SIGKILL after 10 s).
Where each listens, by instance number I (what the recordings show):

==========  ===========================================  =============================================
autopilot   our link                                     home
==========  ===========================================  =============================================
PX4         ``udpin:127.0.0.1:14540+I`` (the API link:   ``PX4_HOME_LAT`` / ``PX4_HOME_LON`` in degE7:
            PX4 sends to 14540+I from 14580+I)           ``px4-rc.simulator`` passes them as they are
                                                         to ``SIH_LOC_LAT0`` / ``_LON0``, INT32 degE7
                                                         (``sih_params.c``; in degrees they truncate to
                                                         (60, 24) degE7, near 0 N 0 E); its ground
                                                         height is the SIH's default
ArduCopter  ``tcp:127.0.0.1:5760+10*I`` (SERIAL0; it     ``--home LAT,LON,ALT,HEADING``
            waits for this client before its clock runs)
==========  ===========================================  =============================================

:meth:`SitlProcess.wait_ready` waits on our link until the vehicle is ready to arm as a ground station
judges it: a HEARTBEAT with system_status STANDBY, a 3D GPS fix, a position, and the pre-arm bit
(MAV_SYS_STATUS_PREARM_CHECK) healthy in SYS_STATUS - PX4 sets it in the *health* mask only, never in
*present* (``px4-v1.15.4-sitl-wire.md``), so only the health mask is read. ArduCopter sets that bit
seconds before its EKF uses the GPS, and refuses to arm until then ("Arm: Need Position Estimate", seen on
its SITL): for it EKF_STATUS_REPORT must also show an absolute horizontal position, not the constant
position mode. While it waits it sends a ground station's HEARTBEAT once a second, as a ground station
does: once a ground station has been heard, PX4 v1.15.4 sets ``gcs_connection_lost`` when none is heard
for ``COM_DL_LOSS_T`` (10 s; "Connection to ground station lost" on its console) and reports "No
connection to the ground control station" as a health check (``rcAndDataLinkCheck.cpp``; it blocks
arming only with ``NAV_DLL_ACT`` > 0), so a silent wait is not what an operator's station does.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega
from pymavlink.dialects.v20 import common as mavlink

__all__ = ["SitlProcess", "SitlMissing", "sitl_binary", "PX4_ENV", "ARDUPILOT_ENV", "free_instance"]

PX4_ENV, ARDUPILOT_ENV = "SKYRELAY_PX4_SITL", "SKYRELAY_ARDUPILOT_SITL"


class SitlMissing(RuntimeError):
    """The SITL binary is not configured or not there; the message says which variable and why."""


def sitl_binary(family: str) -> Path:
    """The binary of ``family`` ("px4" or "ardupilot") from its environment variable; raises
    :class:`SitlMissing` naming the variable when it is unset or names no executable file."""
    var = PX4_ENV if family == "px4" else ARDUPILOT_ENV
    value = os.environ.get(var)
    if not value:
        raise SitlMissing(f"{var} is not set (the {family} SITL binary; see real-autopilots-sitl.md)")
    path = Path(value)
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise SitlMissing(f"{var}={value} is not an executable file")
    return path


def _free(kind: int, port: int) -> bool:
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_instance(family: str, start: int = 0, count: int = 1) -> int:
    """The first instance number from ``start`` whose ports, and those of the ``count - 1`` after it, are
    all free on 127.0.0.1: PX4's UDP 14540+I, 14580+I and 18570+I; ArduCopter's TCP 5760..5763+10*I."""
    for first in range(start, 200):
        ok = True
        for i in range(first, first + count):
            if family == "px4":
                ok = ok and all(_free(socket.SOCK_DGRAM, p) for p in (14540 + i, 14580 + i, 18570 + i))
            else:
                ok = ok and all(_free(socket.SOCK_STREAM, 5760 + 10 * i + k) for k in range(4))
        if ok:
            return first
    raise RuntimeError(f"no free {family} SITL instance numbers on 127.0.0.1")


@dataclass
class SitlProcess:
    """One running SITL instance: ``family`` ("px4" / "ardupilot"), ``instance`` I, its MAVLink system
    id, our ``connection`` string, and the process (stop it with :meth:`stop`)."""

    family: str
    instance: int
    sysid: int
    connection: str
    process: subprocess.Popen
    workdir: tempfile.TemporaryDirectory
    log_path: Path

    @classmethod
    def start(cls, family: str, instance: int, home: tuple[float, float, float], *, speedup: float = 1.0,
              heading_deg: float = 0.0, params: Mapping[str, float] | None = None) -> SitlProcess:
        """Start instance ``instance`` of ``family`` with its home at ``home`` (lat, lon degrees, alt m
        AMSL; PX4 keeps its SIH's own ground height). ``speedup``: ArduCopter only (PX4's SIH flies in
        real time). ``params``: parameters in force from the boot, before any module starts:

        - ArduCopter: a second defaults file after the first (``--defaults`` takes a comma-separated list,
          the later file winning).
        - PX4: a ``px4-rc.params`` of ``param set`` lines in the instance's folder, put first on PATH.
          v1.15.4's ``init.d-posix/rcS`` sources ``px4-rc.params`` by a PATH search ("user defined params
          for instances can be in PATH"; its own, empty but for comments, is in ``etc/init.d-posix``, which
          rcS appends to PATH) after the airframe's defaults and before it starts the modules, so a module
          that reads a parameter only at its start (the payload deliverer's ``PD_GRIPPER_EN``,
          ``reboot_required`` in its ``module.yaml``) starts with ours. Seen on its SITL: the console
          prints ``PD_GRIPPER_EN: curr: 0 -> new: 1`` and PARAM_VALUE reads 1.

        Raises :class:`SitlMissing` without the binary."""
        binary = sitl_binary(family)
        work = tempfile.TemporaryDirectory(prefix=f"skyrelay-{family}-{instance}-")
        log_path = Path(work.name) / "console.log"
        lat, lon, alt = home
        if family == "px4":
            etc = binary.parent.parent / "etc"
            env = {**os.environ, "PX4_SYS_AUTOSTART": "10040", "PX4_SIMULATOR": "sihsim",
                   "PX4_SIM_MODEL": "sihsim_quadx", "PX4_HOME_LAT": str(round(lat * 1e7)),
                   "PX4_HOME_LON": str(round(lon * 1e7))}
            if params:
                (Path(work.name) / "px4-rc.params").write_text(
                    "#!/bin/sh\n" + "".join(f"param set {name} {value:g}\n" for name, value in params.items()))
                env["PATH"] = f"{work.name}{os.pathsep}{env.get('PATH', '')}"
            args = [str(binary), "-i", str(instance), "-d", str(etc)]
            sysid, connection = instance + 1, f"udpin:127.0.0.1:{14540 + instance}"
        else:
            tree = binary.parent.parent.parent.parent  # build/sitl/bin/arducopter
            defaults = os.environ.get("SKYRELAY_ARDUPILOT_DEFAULTS",
                                      str(tree / "Tools" / "autotest" / "default_params" / "copter.parm"))
            env = dict(os.environ)
            if params:
                extra = Path(work.name) / "extra.parm"
                extra.write_text("".join(f"{name} {value:g}\n" for name, value in params.items()))
                defaults = f"{defaults},{extra}"
            args = [str(binary), "--model", "+", "--speedup", f"{speedup:g}", "-I", str(instance),
                    "--defaults", defaults, "--home", f"{lat:.8f},{lon:.8f},{alt:.2f},{heading_deg:g}"]
            sysid, connection = 1, f"tcp:127.0.0.1:{5760 + 10 * instance}"
        log = open(log_path, "wb")  # noqa: SIM115 - the child writes it for its whole life
        try:
            proc = subprocess.Popen(args, cwd=work.name, env=env, stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
        except Exception:
            work.cleanup()
            raise
        finally:
            log.close()
        return cls(family, instance, sysid, connection, proc, work, log_path)

    def console(self, tail_bytes: int = 4000) -> str:
        """The end of what the autopilot printed (for a failure's message)."""
        data = self.log_path.read_bytes() if self.log_path.exists() else b""
        return data[-tail_bytes:].decode("utf-8", "replace")

    def wait_ready(self, timeout_s: float = 180.0) -> dict[str, float]:
        """Wait on our link until the vehicle is ready to arm (see the module docstring); returns the
        seconds each sign took from the call, for a test's message. Raises TimeoutError with the
        console's end, or RuntimeError if the process ended."""
        started = time.monotonic()
        deadline = started + timeout_s
        link = self._connect(deadline)
        seen: dict[str, float] = {}
        needed = {"standby", "gps", "position", "prearm"} | ({"ekf"} if self.family == "ardupilot" else set())
        next_heartbeat = 0.0
        try:
            while time.monotonic() < deadline:
                if self.process.poll() is not None:
                    raise RuntimeError(f"{self.family} SITL {self.instance} exited ({self.process.returncode}):\n"
                                       f"{self.console()}")
                now_wall = time.monotonic()
                if now_wall >= next_heartbeat:
                    link.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, mavutil.mavlink.MAV_STATE_ACTIVE)
                    next_heartbeat = now_wall + 1.0
                msg = link.recv_match(blocking=True, timeout=0.5)
                if msg is None or msg.get_srcSystem() != self.sysid:
                    continue
                kind, now = msg.get_type(), time.monotonic() - started
                standby = mavlink.MAV_STATE_STANDBY
                if kind == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.system_status == standby:
                    seen.setdefault("standby", now)
                elif kind == "GPS_RAW_INT" and msg.fix_type >= mavlink.GPS_FIX_TYPE_3D_FIX:
                    seen.setdefault("gps", now)
                elif kind == "GLOBAL_POSITION_INT" and (msg.lat or msg.lon):
                    seen.setdefault("position", now)
                elif (kind == "SYS_STATUS"
                      and msg.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK):
                    seen.setdefault("prearm", now)
                elif (kind == "EKF_STATUS_REPORT" and msg.flags & ardupilotmega.EKF_POS_HORIZ_ABS
                      and not msg.flags & ardupilotmega.EKF_CONST_POS_MODE):
                    seen.setdefault("ekf", now)
                if needed <= set(seen):
                    return seen
            raise TimeoutError(f"{self.family} SITL {self.instance} not ready in {timeout_s:g} s "
                               f"(seen: {sorted(seen)}):\n{self.console()}")
        finally:
            link.close()

    def _connect(self, deadline: float):
        """Our link for the readiness check: ArduCopter's TCP port accepts once the process listens (it
        then waits for us before its clock runs, and takes a new client after we close; asked for all its
        streams at 4 Hz); PX4 streams to our UDP port by itself once booted (its "Onboard" link)."""
        while True:
            try:
                link = mavutil.mavlink_connection(self.connection, source_system=255, source_component=190,
                                                  autoreconnect=False)
                break
            except OSError:
                if time.monotonic() > deadline or self.process.poll() is not None:
                    raise RuntimeError(f"{self.family} SITL {self.instance}: cannot connect to "
                                       f"{self.connection}:\n{self.console()}") from None
                time.sleep(0.5)
        if self.family == "ardupilot":
            link.mav.request_data_stream_send(self.sysid, 1, mavutil.mavlink.MAV_DATA_STREAM_ALL, 4, 1)
        return link

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGINT (both shut down on it), SIGKILL after ``timeout_s``; removes the working folder;
        returns the exit code."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGINT)
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout_s)
        self.workdir.cleanup()
        return self.process.returncode

    def __enter__(self) -> SitlProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
