"""A free-space grid of the floor, from a compiled scene: where a standing person fits.

Every colliding geom of the scene except the floor plane (walls, furniture hulls, dynamic
furniture at its rest pose) that reaches between ``step_height`` and ``max_height`` above
the floor is projected onto the floor (its 2-D convex hull) and rasterised into a grid of
``cell``-metre cells. ``clearance`` is then each cell centre's distance to the nearest
occupied cell, in metres: a person of radius r fits where ``clearance >= r``.

Grid layout: ``occupied[i, j]`` is the cell whose centre is ``origin + (i, j) * cell`` (i along
world x, j along world y). Without walls the grid reaches ``open_margin`` past the furniture
and its border counts as occupied, so nothing leaves it.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from scenesit.errors import InputError


@dataclass(frozen=True)
class GridParams:
    """Free-space grid settings (metres)."""

    cell: float = 0.05  # grid cell edge
    body_radius: float = 0.25  # half width of a walking person (shoulders, swinging arms)
    squeeze_radius: float = 0.2  # narrower passages (down to 0.4 m) are walked only when no wider one leads there
    spawn_radius: float = 0.35  # clearance around a spawn point
    goal_radius: float = 0.08  # clearance enough for the last steps to a seat's front
    approach_zone: float = 0.6  # around a seat's front point, paths need only ``goal_radius``
    comfort: float = 0.5  # paths keep this far from obstacles where the room allows
    step_height: float = 0.05  # obstacles lower than this are stepped over
    max_height: float = 1.9  # obstacles whose lowest point is higher than this are walked under
    open_margin: float = 2.0  # without walls: free floor this far past the furniture


@dataclass(frozen=True, eq=False)
class FreeSpace:
    """The floor as a grid.

    Attributes:
        origin: (2,) float64, world frame xy, metres: centre of cell (0, 0).
        cell: cell edge, metres.
        occupied: (nx, ny) bool: the cell centre lies under an obstacle.
        clearance: (nx, ny) float64, metres: distance from the cell centre to the nearest
            obstacle (0 in occupied cells).
        walled: the scene has walls (else the grid border stands in for them).
        params: the settings it was built with.
    """

    origin: np.ndarray
    cell: float
    occupied: np.ndarray
    clearance: np.ndarray
    walled: bool
    params: GridParams

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny) cells."""
        return self.occupied.shape

    def to_cell(self, xy_world: np.ndarray) -> np.ndarray:
        """(n, 2) int cell indices of (n, 2) world xy (metres), clipped into the grid."""
        xy_world = np.asarray(xy_world, dtype=np.float64).reshape(-1, 2)
        ij = np.rint((xy_world - self.origin) / self.cell).astype(np.int64)
        return np.clip(ij, 0, np.array(self.shape) - 1)

    def to_world(self, ij: np.ndarray) -> np.ndarray:
        """(n, 2) float64 world xy (metres) of the centres of (n, 2) cells."""
        return self.origin + np.asarray(ij, dtype=np.float64).reshape(-1, 2) * self.cell

    def clearance_at(self, xy_world: np.ndarray) -> np.ndarray:
        """(n,) float64 clearance, metres, at (n, 2) world xy (nearest cell)."""
        ij = self.to_cell(xy_world)
        return self.clearance[ij[:, 0], ij[:, 1]]

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo (2,), hi (2,)) world xy, metres: the grid's outer bounds."""
        half = self.cell / 2
        return self.origin - half, self.origin + (np.array(self.shape) - 1) * self.cell + half


def obstacle_polygons(model: mujoco.MjModel, params: GridParams = GridParams(), *,
                      skip_geoms: np.ndarray | None = None) -> list[np.ndarray]:
    """Floor footprints of the scene's obstacles.

    Args:
        model: the compiled scene (humanoids, if any, are skipped by ``skip_geoms``).
        params: heights that count.
        skip_geoms: (k,) int geom ids to leave out.

    Returns:
        One (m, 2) float64 convex polygon per obstacle geom, world xy, metres, counter-clockwise.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    skip = set() if skip_geoms is None else set(np.asarray(skip_geoms).tolist())
    polygons = []
    for g in range(model.ngeom):
        if g in skip or (model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0):
            continue
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        verts = _geom_vertices(model, data, g)
        if verts[:, 2].max() < params.step_height or verts[:, 2].min() > params.max_height:
            continue
        hull = _hull_2d(verts[:, :2])
        if hull is not None:
            polygons.append(hull)
    return polygons


def free_space(model: mujoco.MjModel, params: GridParams = GridParams(), *,
               skip_geoms: np.ndarray | None = None) -> FreeSpace:
    """Build the free-space grid of a compiled scene.

    Args:
        model: the scene (walls named ``wall_<k>``; see ``scenesit.sim.scene``).
        params: grid settings.
        skip_geoms: (k,) int geom ids that are not obstacles (e.g. humanoids already in the model).

    Raises:
        InputError: the scene has neither walls nor furniture to bound a grid, or the grid
            would be implausibly large (over 40 m a side).
    """
    polygons = obstacle_polygons(model, params, skip_geoms=skip_geoms)
    names = [model.geom(g).name for g in range(model.ngeom)]
    walled = any(n.startswith("wall_") for n in names)
    if not polygons:
        raise InputError("the scene has no walls and no furniture: nothing bounds its free floor")
    pts = np.vstack(polygons)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = params.cell if walled else params.open_margin
    lo, hi = lo - margin, hi + margin
    if np.any(hi - lo > 40.0):
        raise InputError(f"the scene's floor spans {hi - lo} m: over 40 m a side, not a room")
    shape = tuple(int(v) for v in np.ceil((hi - lo) / params.cell).astype(int) + 1)
    occupied = np.zeros(shape, dtype=bool)
    for poly in polygons:
        _rasterise(occupied, poly, lo, params.cell)
    if not walled:
        occupied[[0, -1], :] = True
        occupied[:, [0, -1]] = True
    # Distance to the nearest occupied cell centre, less half a cell: to the obstacle's edge.
    clearance = np.maximum(ndimage.distance_transform_edt(~occupied) * params.cell - params.cell / 2, 0.0)
    clearance[occupied] = 0.0
    return FreeSpace(origin=lo, cell=params.cell, occupied=occupied, clearance=clearance, walled=walled,
                     params=params)


def _geom_vertices(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> np.ndarray:
    """(k, 3) float64 world points bounding geom ``g`` (mesh vertices, box corners, else its bounding box)."""
    rot, pos = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
    gtype = model.geom_type[g]
    if gtype == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        local = model.mesh_vert[start:start + count].astype(np.float64)
    else:
        size = model.geom_size[g]
        if gtype == mujoco.mjtGeom.mjGEOM_BOX:
            half = size
        elif gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            half = np.full(3, size[0])
        elif gtype in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            half = np.array([size[0], size[0], size[1] + (size[0] if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE else 0)])
        else:  # ellipsoid and anything else: its bounding sphere
            half = np.full(3, model.geom_rbound[g])
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    return local @ rot.T + pos


def _hull_2d(points: np.ndarray) -> np.ndarray | None:
    """(m, 2) counter-clockwise convex hull of 2-D points; a thin sliver becomes a small box."""
    try:
        hull = ConvexHull(points)
        return points[hull.vertices]
    except (QhullError, ValueError):
        lo, hi = points.min(axis=0) - 0.005, points.max(axis=0) + 0.005
        return np.array([lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]])


def _rasterise(grid: np.ndarray, polygon: np.ndarray, lo: np.ndarray, cell: float) -> None:
    """Mark the cells whose centres lie inside a convex counter-clockwise polygon (in place)."""
    i0, j0 = np.maximum(np.floor((polygon.min(axis=0) - lo) / cell).astype(int), 0)
    i1, j1 = np.minimum(np.ceil((polygon.max(axis=0) - lo) / cell).astype(int), np.array(grid.shape) - 1)
    if i1 < i0 or j1 < j0:
        return
    ii, jj = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1), indexing="ij")
    centres = lo + np.stack([ii, jj], axis=-1) * cell
    inside = np.ones(ii.shape, dtype=bool)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        edge = b - a
        inside &= edge[0] * (centres[..., 1] - a[1]) - edge[1] * (centres[..., 0] - a[0]) >= -1e-9
    grid[i0:i1 + 1, j0:j1 + 1] |= inside
    # Obstacles thinner than a cell (a chair leg) cover no cell centre: mark their corners' cells.
    corners = np.clip(np.rint((polygon - lo) / cell).astype(int), 0, np.array(grid.shape) - 1)
    grid[corners[:, 0], corners[:, 1]] = True
