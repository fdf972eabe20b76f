"""How a swarm is set up: vehicle count, homes, ports, clock, world, faults at start, signing.

Ports follow PX4 SITL (``px4-rc.mavlink``) for vehicle ``i`` (0-based): the GCS link binds
``gcs_port_base + i`` (18570) and streams to ``gcs_remote_port`` (14550); the API link binds
``api_port_base + i`` (14580) and streams to ``api_remote_base + min(i, api_remote_span - 1)``
(14540..14549: PX4 sends every instance above 9 to 14549, because 14540 + i would run into the
bound ports from i = 40 on). Every port is an option, so tests run on free ports.

Homes: ``homes`` (one per vehicle) or one ``home`` from which vehicle ``i`` is placed on a grid,
``spacing_m`` apart, ten to a row (east, then north). Default home: PX4's, Zurich Irchel
47.397742, 8.545594, 488 m AMSL. A homes file is JSON (a list of ``[lat, lon, alt]`` or of
``{"lat", "lon", "alt"}``) or text with one ``lat,lon,alt`` per line (``#`` comments).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from planner.cost import EnergyCost
from planner.world import World
from sim.errors import SimConfigError

__all__ = ["SwarmConfig", "PX4_HOME", "load_homes", "parse_home", "parse_speedup"]

PX4_HOME = (47.397742, 8.545594, 488.0)


@dataclass
class SwarmConfig:
    """Everything a :class:`~sim.swarm.swarm.Swarm` needs; see the module docstring for ports and homes.

    ``speedup`` is simulated seconds per wall second (``math.inf`` = as fast as the CPU allows);
    ``rate_hz`` the physics step rate; ``loss`` / ``latency_s`` apply to every link at start;
    ``stations`` are charging stations ``(lat deg, lon deg, radius m)``; ``wind_en`` is m/s east, north;
    ``params`` overrides PX4 parameters of every vehicle (``{"MPC_XY_CRUISE": 8}``); ``sysid`` is the
    MAVLink system id of vehicle 0 (vehicle ``i`` has ``sysid + i``, wrapping within 1..254);
    ``autopilot`` is the personality on the wire ("px4", or "ardupilot": ArduCopter 4.5, :mod:`sim.vehicle.ardupilot`);
    ``tcp_port_base`` adds a MAVLink TCP server per vehicle at ``tcp_port_base + 10 i`` (ArduPilot SITL's
    SERIAL0: 5760, 5770, ...; None: no TCP);
    ``vehicle_radius_m`` (0.5) is each vehicle's size for vehicle-vehicle collisions (0: none) and
    ``separation_m`` the (horizontal, vertical) minima in metres below which two airborne vehicles
    are a near miss (see :mod:`sim.swarm.proximity`); ``first_index`` is the global index of vehicle 0 (a
    sharded swarm's network, :mod:`sim.process.shards`), which numbers identities such as the Remote ID serial.
    """

    vehicles: int = 1
    home: tuple[float, float, float] = PX4_HOME
    homes: list[tuple[float, float, float]] | None = None
    spacing_m: float = 5.0
    speedup: float = 1.0
    rate_hz: float = 50.0
    host: str = "127.0.0.1"
    remote_host: str = "127.0.0.1"
    gcs_port_base: int = 18570
    gcs_remote_port: int = 14550
    gcs_remote_span: int = 1
    api_port_base: int = 14580
    api_remote_base: int = 14540
    api_remote_span: int = 10
    world: World | None = None
    signing_key: bytes | None = None
    loss: float = 0.0
    latency_s: float = 0.0
    seed: int = 0
    params: dict[str, float] = field(default_factory=dict)
    cost: EnergyCost = field(default_factory=EnergyCost)
    wind_en: tuple[float, float] = (0.0, 0.0)
    stations: list[tuple[float, float, float]] = field(default_factory=list)
    sysid: int = 1
    autopilot: str = "px4"
    tcp_port_base: int | None = None
    vehicle_radius_m: float = 0.5
    separation_m: tuple[float, float] = (10.0, 5.0)
    first_index: int = 0

    def __post_init__(self) -> None:
        if int(self.vehicles) < 1:
            raise SimConfigError(f"--vehicles must be at least 1, got {self.vehicles}")
        if int(self.vehicles) > 254:
            warnings.warn(f"{self.vehicles} vehicles: MAVLink has 254 system ids, so vehicles 255 and up "
                          "reuse ids 1.. (each is still alone on its own ports)", stacklevel=2)
        if not (self.speedup > 0):
            raise SimConfigError(f"--speedup must be > 0 or 'max', got {self.speedup}")
        if not (0 < self.rate_hz <= 1000):
            raise SimConfigError(f"the physics rate must be in (0, 1000] Hz, got {self.rate_hz}")
        if self.homes is not None and len(self.homes) < self.vehicles:
            raise SimConfigError(f"{len(self.homes)} homes given for {self.vehicles} vehicles")
        if self.signing_key is not None and len(self.signing_key) != 32:
            raise SimConfigError(f"a signing key has 32 bytes, got {len(self.signing_key)}")
        for lat, lon, _alt in [self.home, *(self.homes or [])]:
            _check_latlon(lat, lon, "home")
        if self.autopilot not in ("px4", "ardupilot"):
            raise SimConfigError(f"--autopilot must be 'px4' or 'ardupilot', got {self.autopilot!r}")
        if not 1 <= int(self.sysid) <= 254:
            raise SimConfigError(f"--sysid must be a MAVLink system id in 1..254, got {self.sysid}")
        n = int(self.vehicles)
        for name, first, last in [("--gcs-port-base", self.gcs_port_base, self.gcs_port(n - 1)),
                                  ("--gcs-remote-port", self.gcs_remote_port, self.gcs_remote(n - 1)),
                                  ("--api-port-base", self.api_port_base, self.api_port(n - 1)),
                                  ("--api-remote-base", self.api_remote_base, self.api_remote_port(n - 1)),
                                  *([("--tcp-port-base", self.tcp_port_base, self.tcp_port(n - 1))]
                                    if self.tcp_port_base is not None else [])]:
            if not (1 <= first and last <= 65535):
                raise SimConfigError(f"{name} {first}: {n} vehicle(s) need UDP ports {first}..{last}, "
                                     "beyond 1..65535")
        h_sep, v_sep = self.separation_m
        if not (0 < h_sep < math.inf and 0 < v_sep < math.inf):
            raise SimConfigError(f"--separation must be two finite distances > 0 m, got {self.separation_m}")
        if not 0 <= 2 * self.vehicle_radius_m <= min(h_sep, v_sep):
            raise SimConfigError(f"--vehicle-radius must be in [0, {min(h_sep, v_sep) / 2:g}] m (two radii fit in "
                                 f"the separation minima), got {self.vehicle_radius_m}")
        if not all(math.isfinite(w) for w in self.wind_en):
            raise SimConfigError(f"wind must be finite m/s, got {self.wind_en}")
        if not (math.isfinite(self.latency_s) and self.latency_s >= 0):
            raise SimConfigError(f"latency must be a finite number >= 0, got {self.latency_s}")
        from sim.wire.params import ParameterTable

        try:
            ParameterTable(self.params)
        except KeyError as exc:
            raise SimConfigError(f"unknown parameter {exc}") from None
        except ValueError as exc:
            raise SimConfigError(f"parameter: {exc}") from None

    def gcs_port(self, i: int) -> int:
        return self.gcs_port_base + i

    def api_port(self, i: int) -> int:
        return self.api_port_base + i

    def tcp_port(self, i: int) -> int:
        """Vehicle ``i``'s TCP server port: ``tcp_port_base + 10 i``, as ArduPilot SITL's instances."""
        return int(self.tcp_port_base) + 10 * i

    def gcs_remote(self, i: int) -> int:
        """Where vehicle ``i``'s GCS link streams: ``gcs_remote_port`` for all (PX4 SITL), or one port
        each with ``gcs_remote_span`` > 1 (``gcs_remote_port + min(i, span - 1)``)."""
        return self.gcs_remote_port + min(i, self.gcs_remote_span - 1)

    def api_remote_port(self, i: int) -> int:
        return self.api_remote_base + min(i, self.api_remote_span - 1)


def _check_latlon(lat: float, lon: float, what: str) -> None:
    if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
        raise SimConfigError(f"{what}: latitude/longitude out of range: {lat}, {lon}")


def parse_home(text: str) -> tuple[float, float, float]:
    """``"lat,lon,alt"`` (alt optional, default 0) -> a home tuple."""
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise SimConfigError(f"home {text!r}: expected lat,lon[,alt] in degrees and metres") from None
    if len(values) not in (2, 3):
        raise SimConfigError(f"home {text!r}: expected lat,lon[,alt]")
    lat, lon, alt = (values + [0.0])[:3]
    _check_latlon(lat, lon, f"home {text!r}")
    return lat, lon, alt


def parse_speedup(text: str) -> float:
    """``--speedup`` value: a positive number or ``max`` (infinity)."""
    if str(text).strip().lower() == "max":
        return math.inf
    try:
        v = float(text)
    except ValueError:
        raise SimConfigError(f"--speedup must be a number or 'max', got {text!r}") from None
    if not v > 0:
        raise SimConfigError(f"--speedup must be > 0, got {text!r}")
    return v


def load_homes(path: str | Path) -> list[tuple[float, float, float]]:
    """Read a homes file (JSON or ``lat,lon,alt`` lines); errors name the file and line."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    homes: list[tuple[float, float, float]] = []
    if text.lstrip().startswith("["):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SimConfigError(f"{path}: bad JSON at line {exc.lineno}: {exc.msg}") from None
        for k, h in enumerate(data):
            try:
                if isinstance(h, dict):
                    lat, lon, alt = float(h["lat"]), float(h["lon"]), float(h.get("alt", 0.0))
                else:
                    lat, lon, alt = (list(map(float, h)) + [0.0])[:3]
            except (KeyError, TypeError, ValueError):
                raise SimConfigError(f"{path}: home {k}: expected [lat, lon, alt] or "
                                     "{{lat, lon, alt}}") from None
            _check_latlon(lat, lon, f"{path}: home {k}")
            homes.append((lat, lon, alt))
    else:
        for n, line in enumerate(text.splitlines(), 1):
            line = line.split("#", 1)[0].strip()
            if line:
                try:
                    homes.append(parse_home(line))
                except SimConfigError as exc:
                    raise SimConfigError(f"{path}: line {n}: {exc}") from None
    if not homes:
        raise SimConfigError(f"{path}: no homes in the file")
    return homes
