"""Pictures of a schedule (matplotlib, Agg backend, PNG): the Gantt chart and the map.

* :func:`gantt`: one row per drone that flies (labelled ``drone@station``), a bar per operation coloured
  by job (label ``job.index``), the charging after each flight in grey, the makespan and, when known,
  the lower bound as vertical lines. Time in seconds.
* :func:`route_map`: cells (magenta ids), stations (blue ids, a ring for the ones moved out of a
  building), the depot (yellow), destinations (red) and each job's route, ENU metres, equal axes; the
  world's buildings underneath when given.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from fleet.schedule import Schedule  # noqa: E402

__all__ = ["gantt", "route_map"]

_MAX_LABELLED_BARS = 400


def gantt(schedule: Schedule, path: str | Path, title: str | None = None) -> Path:
    """Write the Gantt chart of ``schedule`` to ``path`` (PNG); returns the path."""
    t = schedule.table
    drones = sorted({o.drone for o in schedule.operations})
    row = {d: i for i, d in enumerate(drones)}
    height = max(3.0, 0.22 * len(drones) + 1.5)
    fig, ax = plt.subplots(figsize=(12, min(height, 60)))
    cmap = plt.get_cmap("tab20")
    label = len(schedule.operations) <= _MAX_LABELLED_BARS
    for d in drones:
        for kind, a, b, op in schedule.timeline(d):
            if kind == "charge":
                ax.barh(row[d], b - a, left=a, height=0.35, color="0.85", edgecolor="none")
                continue
            o = schedule.operations[op]
            ax.barh(row[d], b - a, left=a, height=0.7, color=cmap(o.job % 20), edgecolor="black", linewidth=0.3)
            if label:
                ax.text((a + b) / 2, row[d], f"{t.jobs[o.job].id}.{o.index}", ha="center", va="center",
                        fontsize=5)
    ax.axvline(schedule.makespan, color="red", linewidth=1, label=f"makespan {schedule.makespan:.2f} s")
    if schedule.lower_bound is not None:
        ax.axvline(schedule.lower_bound, color="green", linestyle="--", linewidth=1,
                   label=f"lower bound {schedule.lower_bound:.2f} s")
    ax.set_yticks(range(len(drones)))
    ax.set_ylim(-0.6, len(drones) - 0.4)
    ax.set_yticklabels([f"{d}@{int(t.drone_station[d])}" for d in drones], fontsize=5 if len(drones) > 40 else 7)
    ax.set_xlim(0, schedule.makespan * 1.02 if schedule.makespan > 0 else 1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("drone@station")
    ax.set_title(title or f"{schedule.algorithm or 'schedule'}: {len(t.jobs)} jobs, {t.n_drones} drones, "
                 f"idle drones {schedule.idle_drones_pct:.1f} %")
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def route_map(schedule: Schedule, path: str | Path, title: str | None = None, world=None) -> Path:
    """Write the map of cells, stations, depot, destinations and routes to ``path`` (PNG); with a
    ``world``, its building footprints (grey) and no-fly zones (red) underneath."""
    t = schedule.table
    m = t.model
    fig, ax = plt.subplots(figsize=(9, 8))
    if world is not None:
        for prisms, colour in ((world.obstacles, "0.75"), (world.no_fly, "mistyrose")):
            for p in prisms:
                ax.add_patch(PolygonPatch(p.footprint, closed=True, facecolor=colour, edgecolor="none"))
    for c in m.cells:
        ax.add_patch(PolygonPatch(m.cell_polygon(c.id), closed=True, fill=False, edgecolor="0.6", linewidth=0.6))
        if len(m.cells) <= 200:
            ax.text(*c.centre, str(c.id), color="magenta", fontsize=6, ha="center", va="center")
    xs = [s.x for s in m.stations]
    ys = [s.y for s in m.stations]
    ax.scatter(xs, ys, s=12, color="blue", zorder=3)
    moved = [s for s in m.stations if s.moved_from is not None]
    if moved:
        ax.scatter([s.x for s in moved], [s.y for s in moved], s=60, facecolors="none", edgecolors="blue",
                   zorder=3, label="moved out of a building")
    if len(m.stations) <= 300:
        for s in m.stations:
            ax.text(s.x, s.y, f" {s.id}", color="blue", fontsize=5, va="bottom")
    cmap = plt.get_cmap("tab20")
    for j, (job, route) in enumerate(zip(t.jobs, t.routes, strict=True)):
        depot = next(d for d in m.depots if d.id == job.depot)
        pts = [depot.xy] + [m.stations[s].xy for s in route] + [job.destination[:2]]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=cmap(j % 20), linewidth=0.8, alpha=0.8)
    ax.scatter([j.destination[0] for j in t.jobs], [j.destination[1] for j in t.jobs], s=14, color="red",
               zorder=4, label="destinations")
    ax.scatter([d.x for d in m.depots], [d.y for d in m.depots], s=120, color="gold", edgecolors="black",
               marker="*", zorder=5, label="depot")
    x0, y0, x1, y1 = m.region
    ax.set_xlim(x0 - m.side_m, x1 + m.side_m)
    ax.set_ylim(y0 - m.side_m, y1 + m.side_m)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_title(title or f"{len(m.cells)} cells, {len(m.stations)} stations, {len(t.jobs)} jobs")
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
