"""Free floor of a hard room on a grid: where a person can stand, and whether every seat is in reach.

Grid frame = world frame: cell (i, j) has its centre at ``origin + (i, j) * cell`` metres,
``origin`` half a cell inside the plan's bounding box. A cell is occupied where a piece of
furniture (not clutter) stands over its centre (rays cast down at it), and free when it lies
``radius`` metres from walls (``FloorPlan.free``) and from occupied cells.
"""
from __future__ import annotations

import numpy as np

from scenesit.schema import Seat
from scenesit.synth.furniture import FurniturePiece
from scenesit.synth.plans import FloorPlan


def walkable_grid(pieces: list[FurniturePiece], plan: FloorPlan, *, radius: float, cell: float,
                  cache: dict | None = None):
    """Free floor for a person of ``radius`` metres, on a ``cell``-metre grid.

    A cell is occupied where a piece (not clutter) stands over it (its exact xy projection,
    by rays cast down at the cell centre), and free when it is ``radius`` from walls and
    occupied cells.

    Args:
        pieces: furniture, world frame.
        plan: the floor plan.
        radius: metres.
        cell: metres.
        cache: optional dict kept between calls on the same plan and grid (``id(piece) -> (piece,
            occupied cells)``, and the walls' free cells per radius).

    Returns:
        free: (nx, ny) bool.
        origin: (2,) float64, metres: the centre of cell (0, 0).
    """
    from scipy import ndimage

    lo, hi = plan.bounds
    xs = np.arange(lo[0] + cell / 2, hi[0], cell)
    ys = np.arange(lo[1] + cell / 2, hi[1], cell)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    key = ("plan", float(radius), float(cell))  # the walls' part depends on the plan alone
    if cache is not None and key in cache:
        free = cache[key].copy()
    else:
        free = plan.free(np.column_stack([gx.ravel(), gy.ravel()]), radius).reshape(gx.shape)
        if cache is not None:
            cache[key] = free.copy()
    occupied = np.zeros(gx.shape, dtype=bool)
    for p in pieces:
        if p.kind == "other":
            continue
        hit = None if cache is None else cache.get(id(p))
        if hit is not None and hit[0] is p:  # the entry holds the piece: its id cannot be reused meanwhile
            cells = hit[1]
        else:
            cells = _projection_cells(p, lo, cell, gx.shape)
            if cache is not None:
                cache[id(p)] = (p, cells)
        occupied[cells[:, 0], cells[:, 1]] = True
    if occupied.any():
        free &= ndimage.distance_transform_edt(~occupied) * cell > radius
    return free, lo + cell / 2


def _projection_cells(piece: FurniturePiece, lo: np.ndarray, cell: float, shape) -> np.ndarray:
    """(k, 2) int grid indices of the cells whose centres lie under ``piece`` (rays cast down)."""
    import open3d as o3d

    plo, phi = piece.footprint
    i0, j0 = np.maximum(np.floor((plo - lo) / cell).astype(int), 0)
    i1, j1 = np.minimum(np.ceil((phi - lo) / cell).astype(int) + 1, shape)
    ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
    ij = np.column_stack([ii.ravel(), jj.ravel()])
    if len(ij) == 0:
        return ij
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(piece.mesh.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(piece.mesh.faces, np.uint32)))
    rays = np.zeros((len(ij), 6), np.float32)
    rays[:, :2] = lo + (ij + 0.5) * cell
    rays[:, 2], rays[:, 5] = piece.mesh.bounds[1, 2] + 1.0, -1.0
    hit = np.isfinite(scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy())
    return ij[hit]


def reachable(pieces: list[FurniturePiece], plan: FloorPlan, *, radius: float = 0.2, cell: float = 0.05,
              cache: dict | None = None) -> bool:
    """Whether the free floor (for a person of ``radius`` metres) is one region reaching into
    every room, and every seat has free floor beside it (``unreachable_seats``)."""
    free, origin = walkable_grid(pieces, plan, radius=radius, cell=cell, cache=cache)
    main = _main_region(free, cell)
    if main is None:
        return False
    xy = np.argwhere(main) * cell + origin
    if not all(np.any(r.contains(xy, cell)) for r in plan.rooms):
        return False
    return not _far_seats([s for p in pieces for s in p.seats], xy)


def unreachable_seats(pieces: list[FurniturePiece], plan: FloorPlan, *, radius: float = 0.2, cell: float = 0.05,
                      cache: dict | None = None) -> list[Seat]:
    """Seats with no cell of the largest free-floor region within 0.8 m (where a person stands to sit; 1 m
    for the corner place of a sectional, reached past the chaise)."""
    from scipy import ndimage

    free, origin = walkable_grid(pieces, plan, radius=radius, cell=cell, cache=cache)
    labels, n = ndimage.label(free)
    seats = [s for p in pieces for s in p.seats]
    if n == 0:
        return seats
    main = labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1
    return _far_seats(seats, np.argwhere(main) * cell + origin)


def _far_seats(seats: list[Seat], xy: np.ndarray, reach: float = 0.8) -> list[Seat]:
    """The seats with no point of ``xy`` (k, 2) within ``reach`` metres of their centre (1 m for a sectional's corner)."""
    if len(xy) == 0:
        return list(seats)
    far = []
    for s in seats:
        r = 1.0 if "sectional_corner" in s.tags else reach  # in the corner one steps past the chaise
        if np.min(np.sum((xy - s.center[:2]) ** 2, axis=1)) > r ** 2:
            far.append(s)
    return far


def _main_region(free: np.ndarray, cell: float) -> np.ndarray | None:
    """(nx, ny) bool of the largest free region, or None when there is none or a second one of 0.25 m^2 or more."""
    from scipy import ndimage

    labels, n = ndimage.label(free)
    if n == 0:
        return None
    sizes = np.bincount(labels.ravel())[1:] * cell ** 2
    if np.sort(sizes)[-2:-1].sum() >= 0.25:  # a second region of walkable floor: something is cut off
        return None
    return labels == np.argmax(sizes) + 1
