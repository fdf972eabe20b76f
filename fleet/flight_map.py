"""Maps of a flown dispatch: buildings, no-fly zones, cells, stations, depots and every vehicle's track.

Two renderings of the same picture, both in the world's local ENU metres (x east, y north):

* :func:`write_map_png`, with matplotlib (Agg backend, no display needed);
* :func:`write_map_html`, one self-contained HTML page with an inline SVG and a few lines of script for
  hover labels: it opens offline (no tiles, no external scripts), which a map over web tiles cannot.

Tracks are given as ``{vehicle: (n, 3) array}`` in ENU metres; convert telemetry with
``World.from_geodetic`` first.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_map_png", "write_map_html", "TRACK_COLOURS"]

TRACK_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf")


def _cells(model: Any) -> list[np.ndarray]:
    return [np.asarray(model.cell_polygon(i)) for i in range(len(model.cells))]


def write_map_png(path: str | Path, world: Any, model: Any, tracks: Mapping[str, np.ndarray],
                  destinations: Sequence[tuple[str, float, float]] = (), title: str = "") -> None:
    """Draw the map to a PNG file (metres, north up)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as MplPolygon

    b = world.bounds
    aspect = (b.ymax - b.ymin) / max(b.xmax - b.xmin, 1e-9)
    fig, ax = plt.subplots(figsize=(9, max(4.0, min(14.0, 9 * aspect))), dpi=110)
    for p in world.obstacles:
        ax.add_patch(MplPolygon(p.footprint, closed=True, fc="#bbbbbb", ec="#888888", lw=0.3))
    for p in world.no_fly:
        ax.add_patch(MplPolygon(p.footprint, closed=True, fc="#ff000022", ec="#cc0000", lw=0.8, ls="--"))
    for ring in _cells(model):
        ax.add_patch(MplPolygon(ring, closed=True, fill=False, ec="#4a90d9", lw=0.6, alpha=0.6))
    sx = [s.x for s in model.stations]
    sy = [s.y for s in model.stations]
    ax.scatter(sx, sy, s=14, c="#1565c0", marker="^", zorder=4, label="stations")
    for d in model.depots:
        ax.scatter([d.x], [d.y], s=90, c="#000000", marker="s", zorder=5, label="depot")
    if destinations:
        ax.scatter([d[1] for d in destinations], [d[2] for d in destinations], s=30, c="#e65100", marker="*",
                   zorder=5, label="destinations")
    for i, (vid, track) in enumerate(sorted(tracks.items())):
        t = np.asarray(track)
        if len(t) >= 2:
            ax.plot(t[:, 0], t[:, 1], lw=1.0, color=TRACK_COLOURS[i % len(TRACK_COLOURS)], zorder=6,
                    label=vid if i < 10 else None)
    ax.set_xlim(b.xmin, b.xmax)
    ax.set_ylim(b.ymin, b.ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_map_html(path: str | Path, world: Any, model: Any, tracks: Mapping[str, np.ndarray],
                   destinations: Sequence[tuple[str, float, float]] = (), title: str = "skyrelay") -> None:
    """Write one self-contained HTML page (inline SVG, no network) with the same content as the PNG."""
    b = world.bounds
    w, h = b.xmax - b.xmin, b.ymax - b.ymin

    def pts(a: np.ndarray) -> str:
        a = np.asarray(a, dtype=float)
        return " ".join(f"{x - b.xmin:.1f},{b.ymax - y:.1f}" for x, y in a[:, :2])

    parts = [f'<rect x="0" y="0" width="{w:.1f}" height="{h:.1f}" fill="#fafafa"/>']
    for p in world.obstacles:
        parts.append(f'<polygon class="b" points="{pts(p.footprint)}"><title>{html.escape(str(p.id))} '
                     f'{p.zmin:g}-{p.zmax:g} m</title></polygon>')
    for p in world.no_fly:
        parts.append(f'<polygon class="nf" points="{pts(p.footprint)}"><title>no-fly {html.escape(str(p.id))}'
                     f'</title></polygon>')
    for i, ring in enumerate(_cells(model)):
        parts.append(f'<polygon class="c" points="{pts(ring)}"><title>cell {i}</title></polygon>')
    r = max(w, h) / 300
    for s in model.stations:
        parts.append(f'<circle class="s" cx="{s.x - b.xmin:.1f}" cy="{b.ymax - s.y:.1f}" r="{r * 1.5:.1f}">'
                     f'<title>station {s.id} ({s.drones} drones)</title></circle>')
    for d in model.depots:
        parts.append(f'<rect class="d" x="{d.x - b.xmin - 3 * r:.1f}" y="{b.ymax - d.y - 3 * r:.1f}" '
                     f'width="{6 * r:.1f}" height="{6 * r:.1f}"><title>depot</title></rect>')
    for name, x, y in destinations:
        parts.append(f'<circle class="dst" cx="{x - b.xmin:.1f}" cy="{b.ymax - y:.1f}" r="{r * 2:.1f}">'
                     f'<title>destination of {html.escape(str(name))}</title></circle>')
    legend = []
    for i, (vid, track) in enumerate(sorted(tracks.items())):
        t = np.asarray(track)
        if len(t) < 2:
            continue
        colour = TRACK_COLOURS[i % len(TRACK_COLOURS)]
        parts.append(f'<polyline class="t" stroke="{colour}" points="{pts(t)}"><title>{html.escape(vid)}'
                     f'</title></polyline>')
        legend.append(f'<span style="color:{colour}">&#9632; {html.escape(vid)}</span>')
    stroke = max(w, h) / 600
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 1em; }}
svg {{ border: 1px solid #ccc; max-width: 100%; height: auto; }}
.b {{ fill: #bbb; stroke: #888; stroke-width: {stroke / 2:.2f}; }}
.nf {{ fill: rgba(255,0,0,0.12); stroke: #c00; stroke-width: {stroke:.2f}; stroke-dasharray: 4 2; }}
.c {{ fill: none; stroke: #4a90d9; stroke-width: {stroke:.2f}; opacity: 0.6; }}
.s {{ fill: #1565c0; }} .d {{ fill: #000; }} .dst {{ fill: #e65100; }}
.t {{ fill: none; stroke-width: {stroke * 2:.2f}; }}
.t:hover {{ stroke-width: {stroke * 5:.2f}; }}
</style></head><body>
<h1>{html.escape(title)}</h1>
<p>East-north map in metres of the world's local frame; hover for names. {" ".join(legend)}</p>
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w:.1f} {h:.1f}" width="900">
{chr(10).join(parts)}
</svg>
</body></html>
"""
    Path(path).write_text(page, encoding="utf-8")
