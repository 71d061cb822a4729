"""Triangle meshes of a MuJoCo model's geoms, in each geom's own frame.

Primitive geoms (plane, sphere, capsule, ellipsoid, cylinder, box) are tessellated from
``model.geom_size``; mesh geoms come from ``model.mesh_vert`` / ``mesh_face``, or, when the
mesh asset's file carries vertex colours (PLY, or OBJ with ``v x y z r g b``), from that
file mapped into MuJoCo's mesh frame (MuJoCo recentres meshes: v_mesh = R^T (s * v_file - p)
with ``mesh_pos`` p, ``mesh_quat`` R, ``mesh_scale`` s). Very big coloured meshes are
decimated on load, since the renderer may run on a CPU (llvmpipe).
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

_LOG = logging.getLogger(__name__)

GRID = 1.0
"""Vertex ``kind`` of floor (plane) surfaces: the shader draws grid lines on them."""
PLAIN = 0.0
"""Vertex ``kind`` of every other surface."""


@dataclass(frozen=True)
class TessellationParams:
    """How finely to tessellate primitives and how big a coloured mesh may stay."""

    slices: int = 16  # segments around the axis of round geoms
    stacks: int = 8  # segments along a half circle
    infinite_plane: float = 30.0  # metres: half size used for a plane of size 0 (infinite)
    max_mesh_faces: int = 30_000  # coloured meshes with more faces are decimated to this (CPU GL: a
    # room looks the same at 30k faces as at 60k and renders a third faster on llvmpipe)


@dataclass
class TriMesh:
    """An indexed triangle mesh.

    Attributes:
        positions: (n, 3) float32, metres, in the frame the mesh is given in.
        normals: (n, 3) float32, unit, same frame.
        colors: (n, 3) float32, linear RGB in [0, 1].
        faces: (m, 3) uint32, counter-clockwise seen from outside.
        kind: (n,) float32, ``GRID`` or ``PLAIN`` per vertex.
    """

    positions: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    faces: np.ndarray
    kind: np.ndarray

    @classmethod
    def build(cls, positions, normals, faces, color, kind: float = PLAIN) -> "TriMesh":
        """A mesh with one colour ((3,) or per vertex (n, 3)) and one kind for every vertex."""
        positions = np.asarray(positions, np.float32).reshape(-1, 3)
        colors = np.broadcast_to(np.asarray(color, np.float32)[..., :3], positions.shape)
        return cls(positions, np.asarray(normals, np.float32).reshape(-1, 3),
                   np.ascontiguousarray(colors, np.float32), np.asarray(faces, np.uint32).reshape(-1, 3),
                   np.full(len(positions), kind, np.float32))

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> "TriMesh":
        """This mesh under the rigid map p -> rotation @ p + translation ((3, 3), (3,))."""
        rotation = np.asarray(rotation, np.float32)
        return TriMesh(self.positions @ rotation.T + np.asarray(translation, np.float32),
                       self.normals @ rotation.T, self.colors, self.faces, self.kind)


def concatenate(meshes: list[TriMesh]) -> TriMesh:
    """One mesh holding all of ``meshes`` (faces re-indexed)."""
    if not meshes:
        return TriMesh.build(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), (0, 0, 0))
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes[:-1]])
    return TriMesh(np.concatenate([m.positions for m in meshes]), np.concatenate([m.normals for m in meshes]),
                   np.concatenate([m.colors for m in meshes]),
                   np.concatenate([m.faces + np.uint32(o) for m, o in zip(meshes, offsets)]),
                   np.concatenate([m.kind for m in meshes]))


# --- primitives, in the geom frame (MuJoCo's conventions: axis of round geoms is +Z) -------


def _lathe(profile: np.ndarray, slices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Revolve a profile about +Z.

    Args:
        profile: (k, 4) rows (radius, z, normal_r, normal_z), from top to bottom.
        slices: segments around the axis.

    Returns:
        positions (k*(slices+1), 3), normals (same), faces (2*(k-1)*slices, 3).
    """
    phi = np.linspace(0.0, 2 * np.pi, slices + 1)
    c, s = np.cos(phi)[None, :], np.sin(phi)[None, :]
    r, z, nr, nz = (profile[:, i:i + 1] for i in range(4))
    pos = np.stack([r * c, r * s, np.broadcast_to(z, (len(profile), slices + 1))], -1).reshape(-1, 3)
    nrm = np.stack([nr * c, nr * s, np.broadcast_to(nz, (len(profile), slices + 1))], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(profile) - 1), np.arange(slices), indexing="ij")
    a = (i * (slices + 1) + j).reshape(-1)
    b, cc, d = a + slices + 1, a + 1, a + slices + 2
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, cc], 1)])
    return pos, nrm, faces


def _arc(radius: float, z0: float, theta0: float, theta1: float, n: int) -> np.ndarray:
    """Profile rows of a circular arc (angle from +Z, radians) centred on the axis at z0."""
    t = np.linspace(theta0, theta1, n + 1)
    return np.stack([radius * np.sin(t), z0 + radius * np.cos(t), np.sin(t), np.cos(t)], 1)


def sphere(radius: float, p: TessellationParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, normals, faces of a sphere of ``radius`` metres at the origin."""
    return _lathe(_arc(radius, 0.0, 0.0, np.pi, p.stacks), p.slices)


def capsule(radius: float, half_length: float, p: TessellationParams):
    """A capsule along Z: a cylinder of ``half_length`` metres each side plus two hemispheres."""
    top = _arc(radius, half_length, 0.0, np.pi / 2, p.stacks // 2)
    bottom = _arc(radius, -half_length, np.pi / 2, np.pi, p.stacks // 2)
    return _lathe(np.concatenate([top, bottom]), p.slices)


def cylinder(radius: float, half_length: float, p: TessellationParams):
    """A closed cylinder along Z (flat caps get their own vertices for sharp edges)."""
    h = half_length
    profile = np.array([[0, h, 0, 1], [radius, h, 0, 1], [radius, h, 1, 0], [radius, -h, 1, 0],
                        [radius, -h, 0, -1], [0, -h, 0, -1]], np.float64)
    return _lathe(profile, p.slices)


def box(half_sizes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box with the given (3,) half sizes in metres, flat shaded (24 vertices)."""
    hs = np.asarray(half_sizes, np.float64)
    positions, normals, faces = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.zeros(3), np.zeros(3)
            u[(axis + 1) % 3], v[(axis + 2) % 3] = 1.0, 1.0
            if sign < 0:
                u, v = v, u  # keep counter-clockwise winding seen from outside
            corners = [n + a * u + b * v for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            base = len(positions)
            positions += [c * hs for c in corners]
            normals += [n] * 4
            faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(positions), np.array(normals), np.array(faces)


def plane(half_x: float, half_y: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A quad in the geom's XY plane facing +Z."""
    pos = np.array([[-half_x, -half_y, 0], [half_x, -half_y, 0], [half_x, half_y, 0], [-half_x, half_y, 0]])
    return pos, np.tile([0.0, 0.0, 1.0], (4, 1)), np.array([[0, 1, 2], [0, 2, 3]])


def flat_shaded(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unshare vertices so each triangle gets its own face normal (sharp hull edges)."""
    tri = np.asarray(vertices, np.float64)[np.asarray(faces)]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    return tri.reshape(-1, 3), np.repeat(normal, 3, axis=0), np.arange(3 * len(faces)).reshape(-1, 3)


def geom_color(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """(4,) float32 RGBA of a geom: its rgba, or its material's when rgba is MuJoCo's default."""
    rgba = np.array(model.geom_rgba[geom_id], np.float32)
    mat = int(model.geom_matid[geom_id])
    if mat >= 0 and np.allclose(rgba, (0.5, 0.5, 0.5, 1.0)):
        rgba = np.array(model.mat_rgba[mat], np.float32)
    return rgba


def geom_mesh(model: mujoco.MjModel, geom_id: int, mesh_files: dict[int, Path],
              params: TessellationParams = TessellationParams()) -> TriMesh | None:
    """The triangles of one geom in its own frame, or None for types not drawn (hfield, sdf).

    Args:
        model: the compiled model.
        geom_id: index into the model's geoms.
        mesh_files: mesh id -> source file (see ``mesh_files``), to read vertex colours from.
        params: tessellation settings.
    """
    gtype = int(model.geom_type[geom_id])
    size = model.geom_size[geom_id]
    color = geom_color(model, geom_id)
    kind = PLAIN
    G = mujoco.mjtGeom
    if gtype == G.mjGEOM_PLANE:
        hx = size[0] if size[0] > 0 else params.infinite_plane
        hy = size[1] if size[1] > 0 else params.infinite_plane
        pos, nrm, faces = plane(hx, hy)
        kind = GRID
    elif gtype == G.mjGEOM_SPHERE:
        pos, nrm, faces = sphere(size[0], params)
    elif gtype == G.mjGEOM_ELLIPSOID:
        pos, nrm, faces = sphere(1.0, params)
        pos, nrm = pos * size, nrm / np.maximum(size, 1e-9)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    elif gtype == G.mjGEOM_CAPSULE:
        pos, nrm, faces = capsule(size[0], size[1], params)
    elif gtype == G.mjGEOM_CYLINDER:
        pos, nrm, faces = cylinder(size[0], size[1], params)
    elif gtype == G.mjGEOM_BOX:
        pos, nrm, faces = box(size)
    elif gtype == G.mjGEOM_MESH:
        mesh_id = int(model.geom_dataid[geom_id])
        colored = _colored_mesh(model, mesh_id, mesh_files.get(mesh_id), params.max_mesh_faces)
        if colored is not None:
            return colored
        adr, num = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
        fadr, fnum = model.mesh_faceadr[mesh_id], model.mesh_facenum[mesh_id]
        pos, nrm, faces = flat_shaded(model.mesh_vert[adr:adr + num], model.mesh_face[fadr:fadr + fnum])
    else:
        _LOG.warning("geom %d has type %s, which the renderer does not draw", geom_id, G(gtype).name)
        return None
    return TriMesh.build(pos, nrm, faces, color, kind)


def mesh_files(model_path: str | os.PathLike) -> dict[int, Path]:
    """Mesh id -> absolute source file of each file-based mesh asset of an MJCF file.

    Paths resolve as MuJoCo does: against ``compiler meshdir`` (itself relative to the XML's
    folder) unless absolute. Mesh ids follow the spec's order, which is the model's.
    """
    model_path = Path(model_path)
    spec = mujoco.MjSpec.from_file(str(model_path))
    meshdir = Path(spec.meshdir or "")
    if not meshdir.is_absolute():
        meshdir = model_path.parent / meshdir
    files = {}
    for i, mesh in enumerate(spec.meshes):
        if mesh.file:
            f = Path(mesh.file)
            files[i] = f if f.is_absolute() else meshdir / f
    return files


def _colored_mesh(model: mujoco.MjModel, mesh_id: int, path: Path | None, max_faces: int) -> TriMesh | None:
    """The mesh asset's file as a vertex-coloured, smooth-shaded TriMesh in MuJoCo's mesh frame.

    Returns None when there is no file or it carries no vertex colours; then the caller uses
    MuJoCo's own (colourless) vertices. A PLY without colours next to an OBJ is also tried.
    """
    if path is None:
        return None
    loaded = None
    for candidate in (path, path.with_suffix(".ply")):
        if candidate.is_file():
            loaded = _load_colored(str(candidate), max_faces)
            if loaded is not None:
                break
    if loaded is None:
        return None
    verts, normals, colors, faces = loaded
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.mesh_quat[mesh_id])
    rot = rot.reshape(3, 3)
    local = (verts * model.mesh_scale[mesh_id] - model.mesh_pos[mesh_id]) @ rot
    # A non-uniform scale would skew normals; meshes are scaled uniformly in practice.
    local_normals = normals @ rot
    return TriMesh.build(local, local_normals, faces, colors)


@lru_cache(maxsize=16)
def _load_colored(path: str, max_faces: int):
    """(verts, normals, colors, faces) of a mesh file with vertex colours, else None (cached)."""
    import trimesh

    try:
        mesh = trimesh.load(path, process=False, force="mesh")
    except Exception as exc:  # Any unreadable file falls back to MuJoCo's vertices.
        _LOG.warning("could not read vertex colours from %s: %s", path, exc)
        return None
    if getattr(mesh.visual, "kind", None) != "vertex" or len(mesh.faces) == 0:
        return None
    verts = np.asarray(mesh.vertices, np.float64)
    faces = np.asarray(mesh.faces, np.int64)
    colors = np.asarray(mesh.visual.vertex_colors, np.float64)[:, :3] / 255.0
    if len(faces) > max_faces:
        verts, faces, colors = _decimate(verts, faces, colors, max_faces)
        _LOG.info("decimated %s to %d faces for rendering", path, len(faces))
    return crease_shaded(verts, faces, colors)


def crease_shaded(verts: np.ndarray, faces: np.ndarray, colors: np.ndarray, crease_deg: float = 35.0):
    """Smooth normals that stay sharp at creases (a wall meeting the floor, a table's edge).

    Each corner's normal averages the area-weighted normals of the faces around its vertex
    that bend less than ``crease_deg`` from its own face; corners that end up with the same
    position, normal and colour are merged again.

    Args:
        verts: (n, 3) float64 positions. faces: (m, 3) int. colors: (n, 3) float in [0, 1].

    Returns:
        (verts (k, 3), normals (k, 3), colors (k, 3), faces (m, 3)).
    """
    tri = verts[faces]
    area_normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    unit = area_normal / np.maximum(np.linalg.norm(area_normal, axis=1, keepdims=True), 1e-20)
    corner_vertex = faces.reshape(-1)
    corner_face = np.repeat(np.arange(len(faces)), 3)
    order = np.argsort(corner_vertex, kind="stable")
    starts = np.searchsorted(corner_vertex[order], corner_vertex[order], side="left")
    sizes = np.bincount(corner_vertex, minlength=len(verts))[corner_vertex[order]]
    # All (corner, neighbour corner) pairs that share a vertex: sum of k^2 over vertices.
    a = np.repeat(np.arange(len(order)), sizes)
    b = starts[a] + (np.arange(len(a)) - np.repeat(np.cumsum(sizes) - sizes, sizes))
    fa, fb = corner_face[order[a]], corner_face[order[b]]
    keep = np.einsum("ij,ij->i", unit[fa], unit[fb]) > np.cos(np.radians(crease_deg))
    normals = np.zeros((len(order), 3))
    np.add.at(normals, a[keep], area_normal[fb[keep]])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-20)
    corner_normals = np.empty_like(normals)
    corner_normals[order] = normals
    rows = np.hstack([verts[corner_vertex], np.round(corner_normals, 3), colors[corner_vertex]])
    unique, inverse = np.unique(rows, axis=0, return_inverse=True)
    return unique[:, :3], unique[:, 3:6], unique[:, 6:9], inverse.reshape(-1, 3)


def _decimate(verts, faces, colors, target: int):
    """Quadric decimation (open3d) to ``target`` faces, keeping vertex colours."""
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(verts), o3d.utility.Vector3iVector(faces))
    m.vertex_colors = o3d.utility.Vector3dVector(colors)
    m = m.simplify_quadric_decimation(target_number_of_triangles=int(target))
    return np.asarray(m.vertices), np.asarray(m.triangles), np.clip(np.asarray(m.vertex_colors), 0, 1)
