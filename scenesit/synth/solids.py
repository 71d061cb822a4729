"""Solid primitives for procedural furniture and rooms: boxes, cylinders, their watertight union."""
from __future__ import annotations

import numpy as np
import trimesh

CIRCLE_SEGMENTS = 20
"""Circle segments of cylinders: round enough for a seat detector, few triangles."""


def box(lo, hi):
    """A manifold3d box between corners ``lo`` and ``hi``: (3,) float, metres."""
    import manifold3d

    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return manifold3d.Manifold.cube(list(hi - lo)).translate(list(lo))


def cylinder(x: float, y: float, z0: float, z1: float, radius: float):
    """A manifold3d vertical cylinder of ``radius`` at (x, y), from z0 to z1 (metres)."""
    import manifold3d

    return manifold3d.Manifold.cylinder(z1 - z0, radius, -1.0, CIRCLE_SEGMENTS).translate([x, y, z0])


def union(parts) -> trimesh.Trimesh:
    """The watertight trimesh of the boolean union of manifold3d solids."""
    import manifold3d

    solid = manifold3d.Manifold.batch_boolean(list(parts), manifold3d.OpType.Add)
    out = solid.to_mesh64()
    return trimesh.Trimesh(np.asarray(out.vert_properties[:, :3], dtype=np.float64),
                           np.asarray(out.tri_verts, dtype=np.int64), process=False)
