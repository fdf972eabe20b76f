"""Where a fleet's vehicles start: one vehicle per drone of an instance, on its home pad.

For whoever starts the vehicles (the simulator of ``skyrelay demo``, ``skyrelay fleet homes``, the
studies' flights, the tests): each drone's home as latitude, longitude and altitude AMSL (degrees,
metres) on its own pad at its station, the pad the dispatcher flies it from and back to
(:func:`fleet.dispatch.parcels.home_pads`), its :class:`~fleet.telemetry.VehicleSpec`, and a charger on
every home pad.
"""

from __future__ import annotations

from collections.abc import Sequence

from fleet.dispatch.options import DispatchOptions
from fleet.dispatch.parcels import home_pads
from fleet.instance import Instance
from fleet.telemetry import VehicleSpec
from planner import World

__all__ = ["fleet_homes", "charging_pads"]


def fleet_homes(world: World, instance: Instance) -> tuple[list[tuple[float, float, float]], list[VehicleSpec]]:
    """One vehicle per drone: its home (lat, lon, alt AMSL) on its own pad at its station (the pad the
    dispatcher flies it from and back to: :func:`fleet.dispatch.home_pads`, at the default
    ``pad_spacing_m``), and its spec (``drone{i + 1}``, sysid i + 1, no connection yet). Each home is
    also a charging pad (:func:`charging_pads`)."""
    table = instance.table()
    pads = home_pads(world, instance, DispatchOptions().pad_spacing_m)
    geo = world.to_geodetic(pads) if pads else []
    homes, specs = [], []
    for i in range(table.n_drones):
        lat, lon, alt = geo[i]
        homes.append((float(lat), float(lon), float(alt)))
        specs.append(VehicleSpec(f"drone{i + 1}", "", i + 1, int(table.drone_station[i])))
    return homes, specs


def charging_pads(homes: Sequence[Sequence[float]]) -> list[tuple[float, float]]:
    """The simulator's charging stations (lat, lon, degrees) for vehicles at ``homes``: a charger on every
    home pad (a vehicle charges landed within the station radius of one, 5 m, and a station's pads are
    ``pad_spacing_m`` apart)."""
    return [(float(h[0]), float(h[1])) for h in homes]
