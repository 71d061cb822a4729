"""Seats guessed from a chair's back alone: chairs pushed under a table, their seats unseen.

A chair pushed in under a table shows, from most of a scan path, only the top of its back
above the table's edge: its seat, and often its legs, stay hidden under the top (or, the
chair standing just outside the table, behind the table's edge). Such an
object has no horizontal surface to sit on (``surfaces.py`` finds no seat region, not even
a strip) and is left as ``other``. Its points form a thin vertical plate, as wide as a
chair's back, reaching 0.7-1.25 m, standing within 0.35 m of a table top, facing it, and
rising above it. (``seats.detect`` drops a guess where a seat was found already: a back split off
its chair's seat.)
The guessed seat lies in front of the plate (toward the table), a usual seat depth from it,
a usual seat height under the table's top, facing the table, with a low confidence.

Failure cases: a plate of another kind near a table's edge (a board leaning on it, the back
of a bench against a desk) gives a false chair; a back seen with its seat's front half is
left to ``surfaces.py``; a chair whose back reaches no higher than the top is not guessed.

Everything is in the world frame (metres, +Z up, floor z = 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenesit.affordance.surfaces import Surface, _rectangle


@dataclass(frozen=True)
class HiddenSeatParams:
    """Thresholds of the back-only guess (lengths in metres)."""

    min_points: int = 30  # a plate seen by fewer points is no evidence
    max_thickness: float = 0.12  # a chair's back is at most this thick ...
    width: tuple[float, float] = (0.3, 0.65)  # ... this wide ...
    top: tuple[float, float] = (0.7, 1.25)  # ... and its top this high (high backs reach 1.2 m)
    above_table: float = 0.05  # it rises at least this far above the table's top ...
    table_z: tuple[float, float] = (0.6, 0.85)  # ... a top this high (a table, a desk) ...
    reach: float = 0.35  # ... whose rectangle lies at most this far from the plate ...
    approach: float = 0.15  # ... and at least this much nearer (or reached) a seat's offset in front of it
    seat_offset: float = 0.22  # the seat's centre this far in front of the plate ...
    seat_below_table: float = 0.29  # ... and this far under the table's top
    confidence: float = 0.3  # the guessed seat's confidence (below a partly seen seat's)


def seat_behind_back(points: np.ndarray, tops: list[Surface],
                     p: HiddenSeatParams = HiddenSeatParams()) -> tuple[np.ndarray, np.ndarray] | None:
    """(center (3,), forward (3,)) of a seat guessed from an object that is only a chair's back, or None.

    Args:
        points: (n, 3) float64, world frame, metres: the object's points.
        tops: horizontal surfaces of the scan's objects (table tops among them).
        p: thresholds.
    """
    if len(points) < p.min_points:
        return None
    center, axes, half = _rectangle(points[:, :2])
    thin = int(np.argmin(half))
    if 2 * half[thin] > p.max_thickness or not p.width[0] <= 2 * half[1 - thin] <= p.width[1]:
        return None
    top = float(np.percentile(points[:, 2], 98))
    if not p.top[0] <= top <= p.top[1]:
        return None
    normal = axes[thin]
    best = None
    for t in tops:
        if not p.table_z[0] <= t.height <= p.table_z[1] or top < t.height + p.above_table:
            continue
        near = _outside(t, center)
        for sign in (1.0, -1.0):
            probe = _outside(t, center + sign * normal * p.seat_offset)
            if near <= p.reach and probe <= max(0.0, near - p.approach):
                if best is None or t.height > best[1]:
                    best = (sign * normal, t.height)
    if best is None:
        return None
    forward, table_z = best
    xy = center + forward * p.seat_offset
    return np.array([xy[0], xy[1], table_z - p.seat_below_table]), np.array([forward[0], forward[1], 0.0])


def _outside(t: Surface, xy: np.ndarray) -> float:
    """Distance (metres) from a world xy point (2,) to a top's rectangle (0 inside it)."""
    beyond = np.abs(t.local(xy[None])[0]) - t.half
    return float(np.linalg.norm(np.clip(beyond, 0.0, None)))
