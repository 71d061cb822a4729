"""Watertight, manifold solids from furniture meshes and from scanned object points.

Two ways in:

- ``repair_mesh``: a furniture mesh (procedural, user-supplied or reconstructed) with holes,
  loose or intersecting parts becomes one closed 2-manifold solid (the union of its parts).
  Parts that are closed already go straight to manifold3d; open ones are patched with
  pymeshlab (non-manifold edges, holes, orientation) first, and those that cannot be closed
  are replaced by their convex hull.
- ``mesh_from_points``: the points of one scanned, partial object become a solid of
  columns standing on the floor, each as high as the highest scan point in it, so a seat
  surface keeps its measured height (to the scan's noise), which the drop test and
  sitting depend on.
"""
from __future__ import annotations

import logging

import numpy as np
import trimesh

from scenesit.errors import InputError

_log = logging.getLogger(__name__)

_MIN_POINTS = 20
"""Fewer scan points than this cannot describe a solid."""
_LEVEL_SPAN = 0.015
"""Metres: column heights within this span snap to one level (scan noise is ~5 mm)."""
_OVERLAP = 1e-4
"""Metres by which neighbouring voxel boxes overlap, so that their union fuses them (exactly
touching boxes stay apart, and slivers much thinner than this upset CoACD)."""
MIN_MEASURED = 0.75
"""``mesh_from_points`` coarsens its cells until at least this share of the footprint's cells holds a point:
a real chair scanned as 547 points (ScanNet scene0451_01, instance 43) had points in 59 % of its 2 cm cells,
and the filled gaps made its seat a field of spikes on which the seat was found on the arm, 0.57 m high; at
3 cm (85 % measured) it is found at 0.39 m."""
_MAX_COARSENING = 4.0
"""The coarsest cell ``mesh_from_points`` grows to for a sparse object, in multiples of ``voxel``."""


def repair_mesh(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Make a mesh one watertight, consistently oriented 2-manifold solid.

    Args:
        mesh: any triangle mesh, world frame, metres; may have holes, duplicate or degenerate
            faces, flipped parts and intersecting components.

    Returns:
        A new watertight, manifold mesh (outward normals, positive volume), the union of the
        input's parts; same frame and units.

    Raises:
        InputError: the mesh is empty, not finite, or encloses no volume.
    """
    vertices = np.ascontiguousarray(np.asarray(mesh.vertices, dtype=np.float64))
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(vertices) == 0 or len(faces) == 0:
        raise InputError("cannot repair an empty mesh (no vertices or no faces)")
    if not np.all(np.isfinite(vertices)):
        raise InputError("cannot repair a mesh with NaN or infinite vertices")
    clean = trimesh.Trimesh(vertices, faces, process=True)  # merges duplicate vertices
    clean.update_faces(clean.nondegenerate_faces())
    clean.update_faces(clean.unique_faces())
    clean.remove_unreferenced_vertices()
    scale = float(clean.scale) if len(clean.faces) else 0.0
    if scale <= 0:
        raise InputError("cannot repair a mesh whose faces are all degenerate")
    solids = [s for part in clean.split(only_watertight=False) if (s := _part_solid(part, scale)) is not None]
    if not solids:
        raise InputError("the mesh encloses no volume: no part of it could be closed into a solid")
    return _union(solids)


def mesh_from_points(points: np.ndarray, *, voxel: float = 0.02, max_cells: int = 48,
                     min_measured: float = MIN_MEASURED) -> trimesh.Trimesh:
    """A watertight solid under the scan points of one (partial) object: a 2.5-D height field.

    A scan sees an object's tops and sides but rarely its underside, so the solid is built
    as columns standing on the floor: points are binned into square cells of edge
    ``voxel``; each cell's column rises from z = 0 to the highest point in it (so seat, arm
    and table tops keep their measured height, to the scan's noise);
    gaps of up to two cells between sparse points are closed, enclosed holes of the
    footprint filled, and a filled cell takes the median height of its measured neighbours.
    Heights then snap to levels (``_level_heights``), so a surface is one flat face.
    The columns, grown by a tenth of a millimetre so that neighbours overlap, are unioned
    with manifold3d. The space under seats and table tops is solid: what a person stands
    on, sits on or bumps into is kept, legroom under a table is not.

    Heights come from the points, not the grid, so large objects use coarser cells (fewer
    faces, much faster convex decomposition) without moving their seat surfaces: the cell
    grows to ``largest horizontal extent / max_cells`` where that is larger than ``voxel``, and a
    sparse object's grows until most of its footprint's cells hold a point (``min_measured``).

    Args:
        points: (n, 3) float, world frame, metres, Z up, floor at z = 0.
        voxel: smallest cell edge, metres.
        max_cells: most cells along the object's largest horizontal extent.
        min_measured: the share of the footprint's cells that must hold a point; the cell grows by 1.5x
            (up to ``_MAX_COARSENING`` times ``voxel``) until they do (0: never).

    Returns:
        Watertight, manifold mesh, world frame, metres; its bottom is the floor, z = 0.

    Raises:
        InputError: too few or non-finite points, or a non-positive voxel size.
    """
    points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    if not voxel > 0:
        raise InputError(f"`voxel` should be a positive size in metres: got {voxel!r}")
    if len(points) < _MIN_POINTS or not np.all(np.isfinite(points)):
        raise InputError(f"an object needs at least {_MIN_POINTS} finite points to be meshed: got {len(points)}")
    cell = max(voxel, float(np.max(np.ptp(points[:, :2], axis=0))) / max(1, max_cells))
    origin, top, footprint = _height_grid(points, cell)
    while np.isfinite(top).sum() < min_measured * footprint.sum() and cell < _MAX_COARSENING * voxel:
        cell *= 1.5   # a sparse object: coarser cells, each measured, instead of a spiky solid of filled gaps
        origin, top, footprint = _height_grid(points, cell)
    measured = np.isfinite(top)
    for i, j in np.argwhere(footprint & ~measured):  # median of the measured cells around it
        for r in (1, 2):  # a closed gap is at most 2 cells from a measured one
            window = top[max(0, i - r):i + r + 1, max(0, j - r):j + r + 1]
            if np.isfinite(window).any():
                top[i, j] = np.nanmedian(window)
                break
    top = np.where(footprint, _level_heights(top), np.nan)
    column = np.isfinite(top) & (top > 0.25 * cell)
    if not column.any():
        raise InputError("the object's points all lie on the floor: nothing stands there to collide with")
    return _union(_column_boxes(np.where(column, top, np.nan), origin, cell))


def _height_grid(points: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origin (2,) metres, top (a, b) highest point per cell or NaN, footprint (a, b) bool: the measured
    cells closed over gaps of up to two cells, holes filled) of ``points`` (n, 3) on square cells of edge
    ``cell``, two empty cells of margin on each side."""
    from scipy import ndimage

    origin = points[:, :2].min(axis=0) - 2 * cell
    idx = np.floor((points[:, :2] - origin) / cell).astype(np.int64)
    top = np.full(tuple(idx.max(axis=0) + 3), np.nan)
    np.fmax.at(top, (idx[:, 0], idx[:, 1]), points[:, 2])
    closed = ndimage.binary_closing(np.isfinite(top), structure=np.ones((3, 3), dtype=bool))
    return origin, top, ndimage.binary_fill_holes(closed)


def with_seat_blocks(solid: trimesh.Trimesh, seats: list, inset: float = 0.01) -> trimesh.Trimesh:
    """``solid`` united with a block under each seat's place: its footprint (``size`` across ``forward``,
    ``inset`` metres in from each edge) from the floor to ``inset`` under its height.

    A seat guessed from partial evidence (a chair tucked under a table, its seat seen as a strip behind the
    top: ``confidence`` low) has no scanned solid under its hidden part, and a person sitting there would
    sit on air (ScanNet scene0451_01's chairs 45 and 46 seated 2 and 6 % of 128 Easy trials as meshes
    made without it). A seat seen whole lies inside its solid already (``mesh_from_points`` fills under
    seats), so the union leaves it as it was.

    Args:
        solid: a watertight mesh, world frame, metres, floor at z = 0.
        seats: ``schema.Seat`` values on it (world frame).
        inset: metres.

    Returns:
        A watertight mesh (``solid`` itself when there are no seats).
    """
    import manifold3d as m3

    blocks = []
    for seat in seats:
        width, depth = (float(x) - 2 * inset for x in seat.size)
        height = float(seat.center[2]) - inset
        if min(width, depth, height) <= 0:
            continue
        box = m3.Manifold.cube([depth, width, height], center=True).translate([0.0, 0.0, height / 2])
        box = box.rotate([0.0, 0.0, float(np.degrees(np.arctan2(seat.forward[1], seat.forward[0])))])
        blocks.append(box.translate([float(seat.center[0]), float(seat.center[1]), 0.0]))
    base = _to_manifold(solid)
    if not blocks or base is None:
        return solid
    return _union([base, *blocks])


def _part_solid(part: trimesh.Trimesh, scale: float):
    """One connected part as a manifold3d solid, or None if it is a sliver with no volume."""
    if not part.is_watertight:
        part = _pymeshlab_close(part)
    if part.is_watertight:
        part.fix_normals()  # consistent, outward winding
        solid = _to_manifold(part)
        if solid is not None and solid.volume() > (1e-4 * scale) ** 3:
            return solid
    if part.area <= (1e-3 * scale) ** 2:
        return None
    # Still open (a surface patch, a shell pymeshlab could not close): its convex hull is
    # the closed solid that keeps its extent, which is what collision needs.
    _log.info("repair: replacing an open part of %d faces by its convex hull", len(part.faces))
    hull = part.convex_hull
    return _to_manifold(hull) if hull.volume > (1e-4 * scale) ** 3 else None


def _pymeshlab_close(part: trimesh.Trimesh) -> trimesh.Trimesh:
    """Patch an open part with pymeshlab: non-manifold edges and vertices, holes, orientation."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=part.vertices, face_matrix=part.faces))
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_remove_null_faces()
    ms.meshing_repair_non_manifold_edges()
    ms.meshing_repair_non_manifold_vertices()
    ms.meshing_close_holes(maxholesize=max(30, len(part.faces)), newfaceselected=False)
    ms.meshing_re_orient_faces_coherently()
    out = ms.current_mesh()
    return trimesh.Trimesh(out.vertex_matrix(), out.face_matrix(), process=True)


def _to_manifold(mesh: trimesh.Trimesh):
    """A manifold3d solid of a closed mesh, or None if manifold3d rejects it."""
    import manifold3d as m3

    data = m3.Mesh(vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
                   tri_verts=np.asarray(mesh.faces, dtype=np.uint32))
    solid = m3.Manifold(data)
    return solid if solid.status() == m3.Error.NoError and not solid.is_empty() else None


def _union(solids: list) -> trimesh.Trimesh:
    """The union of manifold3d solids as a trimesh (watertight by construction)."""
    import manifold3d as m3

    solid = solids[0] if len(solids) == 1 else m3.Manifold.batch_boolean(solids, m3.OpType.Add)
    # Collapse edges that move the surface by under 10 micrometres: merges the coplanar
    # triangles booleans leave behind (a column field drops to about a quarter of its faces).
    solid = solid.as_original().simplify(1e-5)
    out = solid.to_mesh()
    # No vertex merging: manifold3d keeps coincident vertices of parts that touch along an
    # edge apart, and merging them would make that edge non-manifold.
    mesh = trimesh.Trimesh(np.asarray(out.vert_properties[:, :3], dtype=np.float64),
                           np.asarray(out.tri_verts, dtype=np.int64), process=False)
    if not mesh.is_watertight or mesh.volume <= 0:
        raise InputError("mesh repair failed: the union of the object's parts is not a closed solid")
    return mesh


def _level_heights(top: np.ndarray) -> np.ndarray:
    """Snap column heights (metres, NaN: no column) to levels at most ``_LEVEL_SPAN`` wide.

    Heights are sorted and grouped greedily, each group no wider than ``_LEVEL_SPAN``;
    every height becomes its group's median. A flat surface's cells, spread by scan noise,
    then share one height and one face; a CoACD cut sees one plane, not a rough field.
    """
    flat = top.reshape(-1)
    valid = np.flatnonzero(np.isfinite(flat))
    order = valid[np.argsort(flat[valid])]
    values = flat[order]
    out = flat.copy()
    start = 0
    for k in range(1, len(values) + 1):
        if k == len(values) or values[k] - values[start] > _LEVEL_SPAN:
            out[order[start:k]] = np.median(values[start:k])
            start = k
    return out.reshape(top.shape)


def _column_boxes(top: np.ndarray, origin: np.ndarray, cell: float) -> list:
    """Manifold3d boxes from the floor to the cells' tops, neighbours of one height merged.

    Runs of equal height along j become one box, and equal runs in consecutive rows i merge
    into one rectangle: a flat seat is one box, not hundreds (the union is then fast).

    Args:
        top: (nx, ny) float, metres: each cell's top height, NaN where there is no column;
            cell (i, j) spans origin + [i, i+1] x [j, j+1] * cell.
        origin: (2,) float, world frame, metres: corner of cell (0, 0).
        cell: cell edge, metres.
    """
    import manifold3d as m3

    open_runs: dict[tuple[int, int, float], int] = {}  # (j0, j1, height) -> first row i
    rects = []  # (i0, i1, j0, j1, height), half-open index ranges
    for i in range(top.shape[0] + 1):
        row = top[i] if i < top.shape[0] else np.full(top.shape[1], np.nan)
        runs = set()
        j = 0
        while j < len(row):
            if not np.isfinite(row[j]):
                j += 1
                continue
            j1 = j + 1
            while j1 < len(row) and row[j1] == row[j]:
                j1 += 1
            runs.add((j, j1, float(row[j])))
            j = j1
        for run in list(open_runs):
            if run not in runs:
                rects.append((open_runs.pop(run), i, *run))
        for run in runs:
            open_runs.setdefault(run, i)
    boxes = []
    for i0, i1, j0, j1, height in rects:
        # Neighbouring boxes overlap by _OVERLAP: exactly touching faces would stay separate.
        box = m3.Manifold.cube([(i1 - i0) * cell + 2 * _OVERLAP, (j1 - j0) * cell + 2 * _OVERLAP, height])
        boxes.append(box.translate([origin[0] + i0 * cell - _OVERLAP, origin[1] + j0 * cell - _OVERLAP, 0.0]))
    return boxes
