"""clean_scan: downsampling, outliers, oriented normals; scale-aware for input-frame scans."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from conftest import sample_room
from scenesit.reconstruct import CleanParams, Scan, WorldScan, clean_scan


def _world(points, colors=None):
    return WorldScan(points=points, colors=colors, normals=None, faces=None, input_to_world=np.eye(4),
                     up_input=np.array([0.0, 0.0, 1.0]), scale=1.0, floor_inlier_fraction=0.3, source="fixture")


@pytest.fixture(scope="module")
def cleaned(room_points):
    points, colors, normals = room_points
    return clean_scan(_world(points, colors)), room_points


def test_normals_face_the_open_side(cleaned):
    world, (points, _, true_normals) = cleaned
    truth = true_normals[cKDTree(points).query(world.points)[1]]
    agree = np.einsum("ij,ij->i", world.normals, truth)
    assert (agree > 0.0).mean() > 0.98  # right side of the surface
    assert np.median(np.abs(agree)) > 0.99  # and the right direction
    np.testing.assert_allclose(np.linalg.norm(world.normals, axis=1), 1.0, atol=1e-9)
    floor = (world.points[:, 2] < 0.01) & (np.abs(world.normals[:, 2]) > 0.9)
    assert floor.sum() > 1000 and (world.normals[floor, 2] > 0).all()


def test_voxel_and_colours(cleaned):
    world, (points, colors, _) = cleaned
    assert isinstance(world, WorldScan) and world.faces is None
    assert len(world.points) < len(points)
    spacing = cKDTree(world.points).query(world.points, k=2)[0][:, 1]
    assert np.median(spacing) > 0.005  # about one point per 1 cm voxel (voxel means sit closer)
    assert world.colors.shape == world.points.shape and 0 <= world.colors.min() and world.colors.max() <= 1


def test_outliers_removed(room_points):
    points = room_points[0]
    strays = np.random.default_rng(5).uniform([0, 0, 0], [4, 3, 2.5], (30, 3))
    strays = strays[cKDTree(points).query(strays)[0] > 0.2]
    world = clean_scan(_world(np.vstack([points, strays])))
    assert cKDTree(world.points).query(strays)[0].min() > 0.05


def test_input_units_scale_the_voxel(room_points):
    points_mm = room_points[0][:20_000] * 1000.0
    in_metres = clean_scan(Scan(points_mm / 1000.0), CleanParams(voxel=0.05))
    in_mm = clean_scan(Scan(points_mm), CleanParams(voxel=0.05), scale=0.001)
    assert isinstance(in_mm, Scan)
    assert abs(len(in_mm.points) - len(in_metres.points)) < 0.01 * len(in_metres.points)


def test_mesh_input_is_sampled_on_its_surface(room_mesh):
    world = _world(np.asarray(room_mesh.vertices), None)
    world.faces = np.asarray(room_mesh.faces)
    out = clean_scan(world, CleanParams(voxel=0.03))
    assert out.faces is None and len(out.points) > 10_000
    floor = np.abs(out.points[:, 2]) < 0.005  # (wall bottoms included: their normals are level)
    assert floor.sum() > 1000 and (out.normals[floor, 2] > 0.99).mean() > 0.9
    assert (out.normals[floor, 2] > -0.1).all()  # face winding kept: nothing faces down


def test_closed_form_normals_match_eigh():
    from scenesit.reconstruct.cleanup import _least_eigenvector

    rng = np.random.default_rng(0)
    hood = rng.normal(size=(2000, 12, 3)) * rng.uniform(0.001, 1.0, (2000, 1, 3))
    cov = np.matmul(hood.transpose(0, 2, 1), hood)
    want = np.linalg.eigh(cov)[1][:, :, 0]
    got = _least_eigenvector(cov)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", want, got)), 1.0, atol=1e-6)
    np.testing.assert_array_equal(_least_eigenvector(np.zeros((1, 3, 3))), [[0.0, 0.0, 1.0]])


def test_a_ceiling_faces_down_even_when_it_outweighs_the_floor():
    def quad(corners):
        return trimesh.Trimesh(np.array(corners, float), [[0, 1, 2], [0, 2, 3]])

    # little floor is seen (a 0.6 m strip), the whole ceiling is: level surfaces vote by height
    shell = trimesh.util.concatenate([
        quad([[0, 0, 0], [4, 0, 0], [4, 0.6, 0], [0, 0.6, 0]]),  # floor strip, normal +z
        quad([[0, 0, 0], [0, 0, 2.5], [4, 0, 2.5], [4, 0, 0]]),  # wall y=0, normal +y
        quad([[0, 0, 0], [0, 3, 0], [0, 3, 2.5], [0, 0, 2.5]]),  # wall x=0, normal +x
        quad([[0, 0, 2.5], [0, 3, 2.5], [4, 3, 2.5], [4, 0, 2.5]])])  # ceiling, normal -z
    assert shell.face_normals[-1, 2] < -0.99
    points, _, normals = sample_room(shell, 60_000, np.random.default_rng(4))
    world = clean_scan(_world(points))
    truth = normals[cKDTree(points).query(world.points)[1]]
    agree = np.einsum("ij,ij->i", world.normals, truth) > 0
    top = world.points[:, 2] > 2.45
    assert top.sum() > 1000 and agree[top].mean() > 0.97
    assert agree.mean() > 0.97
