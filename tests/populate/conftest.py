"""Fixtures of the populate tests: small scene folders built in code (box furniture, no CoACD, no scan).

``room_dir``: a 5 x 4 m walled room with a chair (object 0, one seat), a three-place sofa
(object 1, seats 1-3) and a table (object 2) in the middle. ``empty_room_dir``: the same walls,
only the table, no seat.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scenesit.schema import SceneObject, Seat, SeatsDocument
from scenesit.sim.scene import SceneBody, build_scene_spec
from scenesit.sim.scene_io import write_scene
from scenesit.sim.walls import Boundary, walls_from_boundary

SEAT_HEIGHT = 0.45
"""Seat surface height of the box chair and sofa, metres."""


def box(lo, hi) -> np.ndarray:
    """(8, 3) corners of an axis-aligned box, world metres."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _furniture(with_seats: bool) -> tuple[list[SceneBody], list[Seat], list[SceneObject]]:
    h = SEAT_HEIGHT
    table = SceneBody("object_2", "table", [box([-0.4, -0.3, 0.0], [0.4, 0.3, 0.72])])
    objects = [SceneObject(2, "table", [-0.4, -0.3, 0.0], [0.4, 0.3, 0.72])]
    if not with_seats:
        return [table], [], objects
    # Chair at x = 1.8 facing -x (backrest on its +x side); sofa along the -y wall facing +y.
    chair = SceneBody("object_0", "chair", [box([1.55, -0.25, 0.0], [2.05, 0.25, h]),
                                            box([1.95, -0.25, h], [2.05, 0.25, 0.9])], seating=True)
    sofa = SceneBody("object_1", "sofa", [box([-0.85, -1.95, 0.0], [0.85, -1.25, h]),
                                          box([-0.85, -1.95, h], [0.85, -1.8, 0.85])], seating=True)
    seats = [Seat(0, 0, "chair", [1.77, 0.0, h], [-1, 0, 0], [0.5, 0.45], h, True)]
    for k, x in enumerate((-0.55, 0.0, 0.55)):
        seats.append(Seat(k + 1, 1, "sofa", [x, -1.52, h], [0, 1, 0], [0.55, 0.55], h, True))
    objects += [SceneObject(0, "chair", [1.55, -0.25, 0.0], [2.05, 0.25, 0.9]),
                SceneObject(1, "sofa", [-0.85, -1.95, 0.0], [0.85, -1.25, 0.85])]
    return [chair, sofa, table], seats, objects


def write_room(folder: Path, *, with_seats: bool = True) -> Path:
    """Write the test room's scene folder (``build-scene``'s layout) and return it."""
    bodies, seats, objects = _furniture(with_seats)
    walls = walls_from_boundary(Boundary(center=np.zeros(2), half_size=np.array([2.5, 2.0]), yaw=0.0, height=2.2))
    spec = build_scene_spec(bodies, walls=walls)
    doc = SeatsDocument(input="test-room", seats=seats, objects=objects)
    return write_scene(spec, folder, doc, {"input": "test-room", "timings_s": {}})


@pytest.fixture(scope="session")
def room_dir(tmp_path_factory) -> Path:
    return write_room(tmp_path_factory.mktemp("room") / "scene")


@pytest.fixture(scope="session")
def empty_room_dir(tmp_path_factory) -> Path:
    return write_room(tmp_path_factory.mktemp("empty") / "scene", with_seats=False)
