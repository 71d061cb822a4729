"""Hard generated rooms: plans with 6+ walls and doorways, touching furniture that never cuts
walls or other pieces, bar stools, sectionals, chairs under tables, reachable seats, truth
consistent with the mesh, the walking scanner, determinism."""
import subprocess
import sys

import numpy as np
import pytest

from scenesit.conventions import SEAT_KINDS, n_places
from scenesit.errors import InputError
from scenesit.schema import SeatsDocument
from scenesit.synth import PLAN_STYLES, draw_plan, generate_room, make_room, scan_room
from scenesit.synth import household as hh
from scenesit.synth.floorgrid import unreachable_seats

HARD_SEEDS = (0, 1, 2, 3, 4, 5, 6, 7)


@pytest.fixture(scope="module")
def hard_rooms():
    return [generate_room(seed, "hard") for seed in HARD_SEEDS]


def _manifold(mesh):
    import manifold3d

    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                                               tri_verts=np.asarray(mesh.faces, np.uint32)))


def _wall_planes(room) -> set:
    """Distinct vertical planes of the structure that face the free floor (interior wall faces)."""
    m = room.structure
    n = m.face_normals
    planes = set()
    for f in np.flatnonzero(np.abs(n[:, 2]) < 1e-6):
        c = m.triangles_center[f]
        if c[2] < 0.05 or not room.plan.free(c[:2] + 0.05 * n[f, :2])[0]:
            continue
        nx, ny = np.round(n[f, :2]).astype(int)
        planes.add((nx, ny, round(float(n[f, :2] @ c[:2]), 3)))
    return planes


def test_plans_have_many_walls_and_doorways(hard_rooms):
    styles = {r.plan.style for r in hard_rooms}
    assert styles & {"l_shape", "two_rooms", "flat"}, styles
    for room in hard_rooms:
        assert room.realism == "hard" and len(room.plan.doors) == max(len(room.plan.rooms) - 1, 0) or \
            room.plan.style == "l_shape"
        walls = _wall_planes(room)
        if room.plan.style != "single":
            assert len(walls) >= 6, f"seed {room.seed} ({room.plan.style}): {len(walls)} wall faces"
        for door in room.plan.doors:  # a doorway is open floor through the wall, about 0.85-1 m wide
            assert 0.85 <= max(door.size) <= 1.0
            assert room.plan.free(door.center[None])[0]


@pytest.mark.parametrize("style", PLAN_STYLES)
def test_every_plan_style_is_a_watertight_structure(style):
    from types import SimpleNamespace

    plan = draw_plan(np.random.default_rng(1), style)
    structure = plan.structure(2.5)
    assert structure.is_watertight and structure.bounds[0, 2] == pytest.approx(-0.1)
    np.testing.assert_allclose(plan.bounds.mean(axis=0), 0.0, atol=1e-9)
    walls = _wall_planes(SimpleNamespace(structure=structure, plan=plan))
    assert len(walls) >= {"single": 4, "l_shape": 6, "two_rooms": 6, "flat": 8}[style]
    assert len(plan.doors) == {"single": 0, "l_shape": 0, "two_rooms": 1, "flat": 2}[style]
    inside = np.array([r.center for r in plan.rooms])
    assert np.all(plan.free(inside, 0.5)) and not plan.free(plan.bounds[1:] + 0.05)[0]
    if style == "two_rooms":  # beside the interior wall, with the next room 0.2 m away behind it: not free
        a, b = plan.rooms
        door = plan.doors[0]
        y = door.hi[1] + 0.5 if door.hi[1] + 0.5 < a.hi[1] else door.lo[1] - 0.5
        assert not plan.free([[a.hi[0] - 0.05, y]], 0.2)[0] and plan.free([[a.hi[0] - 0.25, y]], 0.2)[0]
        assert plan.free([door.center], 0.2)[0]  # a doorway is walked through
    with pytest.raises(ValueError, match="style"):
        draw_plan(np.random.default_rng(0), "castle")


def test_furniture_touches_but_never_cuts_walls_or_pieces(hard_rooms):
    import open3d as o3d

    wall_gaps = []
    for room in hard_rooms:
        walls = _manifold(room.structure)
        solids = [_manifold(p.mesh) for p in room.pieces]
        bounds = [p.mesh.bounds for p in room.pieces]
        for i, a in enumerate(solids):
            assert (a ^ walls).volume() < 1e-9, f"seed {room.seed}: piece {i} cuts a wall or the floor"
            assert bounds[i][0, 2] >= -1e-9
            for j in range(i + 1, len(solids)):
                if np.all(bounds[i][0] < bounds[j][1]) and np.all(bounds[j][0] < bounds[i][1]):
                    assert (a ^ solids[j]).volume() < 1e-9, f"seed {room.seed}: pieces {i} and {j} intersect"
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor(np.asarray(room.structure.vertices, np.float32)),
                            o3d.core.Tensor(np.asarray(room.structure.faces, np.uint32)))
        for p in room.pieces:
            if any("against_wall" in s.tags for s in p.seats):
                verts = np.asarray(p.mesh.vertices, np.float32)
                verts = verts[verts[:, 2] > 0.05]  # off the floor: the distance to a wall
                wall_gaps.append(float(scene.compute_distance(o3d.core.Tensor(verts)).numpy().min()))
    assert wall_gaps and max(wall_gaps) < 0.006  # "against a wall" is within a few millimetres of it
    tags = {t for room in hard_rooms for s in room.seats for t in s.tags}
    assert {"in_corner", "against_wall", "touching", "under_table", "bar_stool", "under_counter", "cushion"} <= tags
    assert any(p.kind == "table" and p.style.startswith("side") for r in hard_rooms for p in r.pieces)


def test_seat_heights_match_ray_casts(hard_rooms, cast_down):
    for room in hard_rooms:
        furniture = [p.mesh for p in room.pieces if p.kind not in ("table", "counter")]
        for piece in room.pieces:
            for s in piece.seats:
                own = cast_down([piece.mesh], [s.center[:2]], s.center[2] + 0.05)[0]
                assert abs(own - s.height) < 0.01, f"seed {room.seed} seat of piece {piece.id} ({piece.style})"
                # from high above, nothing but a table or counter top is over the seat center
                top = cast_down(furniture, [s.center[:2]], 3.0)[0]
                assert abs(top - s.height) < 0.01, f"seed {room.seed}: something lies on seat of piece {piece.id}"
                assert s.kind in SEAT_KINDS and abs(s.center[2] - s.height) < 1e-9


def test_bar_stools_face_a_counter_at_bar_height(hard_rooms, cast_down):
    n = 0
    for room in hard_rooms:
        counters = [p for p in room.pieces if p.kind == "counter"]
        for s in (s for s in room.seats if "bar_stool" in s.tags):
            n += 1
            assert s.kind == "stool" and 0.65 <= s.height <= 0.85
            if "under_counter" not in s.tags:
                continue
            front = s.center[:2] + 0.12 * s.forward[:2]
            over = cast_down([c.mesh for c in counters], [front], 3.0)[0]
            assert 0.2 <= over - s.height <= 0.36, f"seed {room.seed}: counter {over:.2f} m over a {s.height:.2f} m stool"
    assert n >= 4


def test_chairs_pushed_under_tables(hard_rooms, cast_down):
    n = 0
    for room in hard_rooms:
        tables = [p for p in room.pieces if p.kind == "table"]
        for s in (s for s in room.seats if "under_table" in s.tags):
            n += 1
            front = s.center[:2] + s.forward[:2] * (s.size[1] / 2 - 0.04)
            top = cast_down([t.mesh for t in tables], [front], 3.0)[0]
            assert 0.15 <= top - s.height <= 0.45  # a table top over the front of the seat
    assert n >= 3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sectional_places(seed, cast_down):
    sofa = hh.make_sectional(np.random.default_rng(seed))
    forwards = {tuple(np.round(s.forward, 6)) for s in sofa.seats}
    assert forwards == {(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)}
    long = [s for s in sofa.seats if s.forward[0] > 0.5]
    short = [s for s in sofa.seats if s.forward[1] > 0.5]
    assert [("sectional_corner" in s.tags) for s in long] == [True] + [False] * (len(long) - 1)
    assert all("sectional" in s.tags for s in sofa.seats) and len(short) >= 1
    for part in (long, short):
        widths = [s.size[0] for s in part]
        assert len(part) == n_places(sum(widths)) and all(0.45 <= w <= 0.7 for w in widths)
    corner = long[0]
    assert min(np.linalg.norm(corner.center[:2] - s.center[:2]) for s in short) > 0.4  # the corner counts once
    hits = cast_down([sofa.mesh], [s.center[:2] for s in sofa.seats], 2.0)
    np.testing.assert_allclose(hits, [s.height for s in sofa.seats], atol=0.01)


def test_seats_reachable_and_truth_consistent(hard_rooms, tmp_path):
    for room in hard_rooms:
        assert unreachable_seats(room.pieces, room.plan) == [], f"seed {room.seed}"
        assert [p.id for p in room.pieces] == list(range(len(room.pieces)))
        seating = [p.id for p in room.pieces if p.seats]
        assert seating == list(range(len(seating)))  # seating pieces first
        assert all(not p.seats for p in room.pieces if p.kind in ("bed", "counter", "table", "shelf", "other"))
        doc = room.truth("scan.ply")
        doc.save(tmp_path / "truth.json")
        back = SeatsDocument.load(tmp_path / "truth.json")
        assert [s.tags for s in back.seats] == [s.tags for s in room.seats]
        assert [s.object_id for s in back.seats] == [s.object_id for s in room.seats]
    assert any(p.kind == "bed" for r in hard_rooms for p in r.pieces)
    assert sum(len(r.seats) for r in hard_rooms) >= 30


def test_deterministic_per_seed_and_easy_rooms_unchanged():
    a, b = generate_room(11, "hard"), generate_room(11, "hard")
    assert [p.style for p in a.pieces] == [p.style for p in b.pieces]
    for pa, pb in zip(a.pieces, b.pieces):
        np.testing.assert_array_equal(pa.mesh.vertices, pb.mesh.vertices)
    assert a.truth("s").dumps() == b.truth("s").dumps()
    sa = scan_room(a, np.random.default_rng(3), n_points=5_000)
    sb = scan_room(b, np.random.default_rng(3), n_points=5_000)
    np.testing.assert_array_equal(sa.points, sb.points)
    easy = generate_room(11)
    assert easy.realism == "easy" and easy.plan is None
    assert "tags" not in easy.truth("s").dumps()
    with pytest.raises(ValueError, match="realism"):
        generate_room(0, "medium")
    with pytest.raises(ValueError, match="n_seats"):
        generate_room(0, "hard", n_seats=3)


def test_walking_scan(hard_rooms):
    seen_only_from_side_or_back = 0
    for room in hard_rooms[:5]:
        scan = scan_room(room, np.random.default_rng(room.seed), n_points=50_000)
        v = scan.viewpoints
        assert len(v) >= 10 and scan.view_yaws.shape == (len(v),)
        assert np.all((v[:, 2] >= 1.2) & (v[:, 2] <= 1.7))
        assert np.all(room.plan.free(v[:, :2], 0.05))  # never in or at a wall (a doorway is passed close)
        steps = np.linalg.norm(np.diff(v[:, :2], axis=0), axis=1)
        assert steps.max() < 0.45  # one continuous walk
        for r in room.plan.rooms:  # through every room
            assert np.any(r.contains(v[:, :2])), f"seed {room.seed}: the walk misses the {r.name}"
        counts = np.bincount(scan.labels + 1, minlength=len(room.pieces) + 1)
        assert counts[0] < 0.97 * len(scan.labels)
        for s in room.seats:
            d = v[:, :2] - s.center[:2]
            dist = np.linalg.norm(d, axis=1)
            front = (d @ s.forward[:2]) > 0.7 * dist
            seen_only_from_side_or_back += int(not np.any(front & (dist < 3.0)))
    assert seen_only_from_side_or_back >= 1


def test_make_room_hard_folder(tmp_path):
    out = tmp_path / "hard"
    run = subprocess.run([sys.executable, "-m", "scenesit.cli", "make-room", "--seed", "5", "--realism", "hard",
                          "--points", "20000", "--out", str(out)], capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    readme = (out / "README.md").read_text()
    assert f"scenesit make-room --seed 5 --realism hard --points 20000 --out {out}" in readme
    assert "walking path" in readme
    truth = SeatsDocument.load(out / "truth.json")
    assert truth.seats and sum(o.points for o in truth.objects) > 0
    assert [s.tags for s in truth.seats] == [s.tags for s in generate_room(5, "hard").seats]
    again = make_room(5, tmp_path / "again", n_points=20_000, realism="hard")
    for name in ("scan.ply", "room.ply", "truth.json"):
        assert (out / name).read_bytes() == (again / name).read_bytes()
    with pytest.raises(InputError, match="realism"):
        make_room(5, tmp_path / "bad", n_points=20_000, realism="medium")
    assert not (tmp_path / "bad").exists()
