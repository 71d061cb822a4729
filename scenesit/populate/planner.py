"""Shortest paths on the free-space grid, smoothed to waypoints.

A cell is walkable when a person squeezing through fits there (``GridParams.squeeze_radius``),
or, within ``approach_zone`` of the goal (a seat's front point, which lies close to its own seat),
when ``goal_radius`` fits. The graph joins each walkable cell to its 8 neighbours; an edge costs
its length times ``1 + 3 * max(0, comfort - clearance) / comfort``, and ``_SQUEEZE_COST`` times
more where ``body_radius`` does not fit (outside the approach zone), so paths keep off walls,
furniture and other people (keep-out discs count as obstacles for the clearance) where the room allows and squeeze through a 0.4-0.5 m gap only where nothing wider
leads. Dijkstra (``scipy.sparse.csgraph``) runs from the goal, so one
run gives every start's cost: seat assignment reads them, ``route`` follows one back.

Smoothing is string pulling: from each corner, the path goes straight to the farthest later
cell that a straight segment reaches without leaving walkable cells or coming closer to an obstacle
than the cells it replaces (up to ``comfort``, less a cell): pulled tight on the walkable cells
alone, the segments cut every corner to ``squeeze_radius`` (in 20 generated rooms cell paths 0.4-0.5 m
off the furniture became segments 0.13-0.23 m off it). Waypoints are those corners (the start left
out) and, last, the goal point itself.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from scenesit.populate.freespace import FreeSpace

_COMFORT_WEIGHT = 3.0
"""Edge cost factor at zero clearance (1 + this), falling to 1 at ``comfort``."""
_SQUEEZE_COST = 4.0
"""Cost factor of cells narrower than ``body_radius`` (away from the goal)."""
_SNAP = 0.35
"""A start or goal that is not walkable moves to the nearest walkable cell within this, metres."""
_NEIGHBOURS = ((0, 1), (1, 0), (1, 1), (1, -1))
"""Half of the 8-neighbourhood (the graph is undirected)."""


@dataclass(frozen=True)
class Disc:
    """A round keep-out area on the floor (another person): centre (2,) world xy, radius, metres."""

    center: tuple[float, float]
    radius: float

    def edge_distance(self, points_xy: np.ndarray) -> np.ndarray:
        """(...) metres from each of ``points_xy`` (..., 2) world xy to the disc's edge (negative inside)."""
        return np.linalg.norm(np.asarray(points_xy)[..., :2] - np.asarray(self.center), axis=-1) - self.radius

    def contains(self, points_xy: np.ndarray) -> np.ndarray:
        """(...) bool: which of ``points_xy`` (..., 2) world xy, metres, lie inside the disc."""
        return self.edge_distance(points_xy) <= 0.0


@dataclass(frozen=True, eq=False)
class CostField:
    """Dijkstra from one goal over the walkable cells.

    Attributes:
        goal: (2,) float64 world xy, metres: the goal point.
        goal_cell: (2,) int: its (snapped) cell.
        walkable: (nx, ny) bool.
        cost: (nx, ny) float64: path cost from each cell to the goal, metres weighted
            (inf where unreachable).
        predecessor: (nx * ny,) int: next flat cell index towards the goal (-9999 at the goal and
            where unreachable).
        clearance: (nx, ny) float64, metres: to the nearest obstacle or keep-out disc (``clearance_past``).
    """

    goal: np.ndarray
    goal_cell: np.ndarray
    walkable: np.ndarray
    cost: np.ndarray
    predecessor: np.ndarray
    clearance: np.ndarray


@dataclass(frozen=True, eq=False)
class Route:
    """A planned path.

    Attributes:
        cells: (m, 2) int grid cells from the start to the goal.
        waypoints: (k, 2) float64 world xy, metres: smoothed corners after the start, the goal last.
        length: metres along start -> waypoints.
    """

    cells: np.ndarray
    waypoints: np.ndarray
    length: float


def walkable(space: FreeSpace, goal_xy: np.ndarray | None = None, blocked: Sequence[Disc] = ()) -> np.ndarray:
    """(nx, ny) bool cells a person may walk through towards ``goal_xy`` (world xy, metres), avoiding ``blocked``."""
    p = space.params
    ok = space.clearance >= min(p.squeeze_radius, p.body_radius)
    centres = _centres(space) if goal_xy is not None or blocked else None
    if goal_xy is not None:
        near = np.linalg.norm(centres - np.asarray(goal_xy, dtype=np.float64)[:2], axis=-1) <= p.approach_zone
        ok |= near & (space.clearance >= p.goal_radius)
    for disc in blocked:
        ok &= ~disc.contains(centres)
    return ok


def clearance_past(space: FreeSpace, blocked: Sequence[Disc] = ()) -> np.ndarray:
    """(nx, ny) float64 metres from each cell centre to the nearest obstacle or keep-out disc's edge (0 inside one)."""
    clear = space.clearance
    if blocked:
        centres = _centres(space)
        for disc in blocked:
            clear = np.minimum(clear, np.maximum(disc.edge_distance(centres), 0.0))
    return clear


def _centres(space: FreeSpace) -> np.ndarray:
    """(nx, ny, 2) float64 world xy of every cell centre, metres."""
    nx, ny = space.shape
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return space.origin + np.stack([ii, jj], axis=-1) * space.cell


def cost_field(space: FreeSpace, goal_xy: np.ndarray, blocked: Sequence[Disc] = ()) -> CostField | None:
    """Costs from every cell to a goal (world xy, metres); None when no walkable cell is near the goal.

    Keep-out discs (other people) are obstacles for the comfort cost too: a path keeps ``comfort`` off
    a person where the room allows, as off furniture."""
    goal_xy = np.asarray(goal_xy, dtype=np.float64).reshape(2)
    ok = walkable(space, goal_xy, blocked)
    goal_cell = _snap(space, ok, goal_xy)
    if goal_cell is None:
        return None
    near = walkable(space, goal_xy) & ~walkable(space)  # the approach zone's extra cells
    clear = clearance_past(space, blocked)
    graph = _graph(space, ok, clear, tight=(space.clearance < space.params.body_radius) & ~near)
    ny = space.shape[1]
    cost, pred = dijkstra(graph, directed=False, indices=int(goal_cell[0] * ny + goal_cell[1]),
                          return_predecessors=True)
    return CostField(goal=goal_xy, goal_cell=goal_cell, walkable=ok, cost=cost.reshape(space.shape),
                     predecessor=pred, clearance=clear)


def cost_from(field: CostField, space: FreeSpace, start_xy: np.ndarray) -> float:
    """Path cost (weighted metres) from a start (world xy) to the field's goal; inf if unreachable."""
    cell = _snap(space, field.walkable, np.asarray(start_xy, dtype=np.float64).reshape(2))
    return float("inf") if cell is None else float(field.cost[cell[0], cell[1]])


def route(space: FreeSpace, start_xy: np.ndarray, goal_xy: np.ndarray | None = None, *,
          field: CostField | None = None, blocked: Sequence[Disc] = ()) -> Route | None:
    """The smoothed shortest path from a start to a goal (world xy, metres).

    Args:
        space: the free-space grid.
        start_xy: (2,) world xy, metres.
        goal_xy: (2,) world xy, metres (or give ``field``).
        field: a cost field already run to the goal (reused by seat assignment).
        blocked: keep-out discs (other people), when no ``field`` is given.

    Returns:
        The route, or None when the goal cannot be reached.
    """
    if field is None:
        field = cost_field(space, goal_xy, blocked)
        if field is None:
            return None
    start_xy = np.asarray(start_xy, dtype=np.float64).reshape(2)
    start = _snap(space, field.walkable, start_xy)
    if start is None or not np.isfinite(field.cost[start[0], start[1]]):
        return None
    ny = space.shape[1]
    flat, cells = int(start[0] * ny + start[1]), []
    goal_flat = int(field.goal_cell[0] * ny + field.goal_cell[1])
    while flat >= 0:
        cells.append((flat // ny, flat % ny))
        if flat == goal_flat:
            break
        flat = int(field.predecessor[flat])
    cells = np.array(cells, dtype=np.int64)
    corners = _string_pull(space, field, cells)
    points = space.to_world(corners)
    points[0], points[-1] = start_xy, field.goal
    waypoints = points[1:] if len(points) > 1 else points
    length = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    return Route(cells=cells, waypoints=waypoints, length=length)


def _snap(space: FreeSpace, ok: np.ndarray, xy: np.ndarray) -> np.ndarray | None:
    """(2,) int cell of ``xy``, or the nearest ``ok`` cell within ``_SNAP`` metres, or None."""
    cell = space.to_cell(xy)[0]
    if ok[cell[0], cell[1]]:
        return cell
    r = int(np.ceil(_SNAP / space.cell))
    lo, hi = np.maximum(cell - r, 0), np.minimum(cell + r, np.array(space.shape) - 1)
    window = ok[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1]
    if not window.any():
        return None
    cand = np.argwhere(window) + lo
    dist = np.linalg.norm(space.to_world(cand) - xy, axis=1)
    best = int(np.argmin(dist))
    return cand[best] if dist[best] <= _SNAP else None


def _graph(space: FreeSpace, ok: np.ndarray, clearance: np.ndarray, tight: np.ndarray):
    """Sparse (nx * ny) square matrix of the walkable cells' 8-neighbour edges, weighted by ``clearance``
    ((nx, ny) metres; ``tight``: (nx, ny) bool cells that cost ``_SQUEEZE_COST`` times more)."""
    nx, ny = space.shape
    comfort = max(space.params.comfort, 1e-6)
    penalty = 1.0 + _COMFORT_WEIGHT * np.clip((comfort - clearance) / comfort, 0.0, 1.0)
    penalty = np.where(tight, penalty * _SQUEEZE_COST, penalty)
    rows, cols, weights = [], [], []
    index = np.arange(nx * ny).reshape(nx, ny)
    for di, dj in _NEIGHBOURS:
        a = (slice(0, nx - di), slice(max(0, -dj), ny - max(0, dj)))
        b = (slice(di, nx), slice(max(0, dj), ny - max(0, -dj)))
        both = ok[a] & ok[b]
        step = space.cell * np.hypot(di, dj)
        rows.append(index[a][both])
        cols.append(index[b][both])
        weights.append(step * 0.5 * (penalty[a][both] + penalty[b][both]))
    return coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(nx * ny, nx * ny)).tocsr()


def _visible(ok: np.ndarray, clearance: np.ndarray, a: np.ndarray, b: np.ndarray, floor: float) -> bool:
    """Whether the straight segment between cells a and b stays on ``ok`` cells of ``clearance`` at least ``floor``."""
    n = int(np.ceil(np.abs(b - a).max() * 3)) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = np.rint(a + t * (b - a)).astype(np.int64)
    return bool(ok[pts[:, 0], pts[:, 1]].all() and clearance[pts[:, 0], pts[:, 1]].min() >= floor)


def _string_pull(space: FreeSpace, field: CostField, cells: np.ndarray) -> np.ndarray:
    """(k, 2) int corners of a cell path: the first cell, the turns that line of sight over ``field``'s
    walkable cells needs (keeping the path's clearance, up to ``comfort``), the last."""
    if len(cells) <= 2:
        return cells
    ok, clear = field.walkable, field.clearance
    kept = np.minimum(clear[cells[:, 0], cells[:, 1]], space.params.comfort)
    corners, anchor, k = [cells[0]], 0, 1
    while k < len(cells):
        if not _visible(ok, clear, cells[anchor], cells[k], float(kept[anchor:k + 1].min()) - space.cell):
            anchor = k - 1
            corners.append(cells[anchor])
        k += 1
    corners.append(cells[-1])
    return np.array(corners)
