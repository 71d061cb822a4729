"""Values the reconstruct stage hands on: a loaded scan, a gravity-aligned scan, a room mesh."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Scan:
    """A scan as loaded, in the input file's own frame and units.

    Attributes:
        points: (n, 3) float64, input frame, input units.
        colors: (n, 3) float64 in [0, 1], or None.
        normals: (n, 3) float64 unit vectors, input frame, or None.
        faces: (m, 3) int64 indices into ``points`` when the input was a mesh, else None.
        source: the file it came from.
        up_hint: the up axis when the input's frame says it: '-y' for a camera frame (+Y
            down, +Z forward, as an RGB-D frame), else None (search +Z and +Y).
        units_hint: the length unit when the input says it ('m' for an RGB-D frame), else None.
    """

    points: np.ndarray
    colors: np.ndarray | None = None
    normals: np.ndarray | None = None
    faces: np.ndarray | None = None
    source: str = ""
    up_hint: str | None = None
    units_hint: str | None = None


@dataclass
class WorldScan:
    """A scan in the world frame: metres, +Z up, the floor at z = 0.

    Attributes:
        points: (n, 3) float64, world frame, metres.
        colors: (n, 3) float64 in [0, 1], or None.
        normals: (n, 3) float64 unit vectors, world frame, or None. After ``clean_scan``:
            oriented (floor normals point up, others toward the open side of their surface).
        faces: (m, 3) int64 indices into ``points`` when it is a mesh, else None.
        input_to_world: (4, 4) float64 affine map from the input frame (input units) to the
            world frame (metres); its linear part is ``scale`` times a rotation.
        up_input: (3,) float64 unit vector, the up direction in the input frame.
        scale: metres per input unit (1, 0.01 or 0.001).
        floor_inlier_fraction: fraction of the (sub-sampled) input points on the floor plane.
        source: the file it came from.
    """

    points: np.ndarray
    colors: np.ndarray | None
    normals: np.ndarray | None
    faces: np.ndarray | None
    input_to_world: np.ndarray
    up_input: np.ndarray
    scale: float
    floor_inlier_fraction: float
    source: str = ""


@dataclass
class RoomMesh:
    """A triangle mesh of a room in the world frame.

    Attributes:
        vertices: (v, 3) float64, world frame, metres.
        faces: (f, 3) int64 indices into ``vertices``.
        vertex_colors: (v, 3) float64 in [0, 1], or None.
        input_to_world: (4, 4) float64 affine map from the scan's input frame (input units)
            to the world frame (metres), when the mesh came from a scan; else None.
    """

    vertices: np.ndarray
    faces: np.ndarray
    vertex_colors: np.ndarray | None = None
    input_to_world: np.ndarray | None = None

    def to_trimesh(self):
        """The mesh as a ``trimesh.Trimesh`` (vertex colours as RGBA uint8 when known)."""
        import trimesh

        colors = None
        if self.vertex_colors is not None:
            colors = np.clip(np.round(self.vertex_colors * 255.0), 0, 255).astype(np.uint8)
        return trimesh.Trimesh(vertices=self.vertices, faces=self.faces, vertex_colors=colors, process=False)
