"""A mock autopilot for other projects' tests: pytest fixtures that start simulated vehicles on free
loopback ports and tear them down after the test.

Installed with skyrelay (entry point ``pytest11``: ``skyrelay_mock``), or ``pytest -p sim.process.pytest_plugin``.

* ``mock_autopilot``: one PX4 vehicle (a :class:`MockVehicle`).
* ``mock_swarm``: a factory, ``mock_swarm(n, autopilot="px4" | "ardupilot", speedup=None)`` returns
  ``n`` vehicles of one swarm (one simulated clock, so they can meet in the air).
* ``--skyrelay-speedup S`` (default 10): the default speed-up, simulated seconds per wall second.

Each vehicle has ``sysid``; ``mavsdk_url`` (``udpin://127.0.0.1:PORT``, what MAVSDK's
``add_any_connection`` / ``System.connect`` takes: the vehicle's API link streams there, as PX4 SITL's
does to 14540); ``pymavlink_url`` (``udpin:127.0.0.1:PORT``, what ``mavutil.mavlink_connection``
takes: its GCS link streams there, as to 14550); and ``control``, the simulator's control API for that
vehicle (:class:`MockControl`: faults, parcels, custody, the event log) over the real control channel.
Every vehicle has ports of its own (unlike PX4 SITL, whose GCS links share 14550), so tests can run
side by side. The plugin sets ``MAVLINK20=1`` (the vehicles speak MAVLink 2, as PX4 and ArduPilot do)
unless it is set already.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import pytest

__all__ = ["MockVehicle", "MockControl", "mock_autopilot", "mock_swarm"]

_DEFAULT_SPEEDUP = 10.0


def pytest_addoption(parser) -> None:
    group = parser.getgroup("skyrelay", "skyrelay mock autopilot")
    group.addoption("--skyrelay-speedup", type=float, default=_DEFAULT_SPEEDUP, metavar="S",
                    help=f"default speed-up of mock_autopilot / mock_swarm vehicles (default {_DEFAULT_SPEEDUP:g})")


def pytest_configure(config) -> None:
    os.environ.setdefault("MAVLINK20", "1")


class MockControl:
    """The control channel (see the ``sim`` package docstring) bound to one vehicle (0-based ``index``)."""

    def __init__(self, client, index: int) -> None:
        self.client = client
        self.index = index

    def request(self, op: str, **fields):
        """Any control-channel request, as is."""
        return self.client.request(op, **fields)

    def state(self) -> dict:
        """Mode, armed, airborne, crashed, position, battery, parcel, mission progress."""
        return self.client.request("state", vehicle=self.index)

    def faults(self, **fields) -> None:
        """Vehicle faults (``motor_failure``, ``battery_failure``, ``gps_loss``, ``remote_id_failure``) or link faults
        (``loss``, ``delay_s``, ``jitter_s``, ``duplicate``, ``reorder``, ``outages``, ``link``)."""
        self.client.request("faults", vehicle=self.index, **fields)

    def add_parcel(self, parcel: str, lat: float | None = None, lon: float | None = None, enu=None) -> None:
        self.client.request("add_parcel", parcel=parcel, lat=lat, lon=lon, enu=enu)

    def custody(self, parcel: str | None = None) -> list[dict]:
        return self.client.request("custody", parcel=parcel)

    def parcels(self) -> dict:
        return self.client.request("parcels")

    def events(self) -> list[dict]:
        """This vehicle's event log (STATUSTEXT lines with simulated time and severity)."""
        sysid = self.state()["sysid"]
        return [e for e in self.client.request("events") if e["sysid"] == sysid]


@dataclass
class MockVehicle:
    """One simulated vehicle of a mock swarm (see the module docstring)."""

    index: int
    sysid: int
    autopilot: str
    mavsdk_url: str
    pymavlink_url: str
    control: MockControl
    swarm: object = field(repr=False)


def _start(n: int, autopilot: str, speedup: float) -> tuple[object, object, list[MockVehicle]]:
    from sim import Swarm, SwarmConfig
    from sim.errors import SimConfigError
    from sim.process.ports import free_udp_base
    from sim.swarm.control import ControlChannel, ControlClient

    if autopilot not in ("px4", "ardupilot"):
        raise ValueError(f"autopilot must be 'px4' or 'ardupilot', got {autopilot!r}")
    last: Exception | None = None
    for _ in range(20):  # a port found free can be taken before we bind it: try another range
        base = free_udp_base(4 * n)  # a random start each time
        cfg = SwarmConfig(vehicles=n, speedup=speedup, autopilot=autopilot, gcs_port_base=base,
                          gcs_remote_port=base + n, gcs_remote_span=n, api_port_base=base + 2 * n,
                          api_remote_base=base + 3 * n, api_remote_span=n)
        try:
            swarm = Swarm(cfg)
            break
        except SimConfigError as exc:
            last = exc
    else:
        raise RuntimeError(f"mock_swarm: no free loopback ports: {last}")
    try:
        channel = ControlChannel(swarm, 0)
        swarm.start()
        vehicles = []
        for i in range(n):
            ports = swarm.ports(i)
            vehicles.append(MockVehicle(i, swarm.vehicles[i].sysid, autopilot,
                                        f"udpin://127.0.0.1:{ports['api_remote']}",
                                        f"udpin:127.0.0.1:{ports['gcs_remote']}",
                                        MockControl(ControlClient(channel.port), i), swarm))
    except BaseException:
        swarm.stop()
        raise
    return swarm, channel, vehicles


def _stop(swarm, vehicles) -> None:
    for v in vehicles:
        v.control.client.close()
    swarm.stop()


@pytest.fixture
def mock_swarm(request):
    """``mock_swarm(n, autopilot="px4", speedup=None)`` -> ``n`` :class:`MockVehicle` (stopped after the test)."""
    started = []
    default_speedup = request.config.getoption("--skyrelay-speedup")

    def make(n: int = 1, autopilot: str = "px4", speedup: float | None = None) -> list[MockVehicle]:
        swarm, _channel, vehicles = _start(int(n), autopilot, default_speedup if speedup is None else speedup)
        started.append((swarm, vehicles))
        return vehicles

    yield make
    for swarm, vehicles in started:
        _stop(swarm, vehicles)


@pytest.fixture
def mock_autopilot(mock_swarm) -> MockVehicle:
    """One simulated PX4 vehicle on free loopback ports."""
    return mock_swarm(1)[0]
