"""Shared synth fixtures: a few generated rooms and one scan (built once per session)."""
import numpy as np
import pytest

from scenesit.synth import generate_room, scan_room

ROOM_SEEDS = (0, 1, 2, 3, 4, 5, 6, 7)


@pytest.fixture(scope="session")
def rooms():
    """Rooms of ``ROOM_SEEDS``, in order."""
    return [generate_room(seed) for seed in ROOM_SEEDS]


@pytest.fixture(scope="session")
def room():
    """One room with seats of several kinds."""
    return generate_room(0)


@pytest.fixture(scope="session")
def scan(room):
    """A default-noise 200k-point scan of ``room``."""
    return scan_room(room, np.random.default_rng(11), n_points=200_000)


@pytest.fixture(scope="session")
def o3d_scene():
    """Builds an open3d RaycastingScene from trimesh meshes."""
    return _raycasting_scene


@pytest.fixture(scope="session")
def cast_down():
    """Casts rays straight down against meshes; see ``_cast_down``."""
    return _cast_down


def _raycasting_scene(meshes):
    """An open3d RaycastingScene of trimesh meshes."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    for m in meshes:
        scene.add_triangles(o3d.core.Tensor(np.asarray(m.vertices, np.float32)),
                            o3d.core.Tensor(np.asarray(m.faces, np.uint32)))
    return scene


def _cast_down(meshes, xy, z_from):
    """(n,) float64 hit heights of rays cast straight down from (xy, z_from); -inf where none hit."""
    import open3d as o3d

    xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
    rays = np.zeros((len(xy), 6), np.float32)
    rays[:, :2], rays[:, 2], rays[:, 5] = xy, z_from, -1.0
    t = _raycasting_scene(meshes).cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy().astype(np.float64)
    return np.where(np.isfinite(t), z_from - t, -np.inf)
