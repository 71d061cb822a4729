"""Where each seat is approached from, and who goes to which seat.

A seat's front point is where a person stops, turns and sits (``control.approach.front_point``: where
the sit clip starts for the seat's depth, plus 5 cm, along its forward direction), on the floor. A seat without a backrest (a stool, a backless bench) can be sat on
from any side: when its front has no free floor (a bar stool under a counter), ``approach_fields``
tries its left, right and back in turn, and the person sits facing that way (the seat is handed on
turned: ``forward`` rotated, ``size`` swapped for a quarter turn). Seats are assigned by path cost: one Dijkstra per seat over the
free-space grid gives every person's cost to it, and the Hungarian method
(``scipy.optimize.linear_sum_assignment``) picks the assignment of least total cost, so no two
people share a seat. People who cannot reach any seat left are refused, not guessed.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from scenesit.control import approach
from scenesit.errors import ScenesitError
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.planner import CostField, Disc, Route, cost_field, cost_from, route
from scenesit.schema import Seat

_UNREACHABLE = 1e6
"""Stand-in cost for an unreachable seat in the assignment (weighted metres)."""


def front_point(seat: Seat) -> np.ndarray:
    """(2,) float64 world xy, metres: where a person stops to turn and sit on ``seat``
    (``control.approach.front_point``: where the sit clip starts for its depth, plus a margin)."""
    return approach.front_point(seat.center, seat.forward, float(seat.size[1]))


def approach_route(space: FreeSpace, start_xy: np.ndarray, seat: Seat, *, field: CostField | None = None,
                   blocked: Sequence[Disc] = (), yaw: float | None = None) -> Route | None:
    """The path to ``seat``'s front point that ends across its front (``control.approach``).

    The last leg runs from a corner beside the front point to it, so the walk arrives sideways and a
    quarter turn faces the seat's forward direction. A corner is usable when the leg from it to the
    front point has the front point's clearance (at most ``goal_radius``) less one cell and crosses no
    keep-out disc (the legs of someone seated next to the seat); of the usable
    corners the one with the cheaper path wins (``control.approach.path_cost``: length plus the walk's
    right turns). With neither (a seat between others, a chair at a table), the plain path.

    Args:
        space: the grid.
        start_xy: (2,) world xy, metres.
        seat: the seat (as approached).
        field: the seat's cost field from its front point (reused for the plain path).
        blocked: keep-out discs (other people).
        yaw: the person's heading, radians (None: toward each path's first waypoint).

    Returns:
        The route (its last waypoint the front point), or None when the front point is not reachable.
    """
    front = front_point(seat)
    plain = route(space, start_xy, field=field) if field is not None else route(space, start_xy, front, blocked=blocked)
    if plain is None:
        return None
    # the leg runs along the seat's front as close as the front point itself: as much clearance, less a cell
    need = min(space.params.goal_radius, float(space.clearance_at(front)[0])) - space.cell
    found = []
    for side in (1.0, -1.0):
        corner = approach.corner_point(seat.center, seat.forward, float(seat.size[1]), side, float(seat.size[0]) / 2)
        cells = int(np.ceil(np.linalg.norm(front - corner) / space.cell)) + 1   # a sample per grid cell
        leg = corner + np.linspace(0.0, 1.0, cells)[:, None] * (front - corner)
        if np.min(space.clearance_at(leg)) < need or any(d.contains(leg).any() for d in blocked):
            continue
        to_corner = route(space, start_xy, corner, blocked=blocked)
        if to_corner is not None:
            found.append(Route(cells=to_corner.cells, waypoints=np.vstack([to_corner.waypoints, front]),
                               length=to_corner.length + float(np.linalg.norm(front - corner))))
    if not found:
        return plain
    start = np.asarray(start_xy, dtype=np.float64)[:2]
    return min(found, key=lambda r: approach.path_cost(start, yaw, list(r.waypoints)))


@dataclass(frozen=True, eq=False)
class Assignment:
    """Seats for people.

    Attributes:
        seat_of: (n_people,) int: index into the seats list of each person's seat.
        cost: (n_people,) float64: each person's path cost to it, weighted metres.
        costs: (n_people, n_seats) float64: every person's cost to every seat (inf: unreachable).
    """

    seat_of: np.ndarray
    cost: np.ndarray
    costs: np.ndarray


def approaches(seat: Seat) -> list[Seat]:
    """The ways to sit on ``seat``: itself, then (no backrest) turned left, right and around."""
    if seat.has_backrest:
        return [seat]
    out = [seat]
    for turn in (np.pi / 2, -np.pi / 2, np.pi):
        c, s = np.cos(turn), np.sin(turn)
        fwd = np.array([c * seat.forward[0] - s * seat.forward[1], s * seat.forward[0] + c * seat.forward[1], 0.0])
        size = seat.size[::-1].copy() if abs(turn) < np.pi - 1e-9 else seat.size.copy()
        out.append(replace(seat, forward=fwd, size=size))
    return out


def approach_fields(space: FreeSpace, seats: Sequence[Seat], region: np.ndarray,
                    ) -> tuple[list[CostField | None], list[Seat]]:
    """For each seat, the first of its ``approaches`` whose front point the open floor reaches.

    Args:
        space: the grid.
        seats: the seats.
        region: (nx, ny) bool, the open floor people start on (``spawn.main_region``).

    Returns:
        (one cost field per seat, None where no approach is reachable; the seat as approached,
        i.e. turned when its front was blocked).
    """
    fields, turned = [], []
    for seat in seats:
        best: tuple[CostField | None, Seat] = (None, seat)
        for way in approaches(seat):
            field = cost_field(space, front_point(way))
            if field is not None and np.isfinite(field.cost[region]).any():
                best = (field, way)
                break
        fields.append(best[0])
        turned.append(best[1])
    return fields, turned


def seat_fields(space: FreeSpace, seats: Sequence[Seat]) -> list[CostField | None]:
    """One cost field per seat, from its front point (None: no walkable floor in front of it)."""
    return [cost_field(space, front_point(seat)) for seat in seats]


def cost_matrix(space: FreeSpace, fields: Sequence[CostField | None], starts_xy: np.ndarray) -> np.ndarray:
    """(n_people, n_seats) float64 path costs, weighted metres, inf where unreachable.

    Args:
        space: the grid.
        fields: one cost field per seat (``seat_fields``).
        starts_xy: (n_people, 2) world xy, metres.
    """
    starts_xy = np.asarray(starts_xy, dtype=np.float64).reshape(-1, 2)
    out = np.full((len(starts_xy), len(fields)), np.inf)
    for s, field in enumerate(fields):
        if field is not None:
            out[:, s] = [cost_from(field, space, p) for p in starts_xy]
    return out


def assign(costs: np.ndarray) -> Assignment:
    """Least-total-cost assignment of people (rows) to seats (columns), at most one person a seat.

    Args:
        costs: (n_people, n_seats) float64, inf where a seat cannot be reached; n_people <= n_seats.

    Raises:
        ValueError: more people than seats.
        ScenesitError: some person can reach no seat that is left for them.
    """
    costs = np.asarray(costs, dtype=np.float64)
    n, m = costs.shape
    if n > m:
        raise ValueError(f"`costs` should have at most as many people as seats: got {n} people, {m} seats")
    finite = np.where(np.isfinite(costs), costs, _UNREACHABLE)
    rows, cols = linear_sum_assignment(finite)
    seat_of = np.empty(n, dtype=np.int64)
    seat_of[rows] = cols
    chosen = costs[np.arange(n), seat_of]
    stuck = np.flatnonzero(~np.isfinite(chosen))
    if stuck.size:
        raise ScenesitError(f"person {int(stuck[0])} can reach no free seat from where they stand "
                            f"({len(stuck)} of {n} people): the room's free floor is cut off")
    return Assignment(seat_of=seat_of, cost=chosen, costs=costs)
