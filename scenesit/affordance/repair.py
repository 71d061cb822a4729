"""Watertight, manifold solids from furniture meshes and from scanned object points.

Two ways in:

- ``repair_mesh``: a furniture mesh (procedural, user-supplied or reconstructed) with holes,
  loose or intersecting parts becomes one closed 2-manifold solid (the union of its parts).
  Parts that are closed already go straight to manifold3d; open ones are patched with
  pymeshlab (non-manifold edges, holes, orientation) first, and those that cannot be closed
  are rebuilt from samples of their surface with ``mesh_from_points``.
- ``mesh_from_points``: the points of one scanned, partial object become a solid of voxel
  columns. Each occupied voxel grows sideways and one voxel *down* (never up), and the top
  of every column sits at the highest scan point near it, so a seat surface keeps its
  measured height (to the scan's noise), which the drop test and sitting depend on.
"""
from __future__ import annotations

import logging

import numpy as np
import trimesh

from scenesit.errors import InputError

_log = logging.getLogger(__name__)

_MIN_POINTS = 20
"""Fewer scan points than this cannot describe a solid."""
_OVERLAP = 1e-4
"""Metres by which neighbouring voxel boxes overlap, so that their union fuses them (exactly
touching boxes stay apart, and slivers much thinner than this upset CoACD)."""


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


def mesh_from_points(points: np.ndarray, *, voxel: float = 0.02) -> trimesh.Trimesh:
    """A watertight solid around the scan points of one (partial) object.

    Points are binned into voxels of edge ``voxel``, aligned so that voxel layers start at
    the floor (z = 0). A morphological closing fills gaps of up to two voxels, each voxel
    grows one voxel down (a single scanned surface becomes a slab), enclosed cavities are
    filled, and every vertical run of voxels becomes a box whose top is the highest point in
    (or beside) its top voxel rather than the voxel's upper face. The boxes, grown by a
    tenth of a millimetre so that neighbours overlap, are unioned with manifold3d.

    Args:
        points: (n, 3) float, world frame, metres, Z up, floor at z = 0.
        voxel: voxel edge, metres.

    Returns:
        Watertight, manifold mesh, world frame, metres; nothing below z = 0.

    Raises:
        InputError: too few or non-finite points, or a non-positive voxel size.
    """
    from scipy import ndimage

    points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    if not voxel > 0:
        raise InputError(f"`voxel` should be a positive size in metres: got {voxel!r}")
    if len(points) < _MIN_POINTS or not np.all(np.isfinite(points)):
        raise InputError(f"an object needs at least {_MIN_POINTS} finite points to be meshed: got {len(points)}")
    points = points.copy()
    points[:, 2] = np.maximum(points[:, 2], 0.0)
    origin = np.array([points[:, 0].min() - 2 * voxel, points[:, 1].min() - 2 * voxel, 0.0])
    idx = np.floor((points - origin) / voxel).astype(np.int64)
    shape = idx.max(axis=0) + 3  # room for the sideways growth and an empty layer above
    occupied = np.zeros(shape, dtype=bool)
    occupied[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    top = np.full(shape, -np.inf)
    np.maximum.at(top, (idx[:, 0], idx[:, 1], idx[:, 2]), points[:, 2])

    # Closing fills gaps of up to two voxels between sparse scan points without growing the
    # object outward (it never removes an occupied voxel, and never raises a flat top); one
    # voxel of downward growth then turns a surface seen only from above into a slab.
    closed = ndimage.binary_closing(occupied, structure=np.ones((3, 3, 3), dtype=bool))
    down = np.zeros((1, 1, 3), dtype=bool)
    down[0, 0, :2] = True  # this voxel and the one below it, never above
    solid = ndimage.binary_fill_holes(ndimage.binary_dilation(closed, structure=down))
    # A run's top voxel without points of its own was filled from point voxels of the same
    # layer at most two voxels away: its top is the highest of their points.
    top_near = ndimage.maximum_filter(top, size=(5, 5, 1), mode="constant", cval=-np.inf)
    top_near = np.where(np.isfinite(top), top, top_near)
    return _union(_column_boxes(solid, top_near, origin, voxel))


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
    _log.info("repair: rebuilding an open part of %d faces from surface samples", len(part.faces))
    voxel = max(0.005, 0.01 * scale)
    samples = part.sample(max(_MIN_POINTS, int(4 * part.area / voxel**2)), seed=0)
    try:
        return _to_manifold(mesh_from_points(samples, voxel=voxel))
    except InputError:
        return None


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
    out = solid.to_mesh()
    # No vertex merging: manifold3d keeps coincident vertices of parts that touch along an
    # edge apart, and merging them would make that edge non-manifold.
    mesh = trimesh.Trimesh(np.asarray(out.vert_properties[:, :3], dtype=np.float64),
                           np.asarray(out.tri_verts, dtype=np.int64), process=False)
    if not mesh.is_watertight or mesh.volume <= 0:
        raise InputError("mesh repair failed: the union of the object's parts is not a closed solid")
    return mesh


def _column_boxes(solid: np.ndarray, top: np.ndarray, origin: np.ndarray, voxel: float) -> list:
    """One manifold3d box per vertical run of ``solid`` voxels.

    Args:
        solid: (nx, ny, nz) bool occupancy, voxel (i, j, k) spans origin + [i, i+1] * voxel.
        top: (nx, ny, nz) float, metres: the height a run ending in that voxel should reach
            (-inf: the voxel's upper face).
        origin: (3,) float, world frame, metres: corner of voxel (0, 0, 0).
        voxel: voxel edge, metres.
    """
    import manifold3d as m3

    above = np.zeros_like(solid)
    above[:, :, :-1] = solid[:, :, 1:]
    below = np.zeros_like(solid)
    below[:, :, 1:] = solid[:, :, :-1]
    starts = np.argwhere(solid & ~below)
    ends = np.argwhere(solid & ~above)
    # Both lists are sorted by (i, j, k), and each column alternates start, end: pair them.
    boxes = []
    for (i, j, k0), (_, _, k1) in zip(starts, ends):
        z0 = origin[2] + k0 * voxel
        z_cap = origin[2] + (k1 + 1) * voxel
        z1 = float(np.clip(top[i, j, k1], z0 + 0.25 * voxel, z_cap)) if np.isfinite(top[i, j, k1]) else z_cap
        # Neighbouring boxes overlap by _OVERLAP: exactly touching faces would stay separate.
        box = m3.Manifold.cube([voxel + 2 * _OVERLAP, voxel + 2 * _OVERLAP, z1 - z0])
        boxes.append(box.translate([origin[0] + i * voxel - _OVERLAP, origin[1] + j * voxel - _OVERLAP,
                                    z0]))
    return boxes
