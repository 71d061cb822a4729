"""A user's chair mesh: any placement, Y- or Z-up, its seat found; clear errors otherwise."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from scenesit.control.chair_mesh import FLOOR_SIZE, chair_room_mesh, load_chair
from scenesit.errors import InputError
from scenesit.synth import make_chair


def test_y_up_chair_anywhere_gets_its_seat(tmp_path) -> None:
    chair = make_chair("plain", np.random.default_rng(3), seat_height=0.45)
    to_y_up = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    v = chair.mesh.vertices @ to_y_up.T + [2.0, 0.3, -1.0]
    trimesh.Trimesh(v, chair.mesh.faces).export(tmp_path / "chair.obj")
    hulls, seat = load_chair(tmp_path / "chair.obj")
    assert 1 <= len(hulls) <= 12
    assert abs(seat.height - 0.45) < 0.06 and seat.forward[0] > 0.95     # the chair faces +X as built
    assert np.linalg.norm(seat.center[:2]) < 0.15                          # centred over the origin


def test_chair_mesh_mistakes(tmp_path) -> None:
    with pytest.raises(InputError, match="not found"):
        load_chair(tmp_path / "missing.obj")
    trimesh.creation.box([40.0, 40.0, 45.0]).export(tmp_path / "cm.ply")   # a chair-sized box in cm
    with pytest.raises(InputError, match="in cm or mm"):
        load_chair(tmp_path / "cm.ply")
    pole = trimesh.creation.cylinder(radius=0.05, height=1.2)               # nothing to sit on
    pole.export(tmp_path / "pole.ply")
    with pytest.raises(InputError, match="no seat"):
        load_chair(tmp_path / "pole.ply")


def test_chair_room_mesh_stands_the_chair_on_a_floor(tmp_path) -> None:
    """A Y-up chair anywhere becomes a Z-up room mesh: the chair on z = 0 over the origin, on a floor: a
    room the scene pipeline reads like a scan."""
    from scenesit.affordance import detect_seats
    chair = make_chair("armchair", np.random.default_rng(1), seat_height=0.45)
    to_y_up = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    trimesh.Trimesh(chair.mesh.vertices @ to_y_up.T + [2.0, 0.3, -1.0], chair.mesh.faces).export(tmp_path / "c.obj")
    out = chair_room_mesh(tmp_path / "c.obj", tmp_path / "room.ply")
    room = trimesh.load(out, force="mesh")
    np.testing.assert_allclose(room.bounds[0], [-FLOOR_SIZE / 2, -FLOOR_SIZE / 2, 0.0], atol=1e-6)
    assert room.bounds[1][2] == pytest.approx(chair.mesh.extents[2], abs=0.01)   # upright: its height on Z
    seats = detect_seats(str(out))
    assert len(seats) >= 1 and abs(seats[0].height - 0.45) < 0.06
