"""Pictures of a schedule (matplotlib, Agg backend, PNG): the Gantt chart and the map.

* :func:`gantt`: one row per drone that flies, named as the dispatcher's report names it (``drone1``
  for drone 0, with its station); the planned flights coloured by job (label ``job.index``) and the
  planned charging in grey; given a run's flown intervals, the flown flights beside them (hatched); the
  makespans and the lower bound as vertical lines, and a legend for every mark. Time in seconds.
* :func:`route_map`: cells (magenta ids), stations (blue ids, a ring for the ones moved out of a
  building), the depot (yellow), destinations (red) and each job's route, ENU metres, equal axes; the
  world's buildings underneath when given.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from fleet.schedule import Schedule  # noqa: E402

__all__ = ["gantt", "route_map", "drone_names", "flown_from_report", "FlownIntervals"]

_LABEL_PT = 7.0
"""Font size of bar labels and drone names; a label is drawn only where its bar is wide enough for it."""

FlownIntervals = Mapping[str, Sequence[tuple[float, float, str]]]
"""Flown flights by drone name: ``(start_s, end_s, label)`` on the schedule's clock (seconds from the run's
start, which is the schedule's t = 0); ``label`` is ``"job.index"`` (as the planned bars) or free text."""


def drone_names(schedule: Schedule) -> list[str]:
    """The default name of every drone of the schedule: ``drone1`` for drone 0, as the dispatcher and the
    demo name their vehicles (``fleet.dispatch.inputs``), so the chart's rows match the report's."""
    return [f"drone{d + 1}" for d in range(schedule.table.n_drones)]


def flown_from_report(report: Mapping, t0_s: float = 0.0) -> dict[str, list[tuple[float, float, str]]]:
    """The flown intervals of a dispatch report for :func:`gantt`: ``report["drones"][k]["flights"]``, each
    ``[start_s, end_s, label]`` on the run's clock, shifted by ``t0_s`` (the run's time at the schedule's
    t = 0). Drones without ``flights`` are left out."""
    return {d["id"]: [(float(a) - t0_s, float(b) - t0_s, str(label)) for a, b, label in d["flights"]]
            for d in report.get("drones", []) if d.get("flights")}


def gantt(schedule: Schedule, path: str | Path, title: str | None = None, *,
          flown: FlownIntervals | None = None, names: Sequence[str] | None = None) -> Path:
    """Write the Gantt chart of ``schedule`` to ``path`` (PNG); returns the path.

    One row per drone that flies (planned or flown), named ``names[d]`` (default :func:`drone_names`) with
    its home station. The planned flights are the upper bar of a row, coloured by job and labelled
    ``job.index``; the planned charging at home is a thin grey strip under them. With ``flown`` (the
    intervals of a run, e.g. from its report), each row also gets its flown flights as a hatched lower
    bar in the same job colour (black outline when the label is no job of the schedule), so plan and
    flight read side by side. Vertical lines: the planned makespan, the lower bound when known, and the
    flown makespan. Time in seconds; everything on the chart is in its legend.
    """
    import matplotlib.patches as mpatches
    from matplotlib.lines import Line2D

    t = schedule.table
    names = list(names) if names is not None else drone_names(schedule)
    if len(names) != t.n_drones:
        raise ValueError(f"{len(names)} names for {t.n_drones} drones")
    flown = {k: list(v) for k, v in (flown or {}).items() if v}
    by_name = {n: d for d, n in enumerate(names)}
    unknown = sorted(set(flown) - set(by_name))
    if unknown:
        raise ValueError(f"flown intervals of drones the schedule does not have: {', '.join(unknown)}")
    drones = sorted({o.drone for o in schedule.operations} | {by_name[n] for n in flown})
    row = {d: i for i, d in enumerate(drones)}
    job_of = {f"{t.jobs[o.job].id}.{o.index}": o.job for o in schedule.operations}
    end = max([schedule.makespan] + [b for v in flown.values() for _, b, _ in v]) or 1.0
    width_in = 13.0
    fig, ax = plt.subplots(figsize=(width_in, min(max(3.0, 0.42 * len(drones) + 1.8), 80)))
    pt_per_s = (width_in - 2.5) * 72.0 / (end * 1.03)
    cmap = plt.get_cmap("tab20")
    upper = -0.2 if flown else 0.0  # the y axis runs downwards: the planned bar above the flown one
    bar = 0.36 if flown else 0.62

    def label(a: float, b: float, y: float, text: str, boxed: bool = False) -> None:
        if (b - a) * pt_per_s >= 0.62 * _LABEL_PT * len(text) + 4:
            box = {"facecolor": "white", "edgecolor": "none", "pad": 0.6, "alpha": 0.85} if boxed else None
            ax.text((a + b) / 2, y, text, ha="center", va="center", fontsize=_LABEL_PT, bbox=box)

    for d in drones:
        y = row[d]
        for kind, a, b, op in schedule.timeline(d):
            if kind == "charge":
                ax.barh(y + upper - bar / 2 - 0.06, b - a, left=a, height=0.08, color="0.7", edgecolor="none")
                continue
            o = schedule.operations[op]
            ax.barh(y + upper, b - a, left=a, height=bar, color=cmap(o.job % 20), edgecolor="black", linewidth=0.4)
            label(a, b, y + upper, f"{t.jobs[o.job].id}.{o.index}")
        for a, b, text in flown.get(names[d], ()):
            job = job_of.get(text)
            colour = cmap(job % 20) if job is not None else "white"
            ax.barh(y + 0.2, b - a, left=a, height=0.36, color=colour, edgecolor="0.2", linewidth=0.5, hatch="//")
            label(a, b, y + 0.2, text, boxed=True)
    handles = [mpatches.Patch(facecolor=cmap(0), edgecolor="black", label="planned flight (colour: parcel)")]
    if flown:
        handles.append(mpatches.Patch(facecolor=cmap(0), edgecolor="black", hatch="//",
                                      label="flown flight (same colour, below the plan)"))
    handles.append(mpatches.Patch(facecolor="0.7", label="planned charging at home"))
    ax.axvline(schedule.makespan, color="red", linewidth=1)
    handles.append(Line2D([], [], color="red", linewidth=1, label=f"planned makespan {schedule.makespan:.0f} s"))
    if schedule.lower_bound is not None:
        ax.axvline(schedule.lower_bound, color="green", linestyle="--", linewidth=1)
        handles.append(Line2D([], [], color="green", linestyle="--", linewidth=1,
                              label=f"lower bound {schedule.lower_bound:.0f} s"))
    if flown:
        last = max(b for v in flown.values() for _, b, _ in v)
        ax.axvline(last, color="black", linestyle=":", linewidth=1.2)
        handles.append(Line2D([], [], color="black", linestyle=":", linewidth=1.2,
                              label=f"last flight ends {last:.0f} s"))
    ax.set_yticks(range(len(drones)))
    ax.set_ylim(len(drones) - 0.4, -0.6)  # the first drone on top
    ax.set_yticklabels([f"{names[d]} (station {int(t.drone_station[d])})" for d in drones], fontsize=_LABEL_PT + 1)
    ax.set_xlim(0, end * 1.03)
    ax.set_xlabel("time since the start of the schedule (s)")
    ax.grid(axis="x", color="0.9", linewidth=0.6)
    ax.set_axisbelow(True)
    what = "planned and flown" if flown else "planned"
    ax.set_title(title or f"{schedule.algorithm or 'schedule'} ({what}): {len(t.jobs)} parcels, {len(drones)} of "
                 f"{t.n_drones} drones fly, idle drones {schedule.idle_drones_pct:.1f} %")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=_LABEL_PT + 1,
              frameon=False)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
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
