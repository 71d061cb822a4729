"""A chair pushed under a table, only its back seen, gives a guessed chair facing the table."""
from __future__ import annotations

import numpy as np
import trimesh

from scenesit.affordance import detect
from scenesit.affordance.hidden import seat_behind_back
from scenesit.affordance.surfaces import Surface
from scenesit.synth import household


def _world(meshes, make_world, make_floor, n=60_000):
    mesh = trimesh.util.concatenate(list(meshes) + [make_floor((0.0, 0.0), (5.0, 4.0))])
    return make_world(mesh.vertices, faces=mesh.faces)


def _back_plate(x: float) -> trimesh.Trimesh:
    """A chair's back seen above a table's edge: 0.45 m wide, 4 cm thick, 0.62-0.95 m high, at ``x``."""
    plate = trimesh.creation.box(extents=(0.04, 0.45, 0.33))
    plate.apply_translation((x, 0.0, 0.785))
    return plate


def test_back_at_a_table_edge_gives_a_guessed_chair_facing_the_table(make_world, make_floor):
    table = household.make_dining_table(np.random.default_rng(4), length=1.4, width=0.8)  # along X
    edge = table.mesh.bounds[1, 0]
    top = table.mesh.bounds[1, 2]
    detection = detect(_world([table.mesh, _back_plate(edge + 0.03)], make_world, make_floor))
    assert len(detection.seats) == 1, [(s.kind, s.center.round(2)) for s in detection.seats]
    seat = detection.seats[0]
    assert seat.kind == "chair" and seat.has_backrest and seat.confidence < 0.35
    assert seat.forward @ np.array([-1.0, 0.0, 0.0]) > 0.99  # toward the table
    assert abs(seat.center[0] - (edge + 0.03 - 0.22)) < 0.03 and abs(seat.center[1]) < 0.03
    assert 0.40 <= seat.height <= top - 0.25


def test_plate_far_from_any_table_is_no_seat():
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.02, 0.02, 400), rng.uniform(-0.22, 0.22, 400), rng.uniform(0.62, 0.95, 400)])
    table = Surface(height=0.75, center=np.array([3.0, 0.0]), axes=np.eye(2), half=np.array([0.7, 0.4]),
                    fill=1.0, rectangularity=1.0, xy=np.zeros((0, 2)))
    assert seat_behind_back(pts, [table]) is None
    near = Surface(height=0.75, center=np.array([-0.45, 0.0]), axes=np.eye(2), half=np.array([0.4, 0.7]),
                   fill=1.0, rectangularity=1.0, xy=np.zeros((0, 2)))
    center, forward = seat_behind_back(pts, [near])
    assert forward @ np.array([-1.0, 0.0, 0.0]) > 0.99 and abs(center[0] + 0.22) < 0.02


def test_back_just_outside_a_table_whose_edge_hides_the_seat_is_guessed():
    """A chair standing a little out from the table (its back 0.25 m from the edge), its seat
    hidden behind the table's edge: still guessed, toward the table; a plate 0.5 m out is not."""
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.02, 0.02, 400), rng.uniform(-0.22, 0.22, 400), rng.uniform(0.62, 0.95, 400)])

    def table(edge_x: float) -> Surface:  # a top 0.8 m deep along X whose near edge is at edge_x
        return Surface(height=0.75, center=np.array([edge_x - 0.4, 0.0]), axes=np.eye(2), half=np.array([0.4, 0.7]),
                       fill=1.0, rectangularity=1.0, xy=np.zeros((0, 2)))

    center, forward = seat_behind_back(pts, [table(-0.25)])
    assert forward @ np.array([-1.0, 0.0, 0.0]) > 0.99 and abs(center[0] + 0.22) < 0.02
    assert seat_behind_back(pts, [table(-0.5)]) is None


def _curved_back(x: float, bow: float) -> trimesh.Trimesh:
    """An office chair's back seen above a table's edge: 0.45 m wide, 3 cm thick, bowed ``bow`` metres toward
    -X at its sides (a parabola), 0.62-0.95 m high, its middle at ``x``."""
    ys = np.linspace(-0.225, 0.225, 10)
    parts = []
    for a, b in zip(ys[:-1], ys[1:]):
        m = 0.5 * (a + b)
        seg = trimesh.creation.box(extents=(0.03, b - a + 0.005, 0.33))
        seg.apply_translation((x - bow * (m / 0.225) ** 2, m, 0.785))
        parts.append(seg)
    return trimesh.util.concatenate(parts)


def test_curved_back_touching_a_table_is_split_off_it_and_guessed(make_world, make_floor):
    """A bowed back (an office chair's, 0.1 m deep over its width) touching the table's edge falls into the
    table's object; the part rising over the top at its edge is split off as a chair of its own
    (``hidden.backs_over_a_top``), thin about its curve (a flat-plate test reads 0.13 m); a lamp standing
    in the table's middle is not a back."""
    table = household.make_dining_table(np.random.default_rng(4), length=1.4, width=0.8)  # along X
    edge = table.mesh.bounds[1, 0]
    top = table.mesh.bounds[1, 2]
    lamp = trimesh.creation.cylinder(radius=0.04, height=0.35)
    lamp.apply_translation((table.mesh.bounds[:, 0].mean(), 0.2, top + 0.175))
    back = _curved_back(edge + 0.1, 0.1)   # its sides lean over the edge: it touches the table
    detection = detect(_world([table.mesh, back, lamp], make_world, make_floor))
    assert len(detection.seats) == 1, [(s.kind, s.center.round(2)) for s in detection.seats]
    seat = detection.seats[0]
    assert seat.kind == "chair" and seat.forward @ np.array([-1.0, 0.0, 0.0]) > 0.95
    chair = next(o for o in detection.objects if o.id == seat.object_id)
    assert chair.kind == "chair" and chair.bbox_min[2] > top   # only the back, off the table's object
    assert any(o.kind == "table" for o in detection.objects if o.id != seat.object_id)


def test_back_seen_with_its_legs_under_the_table_is_guessed_from_its_part_over_the_top():
    """A tucked chair seen from low down as well holds its legs (under the top, up to 0.4 m in front of its
    back) in its object: no plate as a whole, but its part over a table's height is one (seed 3005 of the
    hard rooms)."""
    rng = np.random.default_rng(0)
    back = np.column_stack([rng.uniform(-0.02, 0.02, 400), rng.uniform(-0.22, 0.22, 400), rng.uniform(0.45, 0.95, 400)])
    legs = [np.column_stack([x + rng.uniform(-0.015, 0.015, 60), y + rng.uniform(-0.015, 0.015, 60),
                             rng.uniform(0.0, 0.43, 60)]) for x in (-0.4, 0.0) for y in (-0.2, 0.2)]
    near = Surface(height=0.75, center=np.array([-0.45, 0.0]), axes=np.eye(2), half=np.array([0.4, 0.7]),
                   fill=1.0, rectangularity=1.0, xy=np.zeros((0, 2)))
    center, forward = seat_behind_back(np.vstack([back, *legs]), [near])
    assert forward @ np.array([-1.0, 0.0, 0.0]) > 0.99 and abs(center[0] + 0.22) < 0.02 and abs(center[1]) < 0.02
    far = Surface(height=0.75, center=np.array([3.0, 0.0]), axes=np.eye(2), half=np.array([0.7, 0.4]),
                  fill=1.0, rectangularity=1.0, xy=np.zeros((0, 2)))
    assert seat_behind_back(np.vstack([back, *legs]), [far]) is None


def _grid(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float], step: float = 0.015) -> np.ndarray:
    """(n, 3) points on a regular grid over the box x, y, z (a zero-length side: one plane)."""
    axes = [np.arange(a, b + 1e-9, step) if b > a else np.array([a]) for a, b in (x, y, z)]
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T


def test_seat_whose_front_a_table_hides_over_most_of_its_width_is_guessed_deep():
    """A chair tucked under a table: its seat (0.47 m, back at +X) seen as a 0.14 m strip at its back over its whole
    width and further out only beside one leg (seed 3036 of the hard rooms). The strip alone is the seat's seen
    front, too shallow a place, so the seat is guessed a usual depth in front of the back, at low confidence."""
    from scenesit.affordance.surfaces import analyze_object

    seat = np.vstack([_grid((-0.02, 0.12), (-0.25, 0.25), (0.47, 0.47)), _grid((-0.3, -0.03), (-0.25, -0.16), (0.47, 0.47))])
    back = _grid((0.13, 0.13), (-0.25, 0.25), (0.5, 0.95))
    legs = np.vstack([_grid((x, x), (y, y), (0.0, 0.44), 0.01) for x in (-0.3, 0.12) for y in (-0.23, 0.23)])
    normals = np.vstack([np.tile([0.0, 0.0, 1.0], (len(seat), 1)), np.tile([1.0, 0.0, 0.0], (len(back) + len(legs), 1))])
    analysis = analyze_object(np.vstack([seat, back, legs]), normals, None)
    assert analysis.kind == "chair" and len(analysis.seats) == 1
    region = analysis.seats[0]
    assert region.backrest_dir @ np.array([1.0, 0.0]) > 0.99 and abs(region.depth - 0.40) < 0.02
    assert abs(region.center[0] - (0.12 - 0.20)) < 0.03 and region.confidence < 0.5
