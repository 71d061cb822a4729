"""Mesh a world-frame scan: screened Poisson or ball pivoting, then pymeshlab cleanup.

Poisson is made to survive real scans: the points are voxel-downsampled to a uniform
spacing first (the octree then adapts to the surface, not to where the scanner lingered),
the octree depth is bounded (memory grows ~4x per level), and the closed surface Poisson
returns is trimmed where the input gives no support: low-density vertices, vertices far
from every input point, and anything outside the points' bounding box.
"""
from __future__ import annotations

import contextlib
import logging
import os
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np

from scenesit.errors import InputError
from scenesit.reconstruct.types import RoomMesh, WorldScan

_log = logging.getLogger(__name__)

METHODS = ("poisson", "bpa")
"""Meshing methods ``mesh_scan`` knows."""


@dataclass(frozen=True)
class MeshParams:
    """Meshing and cleanup settings; lengths in metres."""

    voxel: float = 0.015  # metres: uniform spacing the points are downsampled to before meshing
    poisson_cell: float = 0.03  # metres: finest Poisson octree cell wanted (sets the depth)
    max_depth: int = 9  # Poisson octree depth bound (2^depth cells across the scene; memory ~4x per level)
    min_depth: int = 6
    density_quantile: float = 0.02  # Poisson: drop vertices below this density quantile
    max_gap: float = 0.04  # metres: drop Poisson vertices farther than this from any point
    bpa_radii: tuple[float, ...] = (1.5, 3.0, 6.0)  # ball pivoting radii, in mean point spacings
    min_component_frac: float = 0.002  # drop connected pieces smaller than this fraction of faces
    max_hole_edges: int = 60  # close holes bounded by at most this many edges
    target_faces: int = 200_000  # decimate to at most this many faces (0: never)


Progress = Callable[[str], None]
"""Called with the name of each step as it starts (for a progress display)."""


def mesh_scan(world: WorldScan, *, method: str = "poisson", params: MeshParams = MeshParams(),
              progress: Progress | None = None) -> RoomMesh:
    """Mesh a world-frame scan.

    A mesh input (``world.faces`` set) passes through (it is already in the world frame)
    to the cleanup. Otherwise the points need oriented normals (``clean_scan`` makes them).

    Args:
        world: world frame, metres.
        method: 'poisson' (screened Poisson, watertight where supported, then trimmed) or
            'bpa' (ball pivoting: only where points are, may leave holes).
        params: meshing settings.
        progress: optional step callback.

    Returns:
        The cleaned mesh, world frame, metres.

    Raises:
        InputError: unknown method, too few points, or meshing produced no faces.
    """
    step = progress or (lambda name: None)
    if method not in METHODS:
        raise InputError(f"--method should be one of {', '.join(METHODS)}: got {method!r}")
    if world.faces is not None and len(world.faces):
        vertices, faces, colors = world.points, world.faces, world.colors
    else:
        if len(world.points) < 100 or world.normals is None:
            raise InputError(f"{world.source}: {len(world.points)} points with"
                             f"{'' if world.normals is not None else 'out'} normals are too few to mesh")
        pcd = _point_cloud(world, params.voxel)
        step(f"meshing ({method}, {len(pcd.points)} points)")
        vertices, faces, colors = _poisson(pcd, params) if method == "poisson" else _ball_pivot(pcd, params)
    if len(faces) == 0:
        raise InputError(f"{world.source}: meshing produced no faces")
    step("cleaning the mesh")
    mesh = cleanup_mesh(vertices, faces, colors, params)
    mesh.input_to_world = world.input_to_world.copy()
    return mesh


def _point_cloud(world: WorldScan, voxel: float):
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(world.points))
    pcd.normals = o3d.utility.Vector3dVector(world.normals)
    if world.colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(world.colors)
    return pcd.voxel_down_sample(voxel) if voxel > 0 else pcd


@contextlib.contextmanager
def _c_stderr_silenced():
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _poisson(pcd, params: MeshParams):
    """Screened Poisson at a bounded depth, trimmed to where the points support it."""
    import open3d as o3d
    from scipy.spatial import cKDTree

    points = np.asarray(pcd.points)
    extent = float(np.ptp(points, axis=0).max())
    # finest cell ~2 point spacings: deeper costs ~4x time and memory per level, and on a
    # noisy scan adds noise rather than detail
    depth = int(np.clip(np.round(np.log2(extent * 1.1 / params.poisson_cell)), params.min_depth, params.max_depth))
    # PoissonRecon prints "[WARNING] ... Found bad data" for harmless octree nodes straight to the C
    # stderr, past Open3D's verbosity setting: silence that descriptor for the call.
    with _c_stderr_silenced():
        mesh, density = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=depth, n_threads=-1)
    vertices = np.asarray(mesh.vertices)
    density = np.asarray(density)
    gap = cKDTree(points).query(vertices, k=1, distance_upper_bound=params.max_gap)[0]
    lo, hi = points.min(axis=0) - params.voxel, points.max(axis=0) + params.voxel
    keep = ((density >= np.quantile(density, params.density_quantile)) & np.isfinite(gap)
            & (vertices >= lo).all(axis=1) & (vertices <= hi).all(axis=1))
    mesh.remove_vertices_by_mask(~keep)
    _log.info("poisson depth %d: kept %d of %d vertices", depth, int(keep.sum()), len(keep))
    colors = np.asarray(mesh.vertex_colors) if mesh.has_vertex_colors() else None
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles), colors


def _ball_pivot(pcd, params: MeshParams):
    """Ball pivoting with radii scaled to the mean nearest-neighbour spacing."""
    import open3d as o3d

    spacing = float(np.mean(pcd.compute_nearest_neighbor_distance()))
    radii = o3d.utility.DoubleVector([r * spacing for r in params.bpa_radii])
    mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(pcd, radii)
    colors = np.asarray(mesh.vertex_colors) if mesh.has_vertex_colors() else None
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles), colors


def cleanup_mesh(vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray | None,
                 params: MeshParams = MeshParams()) -> RoomMesh:
    """Remove small pieces, repair non-manifold edges/vertices, close small holes, decimate.

    Args:
        vertices: (v, 3) float64, world frame, metres.
        faces: (f, 3) int64.
        colors: (v, 3) float64 in [0, 1], or None.
        params: cleanup settings.

    Returns:
        The cleaned mesh.
    """
    import pymeshlab

    ms = pymeshlab.MeshSet()
    kwargs = {}
    if colors is not None:
        kwargs["v_color_matrix"] = np.column_stack([colors, np.ones(len(colors))])
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.asarray(vertices, np.float64),
                               face_matrix=np.asarray(faces, np.int32), **kwargs))
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_remove_duplicate_faces()
    ms.meshing_remove_null_faces()
    min_faces = max(10, int(params.min_component_frac * ms.current_mesh().face_number()))
    ms.meshing_remove_connected_component_by_face_number(mincomponentsize=min_faces)
    ms.meshing_repair_non_manifold_edges(method="Remove Faces")
    ms.meshing_repair_non_manifold_vertices()
    try:  # hole closing needs a manifold mesh; a failure here only leaves holes open
        ms.meshing_close_holes(maxholesize=params.max_hole_edges, selfintersection=False, newfaceselected=False)
    except pymeshlab.PyMeshLabException as exc:
        _log.info("hole closing skipped: %s", exc)
    if params.target_faces and ms.current_mesh().face_number() > params.target_faces:
        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=params.target_faces, preservenormal=True,
                                                    planarquadric=True, autoclean=True)
        ms.meshing_repair_non_manifold_edges(method="Remove Faces")
    ms.meshing_remove_unreferenced_vertices()
    m = ms.current_mesh()
    out_colors = None
    if colors is not None and m.has_vertex_color():
        out_colors = np.ascontiguousarray(m.vertex_color_matrix()[:, :3], dtype=np.float64)
    return RoomMesh(vertices=np.ascontiguousarray(m.vertex_matrix(), dtype=np.float64),
                    faces=np.ascontiguousarray(m.face_matrix(), dtype=np.int64), vertex_colors=out_colors)
