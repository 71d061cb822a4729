"""Seats guessed from a chair's back alone: chairs pushed under a table, their seats unseen.

A chair pushed in under a table shows, from most of a scan path, only the top of its back
above the table's edge: its seat, and often its legs, stay hidden under the top (or, the
chair standing just outside the table, behind the table's edge). Such an
object has no horizontal surface to sit on (``surfaces.py`` finds no seat region, not even
a strip) and is left as ``other``; a back that touches the table's edge falls into the table's
object, and the parts of a table's object rising over its top at its edge are looked at in the
same way (``backs_over_a_top``; ``seats.detect`` makes such a back an object of its own). Its
points (or, where legs and a seat's underside seen below the top joined it, its points over a table's
height) form a thin vertical plate, flat or bowed (thin about a parabola along it: office chairs'
backs curve), as wide as a chair's back, reaching 0.7-1.25 m, standing within 0.35 m of a table
top, facing it, and rising above it. (``seats.detect`` drops a guess where a seat was found
already: a back split off its chair's seat.)
The guessed seat lies in front of the plate (toward the table), a usual seat depth from it,
a usual seat height under the table's top, facing the table, with a low confidence.

Failure cases: a plate of another kind near a table's edge (a board leaning on it, the back
of a bench against a desk, a screen standing at a desk's back edge) gives a false chair; a back seen with its seat's front half is
left to ``surfaces.py``; a chair whose back reaches no higher than the top is not guessed.

Everything is in the world frame (metres, +Z up, floor z = 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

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
    edge_band: float = 0.15  # a back in a table's object stands at most this far in from the top's edge


def seat_behind_back(points: np.ndarray, tops: list[Surface],
                     p: HiddenSeatParams = HiddenSeatParams()) -> tuple[np.ndarray, np.ndarray] | None:
    """(center (3,), forward (3,)) of a seat guessed from an object that is only a chair's back, or None.

    Args:
        points: (n, 3) float64, world frame, metres: the object's points.
        tops: horizontal surfaces of the scan's objects (table tops among them).
        p: thresholds.
    """
    # legs and a seat's underside seen below the table's top make the object no plate: its back is what rises
    # over the top (whose height is at least ``table_z[0]``)
    plate = _plate(points, p) or _plate(points[points[:, 2] > p.table_z[0]], p)
    if plate is None:
        return None
    center, normal, top = plate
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


def _plate(points: np.ndarray, p: HiddenSeatParams) -> tuple[np.ndarray, np.ndarray, float] | None:
    """(centre (2,) xy, unit normal (2,) xy, top height) of ``points`` (n, 3) when they form a chair's back:
    a thin vertical plate as wide and as high as one; else None."""
    if len(points) < p.min_points:
        return None
    center, axes, half = _rectangle(points[:, :2])
    thin = int(np.argmin(half))
    if _thickness(points[:, :2] - center, axes[1 - thin], axes[thin]) > p.max_thickness or \
            not p.width[0] <= 2 * half[1 - thin] <= p.width[1]:
        return None
    top = float(np.percentile(points[:, 2], 98))
    if not p.top[0] <= top <= p.top[1]:
        return None
    return center, axes[thin], top


def backs_over_a_top(points: np.ndarray, top: Surface, p: HiddenSeatParams = HiddenSeatParams(),
                     cell: float = 0.05) -> list[np.ndarray]:
    """(n,) bool masks over a table's object's ``points`` (n, 3), one per part that rises over its ``top``
    at its edge: chairs' backs that touch the table (pushed in, seen from across it) fall into its object,
    their seats hidden under it.

    Points ``above_table`` over the top, in connected clusters of a ``cell`` metres xy grid, each with its
    centre within ``edge_band`` of the top's edge (a lamp or a screen on the table stands further in).
    """
    if not p.table_z[0] <= top.height <= p.table_z[1]:
        return []  # a shelf under the table, a board above it: not the top chairs stand at
    rows = np.flatnonzero(points[:, 2] > top.height + p.above_table)
    up = points[rows]
    if len(up) < p.min_points:
        return []
    lo = up[:, :2].min(axis=0)
    ij = np.floor((up[:, :2] - lo) / cell).astype(np.int64)
    img = np.zeros(ij.max(axis=0) + 1, dtype=bool)
    img[ij[:, 0], ij[:, 1]] = True
    labels, n = ndimage.label(img, structure=np.ones((3, 3)))
    which = labels[ij[:, 0], ij[:, 1]]
    out = []
    for k in range(1, n + 1):
        part = up[which == k]
        if len(part) < p.min_points:
            continue
        center = _rectangle(part[:, :2])[0]
        inside = float(np.min(top.half - np.abs(top.local(center[None])[0])))  # < 0: beyond the edge
        if inside <= p.edge_band:
            mask = np.zeros(len(points), dtype=bool)
            mask[rows[which == k]] = True
            out.append(mask)
    return out


def _thickness(rel: np.ndarray, along: np.ndarray, across: np.ndarray) -> float:
    """Metres: the spread across a plate's points (rel (m, 2), xy from its centre) about a parabola along it,
    so that a curved back (an office chair's, bowed 0.1 m over its width) is as thin as a flat one."""
    u, v = rel @ along, rel @ across
    if len(u) < 6:
        return float(np.ptp(v)) if len(v) else 0.0
    fit = np.polyval(np.polyfit(u, v, 2), u)
    return float(np.diff(np.percentile(v - fit, [2, 98]))[0])


def _outside(t: Surface, xy: np.ndarray) -> float:
    """Distance (metres) from a world xy point (2,) to a top's rectangle (0 inside it)."""
    beyond = np.abs(t.local(xy[None])[0]) - t.half
    return float(np.linalg.norm(np.clip(beyond, 0.0, None)))
