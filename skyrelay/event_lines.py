"""One line per dispatcher event, and a status line every few seconds, for the terminal."""

from __future__ import annotations

from typing import Any

__all__ = ["format_event"]

_QUIET = ("operation-done", "schedule")


def format_event(kind: str, data: dict[str, Any]) -> str | None:
    """``t=  12.3s grabbed  drone4 p2  index=1``, or None for events not worth a line."""
    if kind in _QUIET:
        return None
    if kind == "status":
        return (f"t={data['t_s']:7.1f}s -- delivered {data['delivered']}/{data['parcels']}, carried {data['carried']}, "
                f"waiting {data['waiting']}, lost {data['lost']}; drones flying {data['flying']}, "
                f"held {data.get('held', 0)}, out {data['out']}")
    extra = " ".join(f"{k}={v:.0f}" if isinstance(v, float) else f"{k}={v}" for k, v in data.items()
                     if k not in ("t_s", "vehicle", "job") and v is not None)
    who = " ".join(str(x) for x in (data.get("vehicle"), data.get("job")) if x)
    return f"t={data['t_s']:7.1f}s {kind:17s} {who:18s} {extra}"
