"""A user's single chair mesh as a seat to sit on (``evaluate-subtask sit --chair MESH``).

The mesh (.obj/.ply/.glb/..., metres, Z- or Y-up, centred anywhere) stands on a floor at its lowest
point, centred over the origin. Its seat is found as in a room: the mesh surface is sampled, a floor
of points is laid under it (a lone chair has none), and ``affordance.detect`` runs on that; Z-up is
tried first, then Y-up. The mesh is then repaired, given a block under its seat where a partly scanned
chair's mesh has none (``affordance.repair.with_seat_blocks``), and convex-decomposed like any scanned object.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.schema import Seat

_SURFACE_POINTS = 60_000
_FLOOR_SPACING = 0.02
"""Spacing of the floor points laid under the chair, metres."""
_FLOOR_MARGIN = 1.0
"""The floor reaches this far past the chair on every side, metres."""
FLOOR_SIZE = 6.0
"""Side of the floor ``chair_room_mesh`` stands a chair on, metres."""
CHAIR_RGB = np.array([150, 105, 70, 255], dtype=np.uint8)
FLOOR_RGB = np.array([190, 185, 175, 255], dtype=np.uint8)
"""Vertex colours of ``chair_room_mesh``'s chair and floor (RGBA)."""
_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Rotation taking a Y-up mesh to Z-up (x stays, y -> z)."""


def _standing(vertices: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Vertices rotated, then moved so the lowest point is on z = 0 and the xy bounds are centred."""
    v = vertices @ rotation.T
    lo, hi = v.min(axis=0), v.max(axis=0)
    return v - np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])


def _seat_of(mesh, rng: np.random.Generator) -> Seat | None:
    """The most confident seat detected on a standing chair mesh, or None."""
    from scenesit.affordance.seats import detect
    from scenesit.reconstruct.types import WorldScan

    points, faces = mesh.sample(_SURFACE_POINTS, return_index=True, seed=int(rng.integers(2**31)))
    normals = mesh.face_normals[faces]
    lo, hi = mesh.bounds[0, :2] - _FLOOR_MARGIN, mesh.bounds[1, :2] + _FLOOR_MARGIN
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], _FLOOR_SPACING), np.arange(lo[1], hi[1], _FLOOR_SPACING))
    floor = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    world = WorldScan(points=np.vstack([points, floor]), colors=None,
                      normals=np.vstack([normals, np.tile([0.0, 0.0, 1.0], (len(floor), 1))]), faces=None,
                      input_to_world=np.eye(4), up_input=np.array([0.0, 0.0, 1.0]), scale=1.0,
                      floor_inlier_fraction=len(floor) / (len(floor) + len(points)), source="chair mesh")
    seats = detect(world).seats
    return max(seats, key=lambda s: s.confidence) if seats else None


def _stand(path: str | Path):
    """(the mesh standing at the origin, Z-up, as a trimesh; its seat) of a chair mesh file."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise InputError(f"chair mesh not found: {path}")
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many types for bad files
        raise InputError(f"{path} is not a readable mesh: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or not np.all(np.isfinite(mesh.vertices)):
        raise InputError(f"{path} holds no triangles (or non-finite vertices)")
    size = float(np.max(mesh.extents))
    if not 0.3 <= size <= 3.0:
        raise InputError(f"{path} is {size:g} units across: a chair in metres is 0.3-3 m (is it in cm or mm?)")
    rng = np.random.default_rng(0)
    for rotation in (np.eye(3), _Y_UP):
        standing = trimesh.Trimesh(_standing(np.asarray(mesh.vertices, dtype=np.float64), rotation), mesh.faces,
                                   process=False)
        seat = _seat_of(standing, rng)
        if seat is not None:
            return standing, seat
    raise InputError(f"no seat found on {path} (tried it Z-up and Y-up)")


def load_chair(path: str | Path) -> tuple[list[np.ndarray], Seat]:
    """Read a chair mesh and return its convex hulls and its seat, standing at the origin.

    Returns:
        (hulls: list of (k, 3) float64 hull vertices, world frame, metres; the seat, world frame).

    Raises:
        InputError: unreadable or empty mesh, implausible size (not metres?), or no seat on it.
    """
    from scenesit.affordance.decompose import decompose
    from scenesit.affordance.repair import repair_mesh, with_seat_blocks

    standing, seat = _stand(path)
    return decompose(with_seat_blocks(repair_mesh(standing), [seat])), seat


def chair_room_mesh(path: str | Path, out: str | Path, floor_size: float = FLOOR_SIZE) -> Path:
    """Write ``out`` (.ply): a chair mesh standing at the origin (as ``load_chair`` stands it) on a
    square floor ``floor_size`` metres across at z = 0: a room ``build-scene`` reads like a scan.

    Raises:
        InputError: as ``load_chair``.
    """
    import trimesh

    from scenesit.atomic import atomic_path
    standing, _ = _stand(path)
    h = floor_size / 2  # the floor's top face only, facing up, as a scanner sees a floor
    floor = trimesh.Trimesh([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]], [[0, 1, 2], [0, 2, 3]])
    # coloured like a scan (the room's visual mesh takes its colours; none would render black)
    standing.visual.vertex_colors = np.tile(CHAIR_RGB, (len(standing.vertices), 1))
    floor.visual.vertex_colors = np.tile(FLOOR_RGB, (4, 1))
    with atomic_path(out) as tmp:
        trimesh.util.concatenate([standing, floor]).export(tmp, file_type="ply")
    return Path(out)
