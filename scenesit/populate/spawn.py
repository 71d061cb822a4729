"""Start positions: standing people at free, reachable floor, apart from each other.

Candidates are the grid cells of the *main region*: the largest connected area of cells with
``GridParams.spawn_radius`` of clearance (so nobody starts inside or against furniture or a wall,
and everybody starts on the same open floor), at least ``keep_off_seats`` from every seat's front
point (people start away from the seats, not on the way into one). They are drawn in a seeded random order, those
with ``open_clearance`` first (open floor: someone waiting for their turn in a passage is walked into by
those who must pass), and kept when at least ``separation`` from every start already kept (people do
not overlap). A room too crowded for that tries again with both distances scaled down (``_RELAX``).

People start anywhere on the open floor, not near a seat of their own: starts drawn within 1.75-3.0 weighted
metres of path from a seat each (about 2 m, as ``evaluate`` spawns) seated 12 of 31 people in 6 generated rooms
(seeds 3001-3018, ``meta-planned``), within 1.0-2.25 m 10 of 31, against 16 of 31 with these rules: near the
seats people start among the furniture and each other's approaches.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import ndimage

from scenesit.errors import ScenesitError
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.planner import CostField

_RELAX = ((1.0, 1.0), (0.85, 0.7), (0.7, 0.55), (0.7, 0.373))
"""Scales of (``separation``, ``keep_off_seats``) tried in turn when a room is crowded: 0.7 x 0.9 m
still keeps two 0.25 m bodies apart, and the last keeps 0.56 m off the seat fronts (a generated room
with 6 seats had room for only 4 people 1.05 m off them)."""


@dataclass(frozen=True)
class SpawnParams:
    """Spawn settings (metres)."""

    separation: float = 0.9
    """Between two people's start points where the floor allows (``_RELAX``). 1.44 m seated as many in 20
    generated rooms (46 of 118 against 45) and fewer in the real room (scene0451_01, 3 people, seeds 0 and
    3-7: 4 of 18 against 7 of 18), its open floor small: the starts move further from the seats."""
    open_clearance: float = 0.8
    """Starts are drawn first where the floor has this much clearance (a person standing there leaves a
    walker room to pass with comfort): in 20 generated rooms 16 of 118 people fell while waiting for
    their turn or stopped, walked into by others squeezing past them."""
    keep_off_seats: float = 1.5
    """From every seat's front point: the rule-timed chain hands the walk over 0.7-0.9 m before that
    point, so a person spawned 0.86 m from it (0.8 m allowed) turned on the spot and sat 0.57 m from
    the seat of a real room (scene0451_01)."""


def main_region(space: FreeSpace) -> np.ndarray:
    """(nx, ny) bool: the largest 8-connected area of cells with ``spawn_radius`` of clearance (all
    False when there is none)."""
    ok = space.clearance >= space.params.spawn_radius
    labels, count = ndimage.label(ok, structure=np.ones((3, 3), dtype=bool))
    if count == 0:
        return ok
    sizes = np.bincount(labels.ravel())[1:]
    return labels == 1 + int(np.argmax(sizes))


def reachable(field: CostField | None, region: np.ndarray) -> bool:
    """Whether a seat's cost field reaches the main region (then every cell of it reaches the seat)."""
    return field is not None and bool(np.isfinite(field.cost[region]).any())


def spawn_points(space: FreeSpace, fields: Sequence[CostField | None], n: int, rng: np.random.Generator,
                 params: SpawnParams = SpawnParams(), *, fewer: bool = False) -> np.ndarray:
    """Draw n start points.

    Args:
        space: the grid.
        fields: the seats' cost fields (``seating.seat_fields``): starts keep off their goals.
        n: number of people.
        rng: the random generator (seeded by the caller).
        params: separation settings.
        fewer: when fewer than n fit, return as many as fit (at least one) instead of raising.

    Returns:
        (n, 2) float64 world xy, metres ((k < n, 2) with ``fewer``).

    Raises:
        ScenesitError: fewer than n such points fit in the room (without ``fewer``; with it: none fits).
    """
    goals = np.array([f.goal for f in fields if f is not None]).reshape(-1, 2)
    cells = np.argwhere(main_region(space))
    region = space.to_world(cells)
    order = rng.permutation(len(region))
    order = order[np.argsort(space.clearance[cells[order, 0], cells[order, 1]] < params.open_clearance, kind="stable")]
    most = np.zeros((0, 2))
    for apart, off in _RELAX:  # a crowded room: closer together, closer to the seats, never overlapping
        xy = region[order]
        if len(goals):
            xy = xy[np.min(np.linalg.norm(xy[:, None] - goals[None], axis=2), axis=1) >= off * params.keep_off_seats]
        kept = _greedy(xy, n, apart * params.separation)
        if len(kept) == n:
            return kept
        most = kept if len(kept) > len(most) else most
    if fewer and len(most):
        return most
    raise ScenesitError(f"room for {len(most)} people to stand apart on the free floor, not {n}: "
                        "ask for fewer with --humans")


def _greedy(xy: np.ndarray, n: int, separation: float) -> np.ndarray:
    """(k <= n, 2) the first points of ``xy``, in order, at least ``separation`` from those kept."""
    kept: list[np.ndarray] = []
    for p in xy:
        if all(np.linalg.norm(p - q) >= separation for q in kept):
            kept.append(p)
            if len(kept) == n:
                break
    return np.array(kept).reshape(-1, 2)
