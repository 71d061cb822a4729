"""prepare / reconstruct end to end on files."""
from __future__ import annotations

import importlib.util
import os

import numpy as np
import open3d as o3d
import pytest
import trimesh

from conftest import REALDATA, rotation_y_up
from scenesit.errors import NoFloorError
from scenesit.reconstruct import MeshParams, WorldScan, prepare, reconstruct


def test_prepare_a_y_up_centimetre_mesh(tmp_path, room_mesh):
    mesh = room_mesh.copy()
    mesh.apply_transform(np.block([[rotation_y_up() * 100.0, np.zeros((3, 1))], [np.zeros((1, 3)), 1.0]]))
    mesh.export(tmp_path / "room.obj")
    world = prepare(tmp_path / "room.obj")
    assert isinstance(world, WorldScan) and world.faces is None and world.scale == 0.01
    assert len(world.points) > 50_000
    assert np.percentile(world.points[:, 2], 0.5) > -0.01 and world.points[:, 2].max() < 2.52
    floor = world.points[:, 2] < 0.005
    assert (world.normals[floor, 2] > 0.99).mean() > 0.9


def test_reconstruct_keeps_an_old_output_on_failure(tmp_path):
    ball = np.random.default_rng(0).normal(size=(3000, 3))
    o3d.io.write_point_cloud(str(tmp_path / "ball.ply"), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(ball / np.linalg.norm(ball, axis=1, keepdims=True))))
    out = tmp_path / "mesh.ply"
    out.write_text("old")
    with pytest.raises(NoFloorError):
        reconstruct(tmp_path / "ball.ply", out)
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["ball.ply", "mesh.ply"]


@pytest.mark.skipif(not os.path.exists(REALDATA), reason="real SUN RGB-D scan not present")
def test_real_scan_prepares_and_meshes(tmp_path):
    world = prepare(REALDATA)
    assert world.up_input[2] > 0.99 and 1.45 < world.input_to_world[2, 3] < 1.8
    floor = (world.points[:, 2] < 0.03) & (np.abs(world.normals[:, 2]) > 0.9)
    assert floor.sum() > 100 and (world.normals[floor, 2] > 0).all()
    mesh = reconstruct(REALDATA, tmp_path / "real.ply", params=MeshParams(max_depth=8))
    assert len(mesh.faces) > 5000 and np.percentile(mesh.vertices[:, 2], 1) > -0.1


@pytest.mark.skipif(importlib.util.find_spec("scenesit.synth.scanner") is None, reason="scenesit.synth not built")
def test_synth_scan_file_prepares_with_normals_toward_the_scanner(tmp_path):
    from scenesit.synth import generate_room, perturb_frame, scan_room, write_scan_ply

    rng = np.random.default_rng(2)
    scan = scan_room(generate_room(2), rng, n_points=80_000)
    points_input, truth = perturb_frame(scan.points, rng, up="y", units="mm", tilt_deg=8.0)
    write_scan_ply(tmp_path / "scan.ply", points_input, scan.colors)
    world = prepare(tmp_path / "scan.ply")
    assert world.scale == 0.001 and world.colors is not None
    # the recovered world is the truth up to a turn about Z: heights agree
    truth_world = trimesh.transform_points(points_input, truth)
    assert abs(np.percentile(truth_world[:, 2], 50) - np.percentile(world.points[:, 2], 50)) < 0.02
    # normals point toward the open side: toward the scanner that saw them (nearest one)
    to_world = world.input_to_world
    views = trimesh.transform_points(trimesh.transform_points(scan.viewpoints, np.linalg.inv(truth)), to_world)
    nearest = views[np.argmin(np.linalg.norm(world.points[:, None] - views[None], axis=2), axis=1)]
    toward = np.einsum("ij,ij->i", world.normals, nearest - world.points)
    assert (toward > 0).mean() > 0.95
