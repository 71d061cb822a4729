"""mesh_scan: Poisson and ball pivoting follow the true surface; cleanup and decimation."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from conftest import distance_to
from scenesit.errors import InputError
from scenesit.reconstruct import CleanParams, MeshParams, RoomMesh, WorldScan, clean_scan, cleanup_mesh, mesh_scan

_PARAMS = MeshParams(voxel=0.02, max_depth=7, target_faces=30_000)


@pytest.fixture(scope="module")
def world(room_points):
    points, colors, _ = room_points
    scan = WorldScan(points=points, colors=colors, normals=None, faces=None, input_to_world=np.eye(4),
                     up_input=np.array([0.0, 0.0, 1.0]), scale=1.0, floor_inlier_fraction=0.3, source="fixture")
    return clean_scan(scan, CleanParams(voxel=0.02))


@pytest.mark.parametrize("method", ["poisson", "bpa"])
def test_mesh_follows_the_true_surface(world, room_mesh, method):
    mesh = mesh_scan(world, method=method, params=_PARAMS)
    assert isinstance(mesh, RoomMesh) and mesh.faces.dtype == np.int64
    assert 1000 < len(mesh.faces) <= _PARAMS.target_faces
    assert np.mean(distance_to(room_mesh, mesh.vertices)) < 0.02  # vertices on the truth
    truth_samples = trimesh.sample.sample_surface(room_mesh, 4000, seed=2)[0]
    covered = distance_to(mesh.to_trimesh(), truth_samples) < 0.03
    assert covered.mean() > 0.9  # and the truth covered by the mesh
    assert mesh.vertex_colors is not None and mesh.vertex_colors.shape == mesh.vertices.shape
    np.testing.assert_array_equal(mesh.input_to_world, np.eye(4))
    tm = mesh.to_trimesh()
    assert tm.visual.vertex_colors.dtype == np.uint8


def test_cleanup_drops_small_pieces_and_decimates():
    big = trimesh.creation.icosphere(subdivisions=5)  # 20480 faces
    speck = trimesh.creation.icosphere(subdivisions=0, radius=0.01)  # 20 faces: under 0.2 %
    speck.apply_translation([3.0, 0, 0])
    both = trimesh.util.concatenate([big, speck])
    mesh = cleanup_mesh(both.vertices, both.faces, None, MeshParams(target_faces=5000))
    assert 4000 <= len(mesh.faces) <= 5000
    assert mesh.vertices[:, 0].max() < 1.1  # the speck is gone
    assert mesh.vertex_colors is None
    assert trimesh.Trimesh(mesh.vertices, mesh.faces).is_watertight


def test_mesh_input_passes_through_cleanup(room_mesh):
    dense = room_mesh.subdivide_to_size(0.3)
    scan = WorldScan(points=np.asarray(dense.vertices), colors=None, normals=None, faces=np.asarray(dense.faces),
                     input_to_world=np.eye(4), up_input=np.array([0, 0, 1.0]), scale=1.0,
                     floor_inlier_fraction=0.3, source="mesh")
    mesh = mesh_scan(scan, params=MeshParams(target_faces=0))
    assert mesh.to_trimesh().area == pytest.approx(dense.area, rel=1e-3)


def test_bad_requests(world):
    with pytest.raises(InputError, match="--method should be one of poisson, bpa: got 'marching'"):
        mesh_scan(world, method="marching")
    few = WorldScan(points=world.points[:50], colors=None, normals=world.normals[:50], faces=None,
                    input_to_world=np.eye(4), up_input=np.array([0, 0, 1.0]), scale=1.0,
                    floor_inlier_fraction=0.3, source="few")
    with pytest.raises(InputError, match="50 points with normals are too few to mesh"):
        mesh_scan(few)
