"""Touching objects split apart, high seats, L-shaped sofas, partially seen seats, real scans."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from scenesit.affordance import detect, match_seats
from scenesit.synth import make_chair, make_piece

_REAL = Path(__file__).resolve().parents[3] / "shared" / "realdata"


def _scan(meshes, make_world, make_floor, *, n=80_000, seed=3, keep=None):
    """Surface samples of the meshes plus a floor (4 x 4 m); ``keep(points) -> mask`` drops some."""
    mesh = trimesh.util.concatenate(list(meshes))
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    normals = mesh.face_normals[face]
    if keep is not None:
        mask = keep(pts)
        pts, normals = pts[mask], normals[mask]
    rng = np.random.default_rng(seed)
    floor = np.column_stack([rng.uniform(-2, 2, (30_000, 2)), np.zeros(30_000)])
    world = make_world(np.vstack([pts, floor]) + rng.normal(0.0, 0.002, (len(pts) + len(floor), 3)))
    world.normals = np.vstack([normals, np.tile([0.0, 0.0, 1.0], (len(floor), 1))])
    return world, len(pts)


def test_chair_pushed_against_a_table_is_split_and_found(make_world, make_floor):
    chair = make_chair("plain", np.random.default_rng(7))  # faces +X
    table = make_piece("table", np.random.default_rng(8))
    front = chair.mesh.bounds[1, 0]
    table = table.moved((front - table.mesh.bounds[0, 0] - 0.12, 0.0), 0.0)  # the seat runs under the top
    world, _ = _scan([chair.mesh, table.mesh], make_world, make_floor)
    detection = detect(world)
    result = match_seats(detection.seats, chair.seats, {o.id: chair.id for o in detection.objects})
    assert result.n_matched == 1, [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]
    assert len(detection.seats) == 1
    seat_obj = detection.seats[0].object_id
    table_xy = table.mesh.bounds[:, :2].mean(axis=0)
    assert np.linalg.norm(detection.objects[seat_obj].bbox_max[:2] - detection.objects[seat_obj].bbox_min[:2]) < 1.2
    assert any(o.kind == "table" and np.linalg.norm(0.5 * (o.bbox_min[:2] + o.bbox_max[:2]) - table_xy) < 0.3
               for o in detection.objects if o.id != seat_obj)


def test_bar_stool_at_075_is_a_seat(make_world, make_floor):
    stool = make_piece("stool", np.random.default_rng(2), style="stool_round", seat_height=0.75)
    world, _ = _scan([stool.mesh], make_world, make_floor)
    seats = detect(world).seats
    assert len(seats) == 1
    assert seats[0].kind == "stool" and abs(seats[0].height - 0.75) < 0.04
    assert np.linalg.norm(seats[0].center[:2] - stool.seats[0].center[:2]) < 0.05


def test_l_sectional_gives_places_along_both_arms(make_world, make_floor):
    rng = np.random.default_rng(5)
    long_arm = make_piece("sofa", rng, places=3, style="sofa_slab", seat_height=0.44)
    short_arm = make_piece("sofa", np.random.default_rng(6), places=2, style="sofa_slab", seat_height=0.44)
    depth = long_arm.mesh.bounds[1, 0] - long_arm.mesh.bounds[0, 0]
    width = long_arm.mesh.bounds[1, 1] - long_arm.mesh.bounds[0, 1]
    a = long_arm.moved((0.0, 0.0), 0.0)  # faces +X, along Y
    # The short arm faces +Y, its back end against the long arm's front at the -Y end.
    b = short_arm.moved((depth / 2 + (short_arm.mesh.bounds[1, 1] - short_arm.mesh.bounds[0, 1]) / 2,
                         -width / 2 + depth / 2), np.pi / 2)
    world, _ = _scan([a.mesh, b.mesh], make_world, make_floor, n=120_000)
    seats = detect(world).seats
    facing_x = [s for s in seats if s.forward @ np.array([1.0, 0.0, 0.0]) > 0.9]
    facing_y = [s for s in seats if s.forward @ np.array([0.0, 1.0, 0.0]) > 0.9]
    assert len(facing_x) >= 2 and len(facing_y) >= 1, [(s.center.round(2), s.forward.round(2)) for s in seats]


def test_partially_seen_seat_has_lower_confidence(make_world, make_floor):
    chair = make_chair("plain", np.random.default_rng(7))  # faces +X, back at -X
    seat = chair.seats[0]
    world_full, _ = _scan([chair.mesh], make_world, make_floor)
    full = detect(world_full).seats
    # Hide the seat top's front part (as a table top above it would): only a 12 cm strip stays.
    back_x = seat.center[0] - seat.size[1] / 2

    def keep(p):
        board = (p[:, 2] > seat.height - 0.10) & (p[:, 2] < seat.height + 0.03)  # top, underside, edges
        return ~(board & (p[:, 0] > back_x + 0.12))

    world_part, _ = _scan([chair.mesh], make_world, make_floor, keep=keep)
    part = detect(world_part).seats
    assert len(full) == 1 and len(part) == 1, [(s.center.round(2), s.confidence) for s in part]
    assert part[0].confidence < full[0].confidence - 0.2
    assert np.linalg.norm(part[0].center[:2] - seat.center[:2]) < 0.12
    assert part[0].forward @ seat.forward > 0.9


def _real_detect(path: Path):
    from scenesit.reconstruct import prepare

    return detect(prepare(path, up="z", units="m"))


@pytest.mark.skipif(not (_REAL / "scannet_scene0451_01" / "scene0451_01_labelled.npy").exists(),
                    reason="real scan scene0451_01 not present")
def test_real_scene0451_chairs_sofa_and_no_table_seat():
    from benchmarks.bench_realdata import score_scene0451

    scene = _REAL / "scannet_scene0451_01"
    seats = _real_detect(scene / "scene0451_01.ply").seats
    score = score_scene0451(seats, np.load(scene / "scene0451_01_labelled.npy"))
    found = [c for c, (d, _) in score["chairs"].items() if d <= 0.15]
    assert len(found) >= 3, score["chairs"]  # of the two chairs pushed under the table, one is guessed too far out
    assert score["sofa_places"] >= 2
    assert score["on_table"] == 0


@pytest.mark.skipif(not (_REAL / "scannet_crops").exists(), reason="real ScanNet crops not present")
@pytest.mark.parametrize("name, kind, min_seats", [
    ("scene0011_00_pruned.ply", "chair", 1),  # a bar chair, seat about 0.68 m
    ("scene0025_00_pruned.ply", "sofa", 2),
    ("scene0050_01_pruned.ply", "sofa", 2),
])
def test_real_crops(name, kind, min_seats):
    seats = _real_detect(_REAL / "scannet_crops" / name).seats
    assert len([s for s in seats if s.kind == kind]) >= min_seats, [(s.kind, s.center.round(2)) for s in seats]


def _box_points(lo, hi, rng, n):
    """(n, 3) points on the top face of an axis-aligned box and (n, 3) their up normals."""
    xy = rng.uniform(lo[:2], hi[:2], (n, 2))
    return np.column_stack([xy, np.full(n, hi[2])]), np.tile([0.0, 0.0, 1.0], (n, 1))


def _panel_points(x, y0, y1, z1, rng, n):
    """(n, 3) points of a vertical panel at x (from y0 to y1, floor to z1) and their normals."""
    pts = np.column_stack([np.full(n, x), rng.uniform(y0, y1, n), rng.uniform(0.0, z1, n)])
    return pts, np.tile([1.0, 0.0, 0.0], (n, 1))


def test_shelf_boards_seen_as_strips_stay_one_object():
    from scenesit.affordance.split import split_instance

    rng = np.random.default_rng(0)
    parts = [_panel_points(x, 0.0, 0.3, 1.3, rng, 3000) for x in (0.0, 0.8)]
    # The top board seen whole, the lower ones (hidden by the boards above) as front strips.
    parts.append(_box_points(np.array([0.0, 0.0, 0.0]), np.array([0.8, 0.3, 1.3]), rng, 3000))
    for z, depth in ((1.0, 0.12), (0.7, 0.1), (0.4, 0.08)):
        parts.append(_box_points(np.array([0.02, 0.0, 0.0]), np.array([0.78, depth, z]), rng, 1200))
    pts = np.vstack([p for p, _ in parts])
    normals = np.vstack([n for _, n in parts])
    assert len(np.unique(split_instance(pts, normals))) == 1


def test_barrel_chair_keeps_its_curved_back(make_world, make_floor):
    chair = make_chair("barrel", np.random.default_rng(4))  # faces +X
    world, _ = _scan([chair.mesh], make_world, make_floor)
    seats = detect(world).seats
    assert len(seats) == 1 and seats[0].has_backrest, [(s.kind, s.center.round(2)) for s in seats]
    assert float(seats[0].forward @ chair.seats[0].forward) > np.cos(np.radians(20))


def test_bar_stool_faces_the_counter_it_stands_at(make_world, make_floor):
    stool = make_piece("stool", np.random.default_rng(2), style="stool_round", seat_height=0.72)
    x0 = stool.mesh.bounds[0, 0] + 0.05  # the counter's overhang reaches over the stool's edge
    counter = trimesh.creation.box(extents=(0.6, 1.6, 1.0))
    counter.apply_translation((x0 - 0.3, 0.0, 0.5))
    world, _ = _scan([stool.mesh, counter], make_world, make_floor)
    seats = detect(world).seats
    assert len(seats) == 1 and seats[0].kind == "stool", [(s.kind, s.center.round(2)) for s in seats]
    assert seats[0].forward @ np.array([-1.0, 0.0, 0.0]) > np.cos(np.radians(10)), seats[0].forward


def _bar_group(seed: int, n_stools: int = 3):
    """Meshes of a breakfast bar (counter with a 0.3 m overhang, front along +X) and bar stools
    pushed under it, facing it, as ``scenesit.synth.hard`` lays them out; and the stools."""
    from scenesit.synth import household

    rng = np.random.default_rng(seed)
    seat_h, overhang, spacing = 0.72, 0.3, 0.56
    counter = household.make_counter(rng, n_stools * spacing + 0.3, height=seat_h + 0.27, overhang=overhang)
    front = counter.footprint[1, 0] - overhang
    stools = []
    for i, along in enumerate((np.arange(n_stools) - (n_stools - 1) / 2) * spacing):
        stool = household.make_bar_stool(rng, seat_height=seat_h, backrest=False)
        r = stool.mesh.extents[1] / 2
        stools.append(stool.moved((front + r + 0.04, along), np.pi))  # faces the counter (-X)
    return [counter.mesh] + [s.mesh for s in stools], stools


def _stool_seats_each_alone(detection, stools):
    """The detected stool seats, asserting one per stool, each on an object of the stool alone (not the
    stool and the counter it touches)."""
    stool_seats = [s for s in detection.seats if s.kind == "stool"]
    assert len(stool_seats) == len(stools), [(s.kind, s.center.round(2)) for s in detection.seats]
    for seat in stool_seats:
        obj = detection.objects[seat.object_id]
        assert np.all(obj.bbox_max[:2] - obj.bbox_min[:2] < 0.6), (obj.bbox_min, obj.bbox_max)
    return stool_seats


def test_bar_stools_under_a_counter_overhang_are_split_off_and_found(make_world, make_floor):
    meshes, stools = _bar_group(3)
    world, n = _scan(meshes, make_world, make_floor, n=120_000)
    detection = detect(world)
    for seat in _stool_seats_each_alone(detection, stools):
        assert seat.forward @ np.array([-1.0, 0.0, 0.0]) > np.cos(np.radians(15))
        assert min(np.linalg.norm(seat.center - t.seats[0].center) for t in stools) < 0.05


@pytest.mark.parametrize("seed", [1, 3])
def test_sectional_places_run_along_both_straight_parts(seed, make_world, make_floor):
    from scenesit.synth import household

    sofa = household.make_sectional(np.random.default_rng(seed))
    world, _ = _scan([sofa.mesh], make_world, make_floor, n=120_000)
    detection = detect(world)
    result = match_seats(detection.seats, sofa.seats, {o.id: sofa.id for o in detection.objects})
    # Every place but perhaps the corner one (which straight part it belongs to is a convention).
    assert result.n_matched >= len(sofa.seats) - 1, \
        ([(s.center.round(2), s.forward.round(2)) for s in detection.seats], [s.center.round(2) for s in sofa.seats])
    assert len(detection.seats) <= len(sofa.seats) + 1


def test_side_table_with_a_cup_on_it_is_no_seat(make_world, make_floor):
    from scenesit.synth import household

    rng = np.random.default_rng(4)
    table = household.make_side_table(rng)  # seat-sized, 0.50-0.65 m high, legs: a stool's shape
    top = table.mesh.bounds[1, 2]
    cup = household.make_clutter("cup", rng, z0=top + 0.002).moved((0.06, -0.05), 0.0)
    world, _ = _scan([table.mesh, cup.mesh], make_world, make_floor)
    assert detect(world).seats == []
    bare, _ = _scan([table.mesh], make_world, make_floor)  # nothing on it: it could be a stool
    assert len(detect(bare).seats) == 1


def test_backless_bench_faces_the_table_it_stands_at(make_world, make_floor):
    from scenesit.synth import household

    bench = make_piece("bench", np.random.default_rng(3))  # long axis along Y
    table = household.make_dining_table(np.random.default_rng(4), length=1.6, width=0.8)
    table = table.moved((bench.mesh.bounds[1, 0] + 0.3, 0.0), np.pi / 2)  # its top reaches over the bench's edge
    # The floor's centre (the room's) lies behind the bench, away from the table.
    mesh = trimesh.util.concatenate([bench.mesh, table.mesh, make_floor((-1.5, 0.0), (5.0, 4.0))])
    seats = detect(make_world(mesh.vertices, faces=mesh.faces)).seats
    assert len(seats) == len(bench.seats) >= 2, [(s.kind, s.center.round(2)) for s in seats]
    assert all(s.forward @ np.array([1.0, 0.0, 0.0]) > np.cos(np.radians(10)) for s in seats)


def test_sofa_with_a_side_table_against_its_arm_keeps_its_places(make_world, make_floor):
    from scenesit.synth import household

    sofa = make_piece("sofa", np.random.default_rng(6), places=2)  # faces +X, along Y
    table = household.make_side_table(np.random.default_rng(1))
    lo, hi = sofa.footprint
    table = table.moved((lo[0] - table.footprint[0, 0] + 0.002, hi[1] - table.footprint[0, 1] + 0.002), 0.0)
    world, _ = _scan([sofa.mesh, table.mesh], make_world, make_floor, n=100_000)
    detection = detect(world)
    result = match_seats(detection.seats, sofa.seats, {o.id: sofa.id for o in detection.objects})
    on_sofa = [s for s in detection.seats if s.kind == "sofa"]
    assert result.n_matched == 2 == len(on_sofa), \
        [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]
    sofa_obj = detection.objects[on_sofa[0].object_id]
    assert sofa_obj.bbox_max[1] < hi[1] + 0.1  # the side table is an object of its own


def test_two_hidden_seats_side_by_side_give_two_guessed_seats(make_world, make_floor):
    chair = make_chair("plain", np.random.default_rng(7))  # faces +X, back at -X
    seat = chair.seats[0]
    width = chair.mesh.extents[1]
    chairs = [chair.moved((0.0, y), 0.0) for y in (-width / 2 - 0.001, width / 2 + 0.001)]  # touching
    back_x = seat.center[0] - seat.size[1] / 2

    def keep(p):  # both seat tops hidden but for a 12 cm strip along their backs (a table over them)
        board = (p[:, 2] > seat.height - 0.10) & (p[:, 2] < seat.height + 0.03)
        return ~(board & (p[:, 0] > back_x + 0.12))

    world, _ = _scan([c.mesh for c in chairs], make_world, make_floor, n=100_000, keep=keep)
    seats = detect(world).seats
    assert len(seats) == 2, [(s.center.round(2), s.confidence) for s in seats]
    for c in chairs:
        assert min(np.linalg.norm(s.center[:2] - c.seats[0].center[:2]) for s in seats) < 0.12


def test_low_stool_tucked_under_a_table_faces_it(make_world, make_floor):
    from scenesit.synth import household

    stool = make_piece("stool", np.random.default_rng(2), style="stool_square", seat_height=0.46)
    table = household.make_dining_table(np.random.default_rng(4), length=1.4, width=0.8)
    # The table's top reaches 0.1 m over the stool (a chair pushed in whose back was not seen).
    table = table.moved((stool.mesh.bounds[1, 0] - 0.1 + 0.4, 0.0), np.pi / 2)
    mesh = trimesh.util.concatenate([stool.mesh, table.mesh, make_floor((-1.5, 0.0), (5.0, 4.0))])
    seats = detect(make_world(mesh.vertices, faces=mesh.faces)).seats
    assert len(seats) == 1 and seats[0].kind == "stool", [(s.kind, s.center.round(2)) for s in seats]
    assert seats[0].forward @ np.array([1.0, 0.0, 0.0]) > np.cos(np.radians(10)), seats[0].forward


def test_ragged_seat_with_a_straight_back_faces_square_to_it(make_world, make_floor):
    chair = make_chair("plain", np.random.default_rng(7))  # faces +X, back at -X
    seat = chair.seats[0]
    c = seat.center

    def keep(p):  # the seat top seen as a ragged triangle (a table's edge and a cushion hid the rest)
        board = (p[:, 2] > seat.height - 0.10) & (p[:, 2] < seat.height + 0.03)
        hidden = (p[:, 0] - c[0]) + 1.4 * (p[:, 1] - c[1]) > -0.02
        return ~(board & hidden)

    world, _ = _scan([chair.mesh], make_world, make_floor, keep=keep)
    seats = detect(world).seats
    assert len(seats) == 1, [(s.center.round(2), s.forward.round(2)) for s in seats]
    assert seats[0].forward @ seat.forward > np.cos(np.radians(10)), seats[0].forward


def test_long_shallow_board_before_a_back_panel_is_no_sofa(make_world, make_floor):
    board = trimesh.creation.box(extents=(0.28, 1.1, 0.02))
    board.apply_translation((0.0, 0.0, 0.41))
    panel = trimesh.creation.box(extents=(0.02, 1.1, 1.15))
    panel.apply_translation((-0.15, 0.0, 0.575))
    sides = [trimesh.creation.box(extents=(0.3, 0.02, 0.42)) for _ in range(2)]
    for side, y in zip(sides, (-0.56, 0.56)):
        side.apply_translation((0.0, y, 0.21))
    world, _ = _scan([board, panel, *sides], make_world, make_floor)
    assert [s for s in detect(world).seats if s.kind == "sofa"] == []


def test_lowest_board_between_a_shelfs_tall_side_panels_is_no_seat(make_world, make_floor):
    """A shelf whose upper boards and panel tops went unseen: a board at seat height with a back
    panel and side panels rising 0.75 m above it is no chair (no armrest rises that high)."""
    board = trimesh.creation.box(extents=(0.4, 0.8, 0.02))
    board.apply_translation((0.0, 0.0, 0.46))
    panel = trimesh.creation.box(extents=(0.02, 0.84, 1.25))
    panel.apply_translation((-0.21, 0.0, 0.625))

    def sides(height):
        out = [trimesh.creation.box(extents=(0.42, 0.02, height)) for _ in range(2)]
        for side, y in zip(out, (-0.41, 0.41)):
            side.apply_translation((0.0, y, height / 2))
        return out

    def unseen_tops(p):
        return p[:, 2] < 1.22

    world, _ = _scan([board, panel, *sides(1.25)], make_world, make_floor, keep=unseen_tops)
    assert detect(world).seats == []
    # The same board between armrests (0.2 m above it) is a seat.
    world, _ = _scan([board, panel, *sides(0.66)], make_world, make_floor, keep=unseen_tops)
    assert len(detect(world).seats) == 1


@pytest.mark.parametrize("seed", [5, 8])
def test_sectional_against_walls_faces_into_its_l(seed, make_world, make_floor):
    """Backs against two walls (their outer faces unseen): every part faces into the L, also
    a one-place part whose arm at its end rises beside it."""
    from scenesit.synth import household

    sofa = household.make_sectional(np.random.default_rng(seed))
    lo = sofa.mesh.bounds[0]
    world, _ = _scan([sofa.mesh], make_world, make_floor, n=120_000,
                     keep=lambda p: (p[:, 0] > lo[0] + 0.01) & (p[:, 1] > lo[1] + 0.01))
    detection = detect(world)
    result = match_seats(detection.seats, sofa.seats, {o.id: sofa.id for o in detection.objects})
    assert result.n_matched == len(sofa.seats), [(s.center.round(2), s.forward.round(2)) for s in detection.seats]


def test_back_top_widened_by_a_cushion_stays_with_its_seat():
    """A sofa's seat (0.6 m deep) and, behind it, its back whose top a cushion lying on it
    widens to 0.38 m (long and narrow still), with a side table against the seat's end: the
    split gives two objects, the sofa (seat and back) and the table, not a third for the back."""
    from scenesit.affordance.split import split_instance

    rng = np.random.default_rng(0)

    def slab(lo, hi, n, normal):
        return rng.uniform(lo, hi, (n, 3)), np.tile(normal, (n, 1))

    up, front = [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]
    parts = [slab([0.0, 0.0, 0.44], [0.6, 2.0, 0.45], 6000, up),  # the seat
             slab([-0.38, 0.0, 0.84], [0.0, 2.0, 0.85], 4000, up),  # the back's top with the cushion on it
             slab([0.0, 0.0, 0.45], [0.01, 2.0, 0.84], 4000, front),  # the back's front face
             slab([0.0, 2.0, 0.54], [0.5, 2.5, 0.55], 2500, up),  # the side table's top ...
             slab([0.0, 2.0, 0.05], [0.5, 2.01, 0.54], 1500, [0.0, 1.0, 0.0])]  # ... and its face against the seat
    pts = np.vstack([p for p, _ in parts])
    labels = split_instance(pts, np.vstack([n for _, n in parts]))
    seat, back_top, table_top = labels[:6000], labels[6000:10_000], labels[14_000:16_500]
    assert len(np.unique(labels)) == 2
    assert np.all(seat == seat[0]) and np.all(back_top == seat[0]) and np.all(table_top != seat[0])


def test_side_table_with_a_lamp_at_its_edge_is_no_chair(make_world, make_floor):
    """A lamp (0.14 m wide) at the back edge of a 0.5 m side table rises like a backrest but
    spans a quarter of the top's width: no backrest, and the lamp stands on the top: no seat."""
    top = trimesh.creation.box(extents=(0.5, 0.5, 0.03))
    top.apply_translation((0.0, 0.0, 0.535))
    legs = [trimesh.creation.box(extents=(0.04, 0.04, 0.52)) for _ in range(4)]
    for leg, (sx, sy) in zip(legs, [(-1, -1), (-1, 1), (1, -1), (1, 1)]):
        leg.apply_translation((0.22 * sx, 0.22 * sy, 0.26))
    lamp = trimesh.creation.cylinder(radius=0.07, height=0.45)
    lamp.apply_translation((-0.2, 0.0, 0.55 + 0.225))
    world, _ = _scan([top, *legs, lamp], make_world, make_floor)
    assert detect(world).seats == []


def test_counter_front_cut_off_its_top_by_the_overhangs_shadow_stays_with_the_counter(make_world, make_floor):
    # Under a bar's overhang a walking scanner sees neither the underside nor the cabinet front's
    # top band: the front reaches the top only through the stools pushed under it.
    meshes, stools = _bar_group(4)
    top = meshes[0].bounds[1, 2]
    world, _ = _scan(meshes, make_world, make_floor, n=120_000,
                     keep=lambda p: ~((p[:, 2] > top - 0.16) & (p[:, 2] < top - 0.045)))
    detection = detect(world)
    _stool_seats_each_alone(detection, stools)
    counter = [o for o in detection.objects if o.bbox_max[2] > top - 0.03]
    assert len(counter) == 1 and counter[0].bbox_min[2] < 0.2, [(o.kind, o.bbox_min, o.bbox_max) for o in counter]


def test_cushion_on_the_backrest_beside_an_arm_leaves_the_places_where_they_are(make_world, make_floor):
    from scenesit.synth import household

    sofa = make_piece("sofa", np.random.default_rng(4), places=3, style="sofa_slab")  # faces +X, along Y
    end = sofa.seats[int(np.argmax([s.center[1] for s in sofa.seats]))]  # the place at the +Y arm
    cushion = household.make_clutter("cushion", np.random.default_rng(5), z0=end.height + 0.002)
    t = cushion.mesh.extents[0]
    cushion = cushion.moved((end.center[0] - end.size[1] / 2 + t / 2 + 0.004, end.center[1] + 0.05), 0.0)
    world, _ = _scan([sofa.mesh, cushion.mesh], make_world, make_floor, n=100_000)
    detection = detect(world)
    result = match_seats(detection.seats, sofa.seats, {o.id: sofa.id for o in detection.objects},
                         max_center_m=0.05)
    assert result.n_matched == 3, [(s.kind, s.center.round(2), s.size.round(2)) for s in detection.seats]


def test_two_chairs_at_a_tables_corner_seats_touching_corner_to_corner_are_two_chairs(make_world, make_floor):
    """Their seats make one flat patch joined through a neck; it is cut there (``split._split_necks``)."""
    a = make_chair("plain", np.random.default_rng(3))                                 # faces +X
    b = make_chair("plain", np.random.default_rng(3)).moved((0.0, 0.0), np.pi / 2)   # the same chair, facing +Y
    sa, sb = a.seats[0], b.seats[0]
    w, d = sb.size
    # b's seat corner (-x, +y) onto a's seat corner (+x, -y)
    corner_a = sa.center[:2] + [0.5 * sa.size[1], -0.5 * sa.size[0]]
    b = b.moved(corner_a - (sb.center[:2] + [-0.5 * w, 0.5 * d]) + [-0.01, 0.01], 0.0, piece_id=1)
    world, _ = _scan([a.mesh, b.mesh], make_world, make_floor, n=100_000)
    detection = detect(world)
    found = [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]
    assert len(detection.seats) == 2 and all(s.kind == "chair" for s in detection.seats), found
    for truth in (sa, b.seats[0]):
        best = min(detection.seats, key=lambda s: np.linalg.norm(s.center - truth.center))
        assert np.linalg.norm(best.center - truth.center) < 0.1, found
        assert best.forward @ truth.forward > np.cos(np.radians(15)), found
    assert len({s.object_id for s in detection.seats}) == 2


def _hard_room_detection(seed: int):
    """(room, detection, object id -> piece id) of hard dev room ``seed`` scanned as the benchmark does."""
    from benchmarks.bench_seats import _world
    from scenesit.affordance import object_labels
    from scenesit.synth import generate_room, scan_room

    room = generate_room(seed, "hard")
    scan = scan_room(room, np.random.default_rng([seed, 1]), n_points=200_000)
    detection = detect(_world(scan.points))
    return room, detection, object_labels({s.id: s.point_indices for s in detection.segments}, scan.labels)


def test_two_chairs_at_a_tables_corner_seen_sparsely_are_two_chairs():
    """Hard dev room 534: two chairs at a table's corner, 2 cm apart, their seats seen by few points (holes
    in their flat voxels) make one seed; ``split._split_necks`` fills its holes before it opens it, so
    the neck between them is found and each chair is found on its own (they were one "bench")."""
    room, detection, labels = _hard_room_detection(534)
    chairs = [t for t in room.seats if t.object_id in (3, 4)]
    result = match_seats(detection.seats, chairs, labels)
    assert result.n_matched == 2, [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]


def test_sectional_against_an_interior_wall_seen_from_both_sides_is_found():
    """Hard dev room 537: a sectional stands against a 0.1 m interior wall whose two faces were seen over
    different stretches; the wall patches keep to one face each (``segment._refit_face``), so the wall
    goes and the sectional is an object of its own with all its places (it was one "shelf" with the wall)."""
    room, detection, labels = _hard_room_detection(537)
    sofa = [t for t in room.seats if t.object_id == 0]
    result = match_seats(detection.seats, sofa, labels)
    assert len(sofa) == 5 and result.n_matched == 5, \
        [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]


def test_side_table_against_a_sofas_arm_with_a_book_on_it_is_no_seat(make_world, make_floor):
    """A book lies too low to tell a side table from a stool; standing against a sofa's arm, higher than
    its seat, it is the sofa's side table (``seats._side_table``), whichever object its top joined."""
    from scenesit.synth import household

    sofa = make_piece("sofa", np.random.default_rng(6), places=2)  # faces +X, along Y
    table = household.make_side_table(np.random.default_rng(1))
    lo, hi = sofa.footprint
    table = table.moved((lo[0] - table.footprint[0, 0] + 0.002, hi[1] - table.footprint[0, 1] + 0.03), 0.0)
    top = table.mesh.bounds[1, 2]
    book = household.make_clutter("book", np.random.default_rng(2), z0=top + 0.002)
    book = book.moved(table.mesh.bounds.mean(axis=0)[:2], 0.0)
    world, _ = _scan([sofa.mesh, table.mesh, book.mesh], make_world, make_floor, n=100_000)
    detection = detect(world)
    found = [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]
    result = match_seats(detection.seats, sofa.seats, {o.id: sofa.id for o in detection.objects})
    assert result.n_matched == 2 == len(detection.seats), found


def test_bar_stool_with_a_low_back_seen_as_a_strip_faces_its_counter():
    """Hard dev room 539: a bar stool with a low back at a counter shows only a strip of its seat (0.2 m
    deep); a high strip with a back behind it is a seat guessed 0.3 m deep (``SurfaceParams.high_partial``),
    facing the counter's edge square to it (the back seen over a strip gave it 23 degrees off)."""
    room, detection, labels = _hard_room_detection(539)
    stool = [t for t in room.seats if t.object_id == 5]
    assert "bar_stool" in stool[0].tags
    result = match_seats(detection.seats, stool, labels)
    assert result.n_matched == 1, [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]


def test_high_backed_chair_pushed_under_a_table_is_guessed_from_its_back():
    """Hard dev room 539: a high-backed slatted chair (back to 1.16 m) pushed under a table shows only its
    back; the back-only guess takes backs up to 1.25 m (``HiddenSeatParams.top``), and a guess where a
    seat was found already is dropped (the back of a chair split off its seat's object)."""
    room, detection, labels = _hard_room_detection(539)
    chair = [t for t in room.seats if t.object_id == 7]
    result = match_seats(detection.seats, chair, labels)
    assert result.n_matched == 1, [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]
    centers = np.array([s.center[:2] for s in detection.seats])
    gaps = np.linalg.norm(centers[:, None] - centers[None], axis=-1) + 9 * np.eye(len(centers))
    assert gaps.min() > 0.3  # no seat twice


def test_object_frame_from_upright_faces():
    """``surfaces._object_axes``: a box-built chair turned 23 degrees has its frame at 23 (mod 90) from its
    upright faces' normals; a round stool's upright faces point every way: no frame."""
    from scenesit.affordance.surfaces import SurfaceParams, _object_axes

    for style, yaw, expect in (("plain", 23.0, 23.0), ("stool_round", 0.0, None)):
        piece = make_chair(style, np.random.default_rng(3)).moved((0.0, 0.0), np.radians(yaw))
        pts, face = trimesh.sample.sample_surface(piece.mesh, 20_000, seed=1)
        frame = _object_axes(piece.mesh.face_normals[face], SurfaceParams())
        if expect is None:
            assert frame is None
            continue
        angle = np.degrees(np.arctan2(frame[0, 1], frame[0, 0]))
        assert abs((angle - expect + 45.0) % 90.0 - 45.0) < 1.0, angle
        assert np.allclose(frame @ frame.T, np.eye(2))


def test_sectional_seen_from_one_path_is_cut_in_its_own_frame():
    """Hard dev room 557: the sectional's chaise is seen only as a 0.2 m stub past the long part's front, so
    the seat patch's minimum-area rectangle ran 8 degrees across it and every place faced 8 degrees off and
    lay 17 cm too far forward. The patch takes its object's frame (``surfaces._snaps``), the front edge is
    where most of the width ends, and the backrest's face where most of the width has it (cushions lean on
    part of it): the long part's four places are found."""
    room, detection, labels = _hard_room_detection(557)
    long_part = [t for t in room.seats if t.object_id == 0 and t.forward[1] < -0.9]
    assert len(long_part) == 4
    result = match_seats(detection.seats, long_part, labels)
    assert result.n_matched == 4, [(s.kind, s.center.round(2), s.forward.round(2)) for s in detection.seats]


def test_a_partly_seen_corner_sofa_place_faces_along_the_sofas_frame():
    """Hard room 519 (a dev seed): a sofa in a corner, a cushion on one place, seen from one walking path. Its
    uncushioned place, seen as a ragged patch between its back and the arm against the wall, faced 35 degrees
    off (the opening of its raised points); box-built furniture's backs stand along its upright faces, so the
    place faces along one of them and is found."""
    from scenesit.affordance import object_labels
    from scenesit.synth import generate_room, scan_room

    room = generate_room(519, "hard")
    scan = scan_room(room, np.random.default_rng([519, 1]), n_points=200_000)
    from scenesit.reconstruct import WorldScan
    world = WorldScan(points=scan.points, colors=None, normals=None, faces=None, input_to_world=np.eye(4),
                      up_input=np.array([0.0, 0.0, 1.0]), scale=1.0, floor_inlier_fraction=0.0)
    detection = detect(world)
    labels = object_labels({s.id: s.point_indices for s in detection.segments}, scan.labels)
    sofa = [t for t in room.seats if t.object_id == 0]
    assert len(sofa) == 2 and all(t.kind == "sofa" for t in sofa)
    on_sofa = [s for s in detection.seats if labels.get(s.object_id) == 0]
    plain = [t for t in sofa if "cushion" not in t.tags]
    assert len(plain) == 1 and match_seats(on_sofa, plain, labels).n_matched == 1
    found = min(on_sofa, key=lambda s: np.linalg.norm(s.center - plain[0].center))
    assert min(abs(found.forward[0]), abs(found.forward[1])) < 0.02   # within 1 degree of the walls (x and y)
