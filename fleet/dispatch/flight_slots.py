"""The dispatcher's side of the airspace (issue 11 items 2-3): every leg reserves its operational intent
before it is uploaded, and the intent follows the flight.

:class:`FlightSlots` wraps one :class:`fleet.airspace.Airspace` (4D volumes of each leg's timeline,
separation minima ``separation_h_m`` / ``separation_v_m``, reserved with a 1 m buffer for the
vehicles' tracking error) and one :class:`fleet.airspace.Vertiport`
per station, each of its home pads with an approach volume of its own (one vehicle at a time in each;
the radius half the smallest distance between two of the station's pads, at most half
``pad_spacing_m``; where two pads are closer than twice :data:`MIN_PAD_RADIUS_M`, the
station keeps one volume for all its pads, as pads that close cannot work in parallel), so take-offs
and landings at different pads of a station proceed in parallel, kept apart by the separation minima
as every flight is. Choice: per pad rather than the station-wide volume of earlier rounds, which passed
a station's take-offs one at a time (issue 23 item 2). On ``bench/dispatch.py``'s instance (40
parcels, 126 drones; the prediction before the run, no simulator) deconfliction added 88 s to the
predicted makespan (868 s without the airspace, 956 s with station-wide volumes), 21 s of it the
volumes (935 s without any); per-pad volumes predict 940 s, and 3,839 s of holds against 4,227 s:

* :meth:`reserve` before the upload: the leg at the cruise altitude, else at another altitude layer (the
  leg is planned again at that altitude; layers from 30 m, one reserved vertical minimum apart), else a
  ground hold until the first free take-off (the core keeps the vehicle landed on its pad until then),
  each checked against the active intents and the approach volume of the vehicle's home pad at its
  take-off and at its landing (it takes off from and lands at home);
* :meth:`started` when the vehicle is seen flying the mission: the intent is activated, and re-issued at
  the real take-off time when the upload made it late (``intent_slack_s`` is the early/late margin every
  intent carries for that);
* :meth:`progress` as it flies (volumes already passed end), :meth:`reissue` when the flight is
  re-planned in the air (a new no-fly zone), :meth:`end` when it lands, fails or is cancelled.

Intents live in memory, derived from the store: each flight's timeline is stored with its leg, so a
resumed run re-reserves the flights under way (:meth:`restore`). Times are dispatcher-clock seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping, Sequence

import numpy as np

from fleet.airspace import Airspace, IntentState, Reservation, SeparationMinima, Vertiport
from fleet.dispatch.operation import PlannedLeg
from fleet.dispatch.options import DispatchOptions
from fleet.dispatch.parcels import Spots
from fleet.instance import Instance
from fleet.timing import vertical_pass_s
from planner import World

__all__ = ["FlightSlots", "flight_slots", "APPROACH_TOP_M", "MIN_PAD_RADIUS_M"]

#: top of each approach volume, m above its station's ground (the radius: see the module docstring)
APPROACH_TOP_M = 15.0
#: the smallest radius of a pad's own approach volume, m; closer pads share the station's one
MIN_PAD_RADIUS_M = 1.0


def flight_slots(world: World, instance: Instance, spots: Spots, options: DispatchOptions) -> FlightSlots | None:
    """The run's airspace (None with ``options.airspace`` off): a vertiport per station with its drones'
    home pads (``spots.home``), the options' separation minima, slack and longest hold."""
    if not options.airspace:
        return None
    stations = instance.model.stations
    pads: dict[str, list[tuple[float, float]]] = {}
    for d, st in enumerate(instance.table().drone_station.tolist()):
        pads.setdefault(f"s{stations[st].id}", []).append(spots.home(d)[:2])
    o = options
    return FlightSlots(world, [(f"s{st.id}", st.position) for st in stations], pads=pads,
                       horizontal_m=o.separation_h_m, vertical_m=o.separation_v_m, slack_s=o.intent_slack_s,
                       max_hold_s=o.max_hold_s, pad_radius_m=o.pad_spacing_m / 2.0)


class FlightSlots:
    """See the module docstring. ``stations``: (name, (x, y, z) ENU m) of every station; ``pads``: the
    home pads (x, y ENU m) by station name (default: its centre); ``pad_radius_m``: the largest radius
    of a pad's approach volume (None: one volume of 20 m for the whole station)."""

    def __init__(self, world: World, stations: Sequence[tuple[str, Sequence[float]]], *, horizontal_m: float,
                 vertical_m: float, slack_s: float, max_hold_s: float, buffer_m: float = 1.0,
                 lowest_layer_m: float = 30.0, n_layers: int = 8,
                 pads: Mapping[str, Sequence[Sequence[float]]] | None = None,
                 pad_radius_m: float | None = None) -> None:
        # the minima reserved carry a buffer for the vehicles' tracking error (measured separation must
        # hold, not only the planned one), and the altitude layers are that far apart
        minima = SeparationMinima(horizontal_m + buffer_m, vertical_m + buffer_m)
        self.air = Airspace(minima, origin=world.origin, uncertainty_s0=slack_s)
        self.layers_m = tuple(lowest_layer_m + k * minima.vertical_m for k in range(n_layers))
        vertical = vertical_pass_s(APPROACH_TOP_M)
        pads = pads or {}
        self.ports: dict[str, Vertiport] = {}
        for name, pos in stations:
            at = pads.get(name) or [tuple(pos[:2])]
            radius = None if pad_radius_m is None else min(pad_radius_m, _nearest_gap_m(at) / 2.0)
            if radius is not None and radius < MIN_PAD_RADIUS_M:
                radius = None  # pads (nearly) on top of each other: one volume for the station
            self.ports[name] = Vertiport(name, pos, at, approach_top_m=APPROACH_TOP_M, vertical_s=vertical,
                                         pad_radius_m=radius)
        self.max_hold_s = max_hold_s
        self.intent_of: dict[str, str] = {}

    def reserve(self, vehicle: str, station: str, build: Callable[[float], PlannedLeg], cruise_alt_m: float,
                now_s: float, *, max_hold_s: float | None = None, layers: bool = True,
                ignore: Collection[str] = ()) -> tuple[PlannedLeg, Reservation]:
        """The leg to fly (built by ``build(cruise_alt_m)``, or at another layer unless ``layers`` is
        False) and its reservation, held at most ``max_hold_s`` (default the slots'), the intents in
        ``ignore`` as if they were not there (:meth:`fleet.airspace.Airspace.reserve`; so is
        ``build.lower_bound_s``, the seconds a layer's leg cannot beat, when ``build`` has one); raises
        AirspaceError."""
        built: dict[float, PlannedLeg] = {}

        def candidates(alt: float):
            if alt not in built:
                built[alt] = build(alt)
            return built[alt].timeline

        port = self.ports.get(station)
        alts = tuple(sorted({*self.layers_m, cruise_alt_m})) if layers else (cruise_alt_m,)
        r = self.air.reserve(vehicle, candidates, earliest_s=now_s, cruise_alt_m=cruise_alt_m, layers_m=alts,
                             max_hold_s=self.max_hold_s if max_hold_s is None else max_hold_s, departure=port,
                             arrival=port, ignore=ignore, lower_bound_s=getattr(build, "lower_bound_s", None))
        self.intent_of[vehicle] = r.intent_id
        return built[r.cruise_alt_m], r

    def restore(self, vehicle: str, leg: PlannedLeg, start_s: float) -> None:
        """A flight under way found on resume: its intent, as flown (from ``start_s``), active."""
        if leg.timeline is None:
            return
        r = self.air.reserve(vehicle, lambda alt: leg.timeline, earliest_s=start_s, cruise_alt_m=leg.cruise_alt_m,
                             layers_m=(leg.cruise_alt_m,), max_hold_s=1e9)
        self.air.reissue(r.intent_id, leg.timeline, start_s)
        self.air.activate(r.intent_id, start_s)
        self.intent_of[vehicle] = r.intent_id

    def started(self, vehicle: str, leg: PlannedLeg, start_s: float) -> None:
        intent = self.intent_of.get(vehicle)
        if intent is None:
            return
        if abs(self.air.intent(intent).start_s - start_s) > 1.0 and leg.timeline is not None:
            self.air.reissue(intent, leg.timeline, start_s)
        if self.air.intent(intent).state is IntentState.ACCEPTED:
            self.air.activate(intent, start_s)

    def progress(self, vehicle: str, now_s: float, flown_s: float) -> None:
        intent = self.intent_of.get(vehicle)
        if intent is not None:
            self.air.progress(intent, now_s, flown_s=flown_s)

    def reissue(self, vehicle: str, leg: PlannedLeg, start_s: float) -> int:
        """A re-planned flight (from the air at ``start_s``); returns the intents it now meets."""
        intent = self.intent_of.get(vehicle)
        if intent is None or leg.timeline is None:
            return 0
        r = self.air.reissue(intent, leg.timeline, start_s)  # keeps its state (Activated: it is flying)
        return len(r.conflicts)

    def end(self, vehicle: str, now_s: float) -> None:
        intent = self.intent_of.pop(vehicle, None)
        if intent is not None:
            self.air.end(intent, now_s)

    def geojson(self, epoch_unix_s: float, *, run_id: str, uss_base_url: str) -> dict:
        """``intents.geojson`` (ASTM F3548 operational intents, :mod:`fleet.airspace.geojson`);
        ``epoch_unix_s``: Unix time of clock 0; ``run_id``: the run's id; ``uss_base_url``: the service's."""
        return self.air.to_geojson(epoch_unix_s, run_id=run_id, uss_base_url=uss_base_url)


def _nearest_gap_m(pads: Sequence[Sequence[float]]) -> float:
    """The smallest distance between two of ``pads`` (x, y m); infinite for one pad."""
    xy = np.asarray(pads, dtype=float)[:, :2]
    if len(xy) < 2:
        return math.inf
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    np.fill_diagonal(d, math.inf)
    return float(d.min())
