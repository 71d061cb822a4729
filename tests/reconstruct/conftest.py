"""Small synthetic rooms for the reconstruct tests: a floor, two walls and a few boxes."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

REALDATA = "/work/shared/realdata/sunrgbd_table_and_chairs.ply"


def box_room() -> trimesh.Trimesh:
    """Truth surface, world frame, metres: floor 4 x 3 m, walls x=0 and y=0 2.5 m tall, 3 boxes.

    Faces are wound so normals face the open side (floor up, walls into the room, boxes out);
    box bottoms (hidden on the floor) are left out.
    """
    def quad(corners):
        return trimesh.Trimesh(np.array(corners, float), [[0, 1, 2], [0, 2, 3]], process=False)

    parts = [_floor_around(BOXES),
             quad([[0, 0, 0], [0, 3, 0], [0, 3, 2.5], [0, 0, 2.5]]),   # wall x=0, normal +x
             quad([[0, 0, 0], [0, 0, 2.5], [4, 0, 2.5], [4, 0, 0]])]   # wall y=0, normal +y
    for centre, size in BOXES:
        b = trimesh.creation.box(extents=size)
        b.apply_translation([centre[0], centre[1], size[2] / 2])
        keep = b.face_normals[:, 2] > -0.5
        parts.append(trimesh.Trimesh(b.vertices, b.faces[keep], process=False))
    return trimesh.util.concatenate(parts)


BOXES = (([2.0, 1.5], [1.2, 0.8, 0.75]), ([0.9, 2.2], [0.45, 0.45, 0.45]), ([3.3, 0.6], [0.5, 0.8, 1.6]))
"""(centre xy, size xyz) of the fixture's boxes, metres; they stand on the floor."""


def _floor_around(boxes) -> trimesh.Trimesh:
    """The 4 x 3 m floor (normal +z) without the footprints of ``boxes`` (unseen by a scanner)."""
    lo = np.array([[cx - sx / 2, cy - sy / 2] for (cx, cy), (sx, sy, _) in boxes])
    hi = np.array([[cx + sx / 2, cy + sy / 2] for (cx, cy), (sx, sy, _) in boxes])
    xs = np.unique(np.concatenate([[0.0, 4.0], lo[:, 0], hi[:, 0]]))
    ys = np.unique(np.concatenate([[0.0, 3.0], lo[:, 1], hi[:, 1]]))
    vertices, faces = [], []
    for x0, x1 in zip(xs[:-1], xs[1:]):
        for y0, y1 in zip(ys[:-1], ys[1:]):
            c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
            if ((c > lo) & (c < hi)).all(axis=1).any():
                continue
            k = len(vertices)
            vertices += [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]]
            faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
    return trimesh.Trimesh(np.array(vertices, float), np.array(faces), process=False)


def sample_room(mesh: trimesh.Trimesh, n: int, rng: np.random.Generator, noise: float = 0.003):
    """(points (n, 3), colors (n, 3) in [0, 1], true normals (n, 3)) sampled on ``mesh`` with noise."""
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 30)))
    normals = mesh.face_normals[face]
    pts = pts + rng.normal(0.0, noise, pts.shape)
    colors = np.clip(0.5 + 0.4 * normals[:, [2, 0, 1]], 0, 1)
    return np.asarray(pts), colors, normals


def rotation_y_up() -> np.ndarray:
    """(3, 3) world -> Y-up input: world +Z -> input +Y, world +Y -> input -Z."""
    return np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])


def tilt(deg: float, axis=(1.0, 1.0, 0.0)) -> np.ndarray:
    """(3, 3) rotation by ``deg`` degrees about ``axis``."""
    from scipy.spatial.transform import Rotation

    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return Rotation.from_rotvec(np.radians(deg) * axis).as_matrix()


@pytest.fixture(scope="session")
def room_mesh() -> trimesh.Trimesh:
    return box_room()


@pytest.fixture(scope="session")
def room_points(room_mesh):
    """60k noisy points on the box room, world frame (points, colors, true normals)."""
    return sample_room(room_mesh, 60_000, np.random.default_rng(1))


def distance_to(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """(n,) float64: unsigned distance from each point to the surface of ``mesh``."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    return scene.compute_distance(o3d.core.Tensor(np.asarray(points, np.float32))).numpy().astype(np.float64)
