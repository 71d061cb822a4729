"""Procedural rooms: sizes, seat counts, no intersections, free approach, truth document."""
import json

import numpy as np
import pytest

from scenesit.schema import SeatsDocument
from scenesit.synth import LayoutParams, generate_room


def _manifold(mesh):
    import manifold3d

    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                                               tri_verts=np.asarray(mesh.faces, np.uint32)))


def test_sizes_and_seat_counts(rooms):
    lo, hi = LayoutParams().size_range
    for room in rooms:
        assert np.all((room.size >= lo) & (room.size <= hi))
        seating = [p for p in room.pieces if p.seats]
        assert 1 <= len(seating) <= 6
        assert [p.id for p in room.pieces] == list(range(len(room.pieces)))
        assert all(p.kind in ("chair", "stool", "sofa", "bench") for p in seating)
        assert all(p.kind in ("table", "shelf") for p in room.pieces if not p.seats)
        assert [s.id for s in room.seats] == list(range(len(room.seats)))
        assert all(0.38 <= s.height <= 0.55 for s in room.seats)
    kinds = {p.kind for room in rooms for p in room.pieces}
    assert kinds == {"chair", "stool", "sofa", "bench", "table", "shelf"}


@pytest.mark.parametrize("n", [1, 4, 6])
def test_n_seats_is_the_number_of_seating_objects(n):
    room = generate_room(100 + n, n_seats=n)
    assert len([p for p in room.pieces if p.seats]) == n


def test_bad_arguments():
    with pytest.raises(ValueError, match="n_seats"):
        generate_room(0, n_seats=7)
    with pytest.raises(ValueError, match="seed"):
        generate_room(-1)


def test_furniture_does_not_intersect_furniture_or_walls(rooms):
    for room in rooms:
        solids = [_manifold(p.mesh) for p in room.pieces]
        walls = _manifold(room.structure)
        for i, a in enumerate(solids):
            assert a.volume() > 0
            assert (a ^ walls).volume() < 1e-9, f"seed {room.seed}: piece {i} cuts a wall or the floor"
            for j in range(i + 1, len(solids)):
                assert (a ^ solids[j]).volume() < 1e-9, f"seed {room.seed}: pieces {i} and {j} intersect"
            lo, hi = room.pieces[i].mesh.bounds
            assert np.all(np.abs(lo[:2]) < room.size / 2) and np.all(np.abs(hi[:2]) < room.size / 2)
            assert lo[2] >= -1e-9


def test_seat_centers_on_top_surfaces(rooms, cast_down):
    for room in rooms:
        for piece in room.pieces:
            for s in piece.seats:
                hit = cast_down([piece.mesh], [s.center[:2]], s.center[2] + 0.05)[0]
                assert abs(hit - s.center[2]) < 0.01, f"seed {room.seed} seat of piece {piece.id}"
                assert s.forward[2] == 0.0 and np.linalg.norm(s.forward) == pytest.approx(1.0)


def test_free_approach_in_front_of_every_seat(rooms, cast_down):
    """Nothing stands in the 0.8 m strip in front of a place (checked by rays from above)."""
    u, v = np.meshgrid(np.linspace(-0.45, 0.45, 7), np.linspace(0.02, 0.8, 9))
    for room in rooms:
        for piece in room.pieces:
            others = [p.mesh for p in room.pieces if p.id != piece.id]
            for s in piece.seats:
                f = s.forward[:2]
                side = np.array([-f[1], f[0]])
                xy = (s.center[:2] + f * s.size[1] / 2 + np.outer(v.ravel(), f)
                      + np.outer(u.ravel() * s.size[0] * 0.98, side) / 0.9)
                assert np.all(np.abs(xy) < room.size / 2), f"seed {room.seed}: approach leaves the room"
                if others:
                    assert np.all(np.isinf(cast_down(others, xy, 3.0))), f"seed {room.seed}: approach blocked"


def test_backless_seats_face_the_room_center(rooms):
    n_checked = 0
    for room in rooms:
        for piece in room.pieces:
            if piece.kind not in ("stool", "bench"):
                continue
            center = piece.mesh.bounds.mean(axis=0)[:2]
            assert np.linalg.norm(center) >= 1.0
            for s in piece.seats:
                to_center = -s.center[:2] / np.linalg.norm(s.center[:2])
                if piece.kind == "stool":
                    np.testing.assert_allclose(s.forward[:2], to_center, atol=1e-9)
                else:
                    assert np.dot(s.forward[:2], -center) > 0
                n_checked += 1
    assert n_checked > 0


def test_truth_document(room, tmp_path):
    labels = np.array([-1, 0, 0, 1, len(room.pieces) - 1])
    doc = room.truth("scan.ply", labels=labels)
    assert len(doc.seats) == len(room.seats) and len(doc.objects) == len(room.pieces)
    np.testing.assert_array_equal(doc.input_to_world, np.eye(4))
    assert [o.points for o in doc.objects[:2]] == [2, 1] and doc.objects[-1].points == 1
    for o, p in zip(doc.objects, room.pieces):
        assert o.id == p.id and o.kind == p.kind
        np.testing.assert_allclose(o.bbox_min, p.mesh.bounds[0])
    doc.save(tmp_path / "truth.json")
    back = SeatsDocument.load(tmp_path / "truth.json")
    for a, b in zip(back.seats, doc.seats):
        np.testing.assert_allclose(a.center_input, b.center, atol=1e-5)
        assert a.object_id == b.object_id and a.kind == b.kind
    assert json.loads((tmp_path / "truth.json").read_text())["input"] == "scan.ply"


def test_room_mesh_has_vertex_colors(room):
    mesh = room.mesh()
    assert mesh.visual.kind == "vertex"
    assert len(mesh.visual.vertex_colors) == len(mesh.vertices)
    structure = mesh.visual.vertex_colors[:len(room.structure.vertices), :3]
    on_floor = room.structure.vertices[:, 2] == 0.0
    assert on_floor.any() and np.all(structure[on_floor] == room.floor_color)
    assert np.all(structure[room.structure.vertices[:, 2] > 1.0] == room.wall_color)


def test_deterministic_for_a_seed():
    a, b = generate_room(9), generate_room(9)
    assert [p.style for p in a.pieces] == [p.style for p in b.pieces]
    for pa, pb in zip(a.pieces, b.pieces):
        np.testing.assert_array_equal(pa.mesh.vertices, pb.mesh.vertices)
    assert [p.style for p in generate_room(10).pieces] != [p.style for p in a.pieces] or \
        not np.allclose(generate_room(10).size, a.size)
