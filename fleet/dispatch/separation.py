"""Separation between vehicles, measured from their own flown tracks (not from any plan).

:func:`separation` puts every track (``(t_s, lat, lon, alt m AMSL)`` samples, the store's ``track``
table) into the world's ENU frame, resamples all of them on one time grid (``step_s``, linear
interpolation, only inside each track's own time span and where two samples are at most ``max_gap_s``
apart), keeps the airborne samples (more than ``airborne_m`` above the track's first point, the pad it
took off from), and compares every pair at every instant, vectorised over the pairs (an array of pairs
per instant, in chunks of instants, among the vehicles airborne in the chunk). A loss of separation is
an instant where a pair is closer than ``horizontal_m`` horizontally **and** ``vertical_m``
vertically; consecutive instants of one pair are one loss.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from planner import World

__all__ = ["separation"]


def _resample(world: World, samples: Sequence[tuple], grid: np.ndarray, max_gap_s: float,
              airborne_m: float) -> np.ndarray:
    arr = np.array([s[:4] for s in samples if s[1] is not None], dtype=float)
    out = np.full((len(grid), 3), np.nan)
    if len(arr) < 2:
        return out
    t = arr[:, 0]
    enu = world.from_geodetic(arr[:, 1:4])
    for k in range(3):
        out[:, k] = np.interp(grid, t, enu[:, k])
    idx = np.clip(np.searchsorted(t, grid), 1, len(t) - 1)
    gap = t[idx] - t[idx - 1]
    bad = (grid < t[0]) | (grid > t[-1]) | (gap > max_gap_s) | (out[:, 2] - enu[0, 2] <= airborne_m)
    out[bad] = np.nan
    return out


def separation(world: World, tracks: Mapping[str, Sequence[tuple]], horizontal_m: float = 10.0,
               vertical_m: float = 5.0, step_s: float = 0.5, max_gap_s: float = 5.0,
               airborne_m: float = 2.0) -> dict[str, Any]:
    """``{min_3d_m, losses, pairs, horizontal_m, vertical_m, closest}`` (see the module docstring);
    ``min_3d_m`` is None when no two vehicles were airborne at once; ``closest`` names that pair and
    the time."""
    names = sorted(v for v, s in tracks.items() if len(s) >= 2)
    result: dict[str, Any] = {"min_3d_m": None, "losses": 0, "pairs": 0, "horizontal_m": horizontal_m,
                              "vertical_m": vertical_m, "closest": None}
    if len(names) < 2:
        return result
    t0 = min(tracks[v][0][0] for v in names)
    t1 = max(tracks[v][-1][0] for v in names)
    grid = np.arange(t0, t1 + step_s, step_s)
    pos = np.stack([_resample(world, tracks[v], grid, max_gap_s, airborne_m) for v in names], axis=1)  # (T, n, 3)
    best = (np.inf, None, None, None)
    losing: set[tuple[int, int]] = set()   # pairs losing separation at the end of the previous chunk
    pairs_hit: set[tuple[int, int]] = set()
    losses = 0
    for a in range(0, len(grid), 256):
        p = pos[a:a + 256]
        # only the vehicles airborne at some instant of the chunk (a fleet is mostly on the ground: with
        # 126 vehicles every pair at every instant took minutes)
        up = np.nonzero(np.isfinite(p[..., 2]).any(axis=0))[0]
        if len(up) < 2:
            losing = set()
            continue
        iu, ju = np.triu_indices(len(up), k=1)
        d = p[:, up[iu], :] - p[:, up[ju], :]  # (chunk, pairs, 3)
        h = np.hypot(d[..., 0], d[..., 1])
        v = np.abs(d[..., 2])
        d3 = np.sqrt(h * h + v * v)
        lost = (h < horizontal_m) & (v < vertical_m)  # NaN compares False: not airborne, no loss
        keys = [(int(up[i]), int(up[j])) for i, j in zip(iu, ju, strict=True)]
        prev = np.array([k in losing for k in keys], dtype=bool)
        starts = lost & ~np.vstack([prev[None, :], lost[:-1]])
        losses += int(starts.sum())
        pairs_hit.update(keys[k] for k in np.nonzero(lost.any(axis=0))[0])
        losing = {keys[k] for k in np.nonzero(lost[-1])[0]}
        if np.isfinite(d3).any():
            k = np.nanargmin(d3)
            ti, pi = np.unravel_index(k, d3.shape)
            if d3[ti, pi] < best[0]:
                best = (float(d3[ti, pi]), keys[pi], float(grid[a + ti]), None)
    if best[1] is not None:
        result["min_3d_m"] = round(best[0], 2)
        result["closest"] = {"vehicles": [names[best[1][0]], names[best[1][1]]], "t_s": best[2]}
    result["losses"], result["pairs"] = losses, len(pairs_hit)
    return result
