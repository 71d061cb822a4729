"""Start positions: standing people at free, reachable floor, apart from each other.

Candidates are the grid cells with ``GridParams.spawn_radius`` of clearance (so nobody starts
inside or against furniture or a wall) from which every seat's front point that is reachable at
all can be reached, and at least ``keep_off_seats`` from any front point (people start away from
the seats, not on the way into one). They are drawn in a seeded random order and kept when at
least ``separation`` from every start already kept (people do not overlap).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from scenesit.errors import ScenesitError
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.planner import CostField


@dataclass(frozen=True)
class SpawnParams:
    """Spawn settings (metres)."""

    separation: float = 0.9  # between two people's start points
    keep_off_seats: float = 0.8  # from every seat's front point


def spawn_points(space: FreeSpace, fields: Sequence[CostField | None], n: int, rng: np.random.Generator,
                 params: SpawnParams = SpawnParams()) -> np.ndarray:
    """Draw n start points.

    Args:
        space: the grid.
        fields: the seats' cost fields (``seating.seat_fields``); a start must reach every seat
            that has one with a finite cost somewhere.
        n: number of people.
        rng: the random generator (seeded by the caller).
        params: separation settings.

    Returns:
        (n, 2) float64 world xy, metres.

    Raises:
        ScenesitError: fewer than n such points fit in the room.
    """
    ok = space.clearance >= space.params.spawn_radius
    goals = [f for f in fields if f is not None and np.isfinite(f.cost).sum() > 1]
    for f in goals:
        ok &= np.isfinite(f.cost)
    cand = np.argwhere(ok)
    xy = space.to_world(cand)
    for f in goals:
        xy = xy[np.linalg.norm(xy - f.goal, axis=1) >= params.keep_off_seats]
    xy = xy[rng.permutation(len(xy))]
    kept: list[np.ndarray] = []
    for p in xy:
        if all(np.linalg.norm(p - q) >= params.separation for q in kept):
            kept.append(p)
            if len(kept) == n:
                return np.array(kept)
    raise ScenesitError(f"room for {len(kept)} people to stand apart on the free floor, not {n}: "
                        "ask for fewer with --humans")
