"""repair_mesh closes and unions furniture meshes; mesh_from_points solidifies scanned objects."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from scenesit.affordance.repair import mesh_from_points, repair_mesh
from scenesit.errors import InputError
from scenesit.synth import make_chair


def _boxes_chair() -> tuple[trimesh.Trimesh, float]:
    """A chair of overlapping boxes (each closed, together self-intersecting), seat top 0.45 m,
    and the volume of their union."""
    parts = [trimesh.creation.box(bounds=[[-0.22, -0.22, 0.40], [0.22, 0.22, 0.45]])]
    parts += [trimesh.creation.box(bounds=[[x - 0.02, y - 0.02, 0.0], [x + 0.02, y + 0.02, 0.42]])
              for x in (-0.19, 0.19) for y in (-0.19, 0.19)]
    parts.append(trimesh.creation.box(bounds=[[-0.22, 0.18, 0.43], [0.22, 0.22, 0.90]]))
    # seat 0.44*0.44*0.05, legs 4 * 0.04*0.04*0.40 below it, back 0.44*0.04*0.45 above it
    union_volume = 0.44 * 0.44 * 0.05 + 4 * 0.04 * 0.04 * 0.40 + 0.44 * 0.04 * 0.45
    return trimesh.util.concatenate(parts), union_volume


def test_repair_unions_intersecting_parts():
    chair, union_volume = _boxes_chair()
    repaired = repair_mesh(chair)
    assert repaired.is_watertight and repaired.is_winding_consistent
    assert repaired.volume == pytest.approx(union_volume, rel=1e-3)
    assert len(repaired.split(only_watertight=False)) == 1  # one solid, not six overlapping ones


def test_repair_closes_holes_in_a_procedural_chair(rng):
    chair = make_chair("armchair", rng).mesh
    volume = chair.volume
    holey = chair.copy()
    holey.update_faces(np.arange(len(holey.faces)) % 17 != 0)  # drop every 17th face
    assert not holey.is_watertight
    repaired = repair_mesh(holey)
    assert repaired.is_watertight and repaired.is_winding_consistent and repaired.volume > 0
    assert repaired.volume == pytest.approx(volume, rel=0.05)
    np.testing.assert_allclose(repaired.bounds, chair.bounds, atol=0.01)


def test_repair_fixes_inverted_winding():
    box = trimesh.creation.box(extents=[0.4, 0.4, 0.4])
    box.invert()
    assert box.volume < 0
    assert repair_mesh(box).volume == pytest.approx(0.064, rel=1e-6)


@pytest.mark.parametrize("vertices, faces, message", [
    (np.zeros((0, 3)), np.zeros((0, 3), dtype=int), "empty mesh"),
    (np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), np.array([[0, 1, 2]]), "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.array([[0, 1, 2]]), "degenerate"),
])
def test_repair_bad_input(vertices, faces, message):
    with pytest.raises(InputError, match=message):
        repair_mesh(trimesh.Trimesh(vertices, faces, process=False))


def _scanned_chair(rng: np.random.Generator, n: int = 6000, noise: float = 0.005) -> np.ndarray:
    """Noisy points on the top and sides (not the underside) of the boxes chair."""
    chair, _ = _boxes_chair()
    solid = repair_mesh(chair)
    points, faces = trimesh.sample.sample_surface(solid, 3 * n, seed=int(rng.integers(1 << 31)))
    seen = solid.face_normals[faces][:, 2] > -0.5  # a scanner rarely sees undersides
    points = points[seen][:n]
    return points + rng.normal(scale=noise, size=points.shape)


def test_mesh_from_points_is_watertight_and_keeps_the_seat_height(rng):
    points = _scanned_chair(rng)
    solid = mesh_from_points(points)
    assert solid.is_watertight and solid.is_winding_consistent and solid.volume > 0
    assert solid.bounds[0][2] == pytest.approx(0.0, abs=1e-6)  # stands on the floor
    # The seat top (0.45 m): the highest vertex over the seat's middle, in front of the back.
    v = solid.vertices
    over_seat = (np.abs(v[:, 0]) < 0.15) & (v[:, 1] > -0.15) & (v[:, 1] < 0.1)
    assert over_seat.sum() > 0
    assert np.max(v[over_seat, 2]) == pytest.approx(0.45, abs=0.01)
    assert solid.bounds[1][2] == pytest.approx(0.90, abs=0.02)  # the backrest top


def test_mesh_from_points_closes_sparse_gaps(rng):
    top = np.c_[rng.uniform(-0.3, 0.3, (400, 2)), np.full(400, 0.5)]  # ~3 cm spacing on a 2 cm grid
    solid = mesh_from_points(top)
    assert solid.is_watertight
    assert len(solid.split(only_watertight=False)) == 1
    footprint = solid.volume / 0.5
    assert 0.6 * 0.6 * 0.9 < footprint < 0.66 * 0.66  # holes filled, grown by at most a cell


def test_mesh_from_points_coarsens_large_objects(rng):
    xy = rng.uniform([0.0, 0.0], [2.4, 0.9], (20000, 2))
    wavy = np.c_[xy, 0.45 + 0.1 * np.sin(3.0 * xy[:, 0])]  # a rough 2.4 m top: many height levels
    fine = mesh_from_points(wavy, max_cells=1000)  # 2 cm cells
    coarse = mesh_from_points(wavy)  # 48 cells along 2.4 m: 5 cm cells
    assert len(coarse.faces) < 0.6 * len(fine.faces)
    for solid in (fine, coarse):  # heights come from the points either way
        assert solid.bounds[1][2] == pytest.approx(0.55, abs=0.01)


@pytest.mark.parametrize("points, kwargs, message", [
    (np.zeros((5, 3)), {}, "at least 20"),
    (np.full((50, 3), np.nan), {}, "finite"),
    (np.random.default_rng(0).random((50, 3)), {"voxel": 0.0}, "voxel"),
    (np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)], {}, "on the floor"),
])
def test_mesh_from_points_bad_input(points, kwargs, message):
    with pytest.raises(InputError, match=message):
        mesh_from_points(points, **kwargs)


def test_seat_blocks_complete_a_seat_seen_as_a_strip_and_leave_a_whole_one(rng):
    """A chair tucked under a table, its seat seen only as a 0.12 m strip before its back: the block under the
    seat's place fills the hidden front (a person sits on solid); the chair seen whole is left as it was."""
    from scenesit.affordance.repair import with_seat_blocks
    from scenesit.schema import Seat

    seat = Seat(id=0, object_id=0, kind="chair", center=np.array([0.0, -0.025, 0.45]),
                forward=np.array([0.0, -1.0, 0.0]), size=np.array([0.4, 0.35]), height=0.45, has_backrest=True)
    whole = mesh_from_points(_scanned_chair(rng))
    assert with_seat_blocks(whole, [seat]).volume == pytest.approx(whole.volume, rel=0.02)
    points = _scanned_chair(rng)
    strip = mesh_from_points(points[points[:, 1] > 0.03])          # the seat's front 0.2 m unseen
    completed = with_seat_blocks(strip, [seat])
    assert completed.is_watertight and completed.volume > strip.volume + 0.4 * 0.2 * 0.4
    front = completed.vertices[completed.vertices[:, 1] < -0.1]
    assert len(front) and np.max(front[:, 2]) == pytest.approx(0.44, abs=0.005)   # up to the seat, no higher
    assert with_seat_blocks(strip, []) is strip


def test_mesh_from_points_coarsens_a_sparse_scan_instead_of_leaving_ridges(rng):
    """A seat seen as scan lines 7 cm apart (3.5 cells of 2 cm): on 2 cm cells its solid is a row of ridges
    (gaps wider than the closing bridges); coarser cells, each measured, make it whole."""
    rows = [np.c_[rng.uniform(-0.22, 0.22, 60), np.full(60, y) + rng.normal(0, 0.002, 60),
                  0.42 + rng.normal(0, 0.002, 60)] for y in np.arange(-0.22, 0.221, 0.07)]
    seat = np.vstack(rows)
    box = 0.44 * 0.44 * 0.42
    ridged = mesh_from_points(seat, min_measured=0.0)   # 2 cm cells, whatever the density
    whole = mesh_from_points(seat)
    assert ridged.volume < 0.75 * box
    assert 0.95 * box < whole.volume < 1.3 * box and whole.is_watertight
    assert whole.bounds[1][2] == pytest.approx(0.42, abs=0.01)
