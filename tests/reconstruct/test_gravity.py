"""to_world: floor, up axis, units and input_to_world, on Z-up / Y-up / tilted / scaled inputs."""
from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

from conftest import REALDATA, rotation_y_up, tilt
from scenesit.conventions import apply_transform
from scenesit.errors import InputError, NoFloorError
from scenesit.reconstruct import Scan, load_scan, to_world

FRAMES = [  # (up, rotation world -> input, units, metres per unit)
    ("z", np.eye(3), "m", 1.0),
    ("y", rotation_y_up(), "mm", 0.001),
    ("z tilted 12", tilt(12.0), "cm", 0.01),
    ("y tilted 8", rotation_y_up() @ tilt(8.0, (1.0, -0.3, 0.0)), "m", 1.0),
    ("z tilted 15", tilt(15.0, (0.2, 1.0, 0.0)), "mm", 0.001),
]


def _input_frame(points, rotation, scale, offset=(0.7, -1.3, 2.1)):
    """World points -> (input points, true input_to_world)."""
    world_to_input = np.eye(4)
    world_to_input[:3, :3] = rotation / scale
    world_to_input[:3, 3] = np.asarray(offset) / scale
    return apply_transform(points, world_to_input), np.linalg.inv(world_to_input)


@pytest.mark.parametrize("name, rotation, units, scale", FRAMES, ids=[f[0] for f in FRAMES])
def test_floor_up_and_units_recovered(room_points, name, rotation, units, scale):
    points = room_points[0]
    points_input, truth = _input_frame(points, rotation, scale)
    world = to_world(Scan(points_input, source=name))
    assert world.scale == scale
    true_up = rotation @ np.array([0.0, 0.0, 1.0])
    assert np.degrees(np.arccos(np.clip(world.up_input @ true_up, -1, 1))) < 1.0
    # the floor lands on z = 0 (within 1 cm), and the world is the truth up to a turn about Z
    floor = np.abs(points[:, 2]) < 0.005
    assert abs(np.median(world.points[floor, 2])) < 0.01
    np.testing.assert_allclose(world.points[:, 2], points[:, 2], atol=0.02)
    linear = world.input_to_world[:3, :3] / scale
    np.testing.assert_allclose(linear @ linear.T, np.eye(3), atol=1e-9)
    assert world.input_to_world[3].tolist() == [0, 0, 0, 1]
    np.testing.assert_allclose(apply_transform(points_input, world.input_to_world), world.points)
    assert 0.2 < world.floor_inlier_fraction < 0.6


def test_known_point_maps_for_an_offset_z_up_input(room_points):
    points = room_points[0] + [3.0, -2.0, 1.25]  # the floor at z = 1.25 in the input
    world = to_world(Scan(points))
    mapped = apply_transform([[3.0, -2.0, 1.25], [4.0, 0.0, 3.75]], world.input_to_world)
    np.testing.assert_allclose(mapped, [[3.0, -2.0, 0.0], [4.0, 0.0, 2.5]], atol=0.01)


def test_y_up_maps_input_y_to_world_z(room_points):
    points_input, _ = _input_frame(room_points[0], rotation_y_up(), 1.0, offset=(0, 0, 0))
    world = to_world(Scan(points_input))
    np.testing.assert_allclose(world.input_to_world[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=0.01)


def test_units_and_up_overrides(room_points):
    points_input, _ = _input_frame(room_points[0], rotation_y_up(), 0.01)
    assert to_world(Scan(points_input), units="mm").scale == 0.001  # the user knows better
    world = to_world(Scan(points_input), up="y", units="cm")
    assert world.scale == 0.01 and world.up_input[1] > 0.999
    with pytest.raises(NoFloorError, match="normal near \\+Z"):
        to_world(Scan(points_input), up="z")  # a Y-up room has no floor facing +Z
    with pytest.raises(InputError, match="--units should be one of auto, m, cm, mm: got 'inch'"):
        to_world(Scan(points_input), units="inch")


def test_implausible_units_are_refused(room_points):
    points_mm, _ = _input_frame(room_points[0], rotation_y_up(), 0.001)
    with pytest.raises(InputError, match="wrong units.*--units mm"):
        to_world(Scan(points_mm), units="m")  # a room thousands of metres tall
    points_m, _ = _input_frame(room_points[0], rotation_y_up(), 1.0)
    with pytest.raises(InputError, match="wrong units.*--units m"):
        to_world(Scan(points_m), units="mm")  # a room a few millimetres tall


def test_normals_rotate_with_the_points(room_points):
    points, _, normals = room_points
    points_input, _ = _input_frame(points, tilt(10.0), 1.0)
    world = to_world(Scan(points_input, normals=normals @ tilt(10.0).T))
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", world.normals, normals)), 1.0, atol=0.01)


@pytest.mark.parametrize("shape", ["sphere", "blob"])
def test_no_floor_raises(shape):
    rng = np.random.default_rng(3)
    if shape == "sphere":
        points = rng.normal(size=(20_000, 3))
        points = 0.4 * points / np.linalg.norm(points, axis=1, keepdims=True)
    else:
        points = rng.normal(size=(20_000, 3)) * [1.0, 0.6, 0.8]
    with pytest.raises(NoFloorError, match="no floor found"):
        to_world(Scan(points, source=shape))


@pytest.mark.skipif(not os.path.exists(REALDATA), reason="real SUN RGB-D scan not present")
def test_real_scan_floor_below_the_camera():
    world = to_world(load_scan(REALDATA))
    assert world.scale == 1.0
    assert world.up_input[2] > np.cos(np.radians(8))  # up ~ +Z
    camera_height = apply_transform([[0.0, 0.0, 0.0]], world.input_to_world)[0, 2]
    assert 1.45 < camera_height < 1.8
    assert np.percentile(world.points[:, 2], 1) > -0.05  # nothing much below the floor


@pytest.mark.skipif(importlib.util.find_spec("scenesit.synth.scanner") is None, reason="scenesit.synth not built")
@pytest.mark.parametrize("seed, up, units, tilt_deg", [(0, "y", "mm", 8.0), (1, "z", "cm", 14.0)])
def test_synth_room_in_a_sensor_frame(seed, up, units, tilt_deg):
    from scenesit.synth import generate_room, perturb_frame, scan_room

    rng = np.random.default_rng(seed)
    scan = scan_room(generate_room(seed), rng, n_points=60_000)
    points_input, truth = perturb_frame(scan.points, rng, up=up, units=units, tilt_deg=tilt_deg, yaw_deg=None)
    world = to_world(Scan(points_input))
    assert world.scale == {"mm": 0.001, "cm": 0.01}[units]
    true_up = np.linalg.inv(truth)[:3, :3] @ [0.0, 0.0, 1.0]
    true_up /= np.linalg.norm(true_up)
    assert np.degrees(np.arccos(np.clip(world.up_input @ true_up, -1, 1))) < 1.0
    np.testing.assert_allclose(world.points[:, 2], scan.points[:, 2], atol=0.02)


def test_mesh_with_a_two_triangle_floor():
    import trimesh

    floor = trimesh.Trimesh([[0, 0, 0], [5, 0, 0], [5, 4, 0], [0, 4, 0]], [[0, 1, 2], [0, 2, 3]])
    table = trimesh.creation.box(extents=[1.2, 0.8, 0.75])
    table.apply_translation([2.5, 2.0, 0.375])
    shelf = trimesh.creation.box(extents=[0.4, 1.5, 2.0])
    shelf.apply_translation([0.3, 1.0, 1.0])
    room = trimesh.util.concatenate([floor, table, shelf])
    world_to_input = np.eye(4)
    world_to_input[:3, :3] = rotation_y_up() * 1000.0
    world_to_input[:3, 3] = [10.0, -40.0, 25.0]
    room.apply_transform(world_to_input)
    world = to_world(Scan(np.asarray(room.vertices), faces=np.asarray(room.faces)))
    assert world.scale == 0.001 and world.up_input[1] > 0.9999
    assert world.faces is not None and len(world.faces) == len(room.faces)
    np.testing.assert_allclose(world.points[:4, 2], 0.0, atol=1e-3)  # the floor corners, to a millimetre
    assert world.points[:, 2].max() == pytest.approx(2.0, abs=1e-3)
