"""A world's no-fly zones with time windows, applied by the dispatcher in their windows.

A world's ``no_fly`` entry may carry ``windows`` (UTC instants, :mod:`planner.time_windows`; for instance
the UAS geographical zones of ``skyrelay world import-zones``). Those without windows are in the run's
world from the start, for good, as before; those with windows are not: :class:`ZoneWindows` (owned by the
core) says at each tick which of them to add (:meth:`~fleet.dispatch.recovery.Recovery.add_no_fly`: the
flights whose remaining track crosses the zone are re-planned from where they are, later legs plan around
it and upload the new fence) and which to lift (:meth:`~fleet.dispatch.recovery.Recovery.lift_no_fly`).

Choices, with reasons:

* **The clock.** The core's clock is the vehicles' (``time_boot_ms``, running at the simulator's
  speed-up); a window's UTC instant ``u`` is vehicles' second ``u - epoch_unix_s``, where
  ``epoch_unix_s`` is the UTC instant at which the vehicles' clock read 0: the run's start time
  (``DispatchOptions.start_unix_s``, default the wall time when :meth:`~fleet.dispatch.Dispatcher.run`
  begins) less the vehicles' clock then. So against the simulator at speed-up 60 an hour's window lasts a
  minute of wall time, as everything else of the run does. The epoch is kept in the run's store
  (``meta.zones_epoch_unix_s``), so a resumed run reads the windows on the same clock.
* **A lead.** The planner is not time-aware, so a zone is added ``lead_s`` (vehicles' seconds, default
  30) before each window opens: the flights that would cross it are re-planned and uploaded while it is
  not yet in force, not while they are in it. It is lifted when its window closes (flights planned around
  it keep their legs: still clear).
* **Planned on paper with the zones due at the start.** The schedule's prediction (before the run, so
  before the vehicles' clock is known) plans over :func:`world_at` the run's start time: the zones
  without windows and the windowed ones due then. Planning it over every windowed zone would keep the
  legs (and the planner cache the run starts from) around zones that are not in force.
* **Stateless.** A zone is due to be present when some window holds ``epoch + now`` (less the lead at
  its start); the core's world says whether it is present. Nothing else is kept, so a resume, whose
  world is the stored one, needs no state of its own.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace

from planner import Prism, World

__all__ = ["ZoneWindows", "DEFAULT_LEAD_S", "world_at"]

DEFAULT_LEAD_S = 30.0


class ZoneWindows:
    """The windowed zones of a run (module docstring). ``zones``: prisms with ``windows`` (UTC Unix s);
    ``epoch_unix_s``: the UTC instant at which the vehicles' clock read 0 (None until the run starts);
    ``lead_s``: how early a zone is added, vehicles' seconds."""

    def __init__(self, zones: Sequence[Prism], lead_s: float = DEFAULT_LEAD_S,
                 epoch_unix_s: float | None = None) -> None:
        for z in zones:
            if not z.windows or z.id is None:
                raise ValueError(f"a windowed zone needs an id and windows: {z.to_dict()}")
        self.zones = tuple(zones)
        self.lead_s = float(lead_s)
        self.epoch_unix_s = epoch_unix_s

    def due(self, zone: Prism, now_s: float) -> bool:
        """Whether ``zone`` should be in the run's world at vehicles' second ``now_s``."""
        t = self.epoch_unix_s + now_s
        return any(start - self.lead_s <= t < end for start, end in zone.windows)

    def changes(self, now_s: float, present: Iterable[str | None]) -> tuple[list[Prism], list[Prism]]:
        """(zones to add, zones to lift) at vehicles' second ``now_s``, given the ids of the zones in the
        run's world; nothing before the epoch is known."""
        if self.epoch_unix_s is None:
            return [], []
        ids = set(present)
        add = [z for z in self.zones if z.id not in ids and self.due(z, now_s)]
        lift = [z for z in self.zones if z.id in ids and not self.due(z, now_s)]
        return add, lift

    def to_vehicle_clock(self, unix_s: float) -> float:
        """A UTC instant as the vehicles' second (the epoch must be known)."""
        return unix_s - self.epoch_unix_s


def world_at(world: World, unix_s: float, lead_s: float = DEFAULT_LEAD_S) -> World:
    """``world`` with the windowed no-fly zones that are not due at UTC ``unix_s`` left out (a zone is due
    from ``lead_s`` before a window opens to its end); ``world`` itself when it has none to leave out."""
    kept = tuple(z for z in world.no_fly
                 if not z.windows or any(start - lead_s <= unix_s < end for start, end in z.windows))
    return world if len(kept) == len(world.no_fly) else replace(world, no_fly=kept)
