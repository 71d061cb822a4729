"""Free-space grid, paths, seat assignment and spawning on a box-furniture room."""
from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from scenesit.control import approach
from scenesit.errors import ScenesitError
from scenesit.populate.freespace import GridParams, free_space
from scenesit.populate.planner import Disc, route
from scenesit.populate.room import plan_room
from scenesit.populate.seating import assign, front_point, seat_fields
from scenesit.populate.spawn import SpawnParams, spawn_points
from scenesit.sim.scene_io import load_scene


@pytest.fixture(scope="module")
def scene(room_dir):
    spec, doc = load_scene(room_dir)
    model = spec.compile()
    return model, doc.seats, free_space(model)


def _segment_clearance(space, a, b) -> float:
    t = np.linspace(0, 1, 200)[:, None]
    return float(space.clearance_at(a + t * (b - a)).min())


def test_grid_marks_furniture_and_walls_and_measures_clearance(scene):
    _, _, space = scene
    assert space.walled and space.cell == 0.05
    assert space.occupied[tuple(space.to_cell([0.0, 0.0])[0])]  # the table
    assert space.occupied[tuple(space.to_cell([1.8, 0.0])[0])]  # the chair
    assert not space.occupied[tuple(space.to_cell([-1.5, 1.0])[0])]  # open floor
    assert space.clearance_at([-1.5, 1.0])[0] == pytest.approx(0.95, abs=0.06)  # 1 m to the -x wall
    lo, hi = space.extent()
    assert np.all(lo < [-2.5, -2.0]) and np.all(hi > [2.5, 2.0])
    assert space.clearance_at([0.0, 0.65])[0] == pytest.approx(0.35, abs=0.05)  # 0.35 m past the table


def test_routes_keep_a_body_radius_off_obstacles_except_near_the_seat(scene):
    _, seats, space = scene
    radius = space.params.body_radius
    start = np.array([-1.8, 1.4])
    for seat in seats:
        r = route(space, start, front_point(seat))
        assert r is not None and np.allclose(r.waypoints[-1], front_point(seat))
        pts = np.vstack([start, r.waypoints])
        goal = front_point(seat)
        for a, b in zip(pts[:-1], pts[1:]):
            far = np.linalg.norm(b - goal) > space.params.approach_zone + 0.05
            assert _segment_clearance(space, a, b) >= (radius if far else space.params.goal_radius) - 0.03
        assert r.length >= np.linalg.norm(goal - start) - 1e-9


def test_smoothing_keeps_the_comfort_margin_the_grid_path_had(scene):
    """Round the table on open floor the path keeps ``comfort`` off it (to a cell or two), as its grid cells
    did: pulled tight on the walkable cells alone it cut the table's corners at ``squeeze_radius``."""
    _, _, space = scene
    start, goal = np.array([-1.5, 0.0]), np.array([1.0, 0.0])
    r = route(space, start, goal)
    assert r is not None and r.length > 2.5 + 0.2   # round the table, not through it
    assert space.clearance[r.cells[:, 0], r.cells[:, 1]].min() >= space.params.comfort - 0.05
    pts = np.vstack([start, r.waypoints])
    assert min(_segment_clearance(space, a, b) for a, b in zip(pts[:-1], pts[1:])) >= space.params.comfort - 0.1


def test_a_detour_keeps_comfort_off_a_person_where_the_room_allows(scene):
    """A person's keep-out disc counts as an obstacle for the comfort margin: the detour passes well
    clear of its edge (hugging it, an arm's swing away, walkers brushed those they went round)."""
    _, _, space = scene
    start, goal, person = np.array([-1.8, 1.0]), np.array([1.0, 1.0]), np.array([-0.4, 1.0])
    around = route(space, start, goal, blocked=[Disc(tuple(person), 0.3)])
    pts = np.vstack([start, around.waypoints])
    t = np.linspace(0, 1, 200)[:, None]
    nearest = min(np.linalg.norm(a + t * (b - a) - person, axis=1).min() for a, b in zip(pts[:-1], pts[1:]))
    assert nearest >= 0.3 + 0.2


def test_a_disc_around_another_person_makes_a_detour(scene):
    _, _, space = scene
    start, goal = np.array([-1.8, 1.0]), np.array([1.0, 1.0])
    straight = route(space, start, goal)
    around = route(space, start, goal, blocked=[Disc((-0.4, 1.0), 0.5)])
    assert straight.length == pytest.approx(2.8, abs=0.05)
    assert around.length > straight.length + 0.1
    pts = np.vstack([start, around.waypoints])
    for a, b in zip(pts[:-1], pts[1:]):
        t = np.linspace(0, 1, 100)[:, None]
        assert np.linalg.norm(a + t * (b - a) - [-0.4, 1.0], axis=1).min() > 0.45
    assert route(space, start, goal, blocked=[Disc((1.0, 1.0), 0.6)]) is None  # the goal itself is taken


def test_hungarian_assignment_is_optimal_and_one_person_a_seat():
    rng = np.random.default_rng(3)
    costs = rng.uniform(1, 5, (4, 6))
    costs[2, :5] = np.inf  # person 2 can only reach seat 5
    a = assign(costs)
    assert len(set(a.seat_of.tolist())) == 4 and a.seat_of[2] == 5
    best = min(sum(costs[i, s] for i, s in enumerate(p)) for p in itertools.permutations(range(6), 4))
    assert a.cost.sum() == pytest.approx(best)
    with pytest.raises(ScenesitError, match="person 1 can reach no free seat"):
        assign(np.array([[1.0, 2.0], [np.inf, np.inf]]))
    with pytest.raises(ValueError, match="at most as many people as seats"):
        assign(np.ones((3, 2)))


def test_spawn_points_are_free_apart_reachable_and_seeded(scene):
    _, seats, space = scene
    fields = seat_fields(space, seats)
    pts = spawn_points(space, fields, 4, np.random.default_rng(5))
    assert pts.shape == (4, 2)
    assert np.all(space.clearance_at(pts) >= space.params.spawn_radius)
    gaps = [np.linalg.norm(a - b) for a, b in itertools.combinations(pts, 2)]
    assert min(gaps) >= SpawnParams().separation   # a 5 x 4 m room has room for 4 people 0.9 m apart
    for f in fields:
        assert all(np.isfinite(f.cost[tuple(c)]) for c in space.to_cell(pts))
        assert np.linalg.norm(pts - f.goal, axis=1).min() >= 0.8
    np.testing.assert_array_equal(pts, spawn_points(space, fields, 4, np.random.default_rng(5)))
    with pytest.raises(ScenesitError, match="room for .* people to stand apart"):
        spawn_points(space, fields, 40, np.random.default_rng(5))


def test_starts_are_drawn_on_open_floor_first(scene):
    """Where the room has open floor, people start there, not in passages others must walk through; a
    room asked for more people than its open floor holds fills the passages too."""
    _, seats, space = scene
    fields = seat_fields(space, seats)
    open_floor = SpawnParams().open_clearance
    for seed in range(6):
        pts = spawn_points(space, fields, 2, np.random.default_rng(seed))
        assert np.all(space.clearance_at(pts) >= open_floor), seed
    many = spawn_points(space, fields, 8, np.random.default_rng(0), fewer=True)
    assert len(many) > 2 and np.any(space.clearance_at(many) < open_floor)


def test_plan_room_assigns_distinct_seats_and_faces_the_path(scene):
    model, seats, _ = scene
    plan = plan_room(model, seats, 4, np.random.default_rng(0))
    assert sorted(plan.assignment.seat_of.tolist()) == [0, 1, 2, 3]
    for start, r in zip(plan.starts, plan.routes):
        d = r.waypoints[0] - start[:2]
        assert abs(np.arctan2(d[1], d[0]) - start[2]) < 1e-9
    with pytest.raises(ScenesitError, match="5 people for 4 seats"):
        plan_room(model, seats, 5, np.random.default_rng(0))
    tight = plan_room(model, seats, 2, np.random.default_rng(0), grid=GridParams(body_radius=0.3))
    assert len(tight.routes) == 2


def test_a_seat_without_free_floor_in_front_is_left_out(scene):
    model, seats, _ = scene
    shut = replace(seats[0], id=9, object_id=1, kind="sofa", center=np.array([0.0, -1.6, 0.45]),
                   forward=np.array([0.0, -1.0, 0.0]))  # a place with a backrest, facing the wall
    plan = plan_room(model, [*seats, shut], None, np.random.default_rng(0))
    assert plan.unreachable == [9] and len(plan.routes) == 4
    assert 4 not in plan.assignment.seat_of
    with pytest.raises(ScenesitError, match="5 people but only 4 of 5 seats can be reached .* seat 9"):
        plan_room(model, [*seats, shut], 5, np.random.default_rng(0))
    assert len(plan_room(model, [*seats, shut], 5, np.random.default_rng(0), cap=True).routes) == 4
    with pytest.raises(ScenesitError, match="none of the 1 seats can be reached"):
        plan_room(model, [shut], None, np.random.default_rng(0))


def test_a_crowded_room_packs_people_closer_but_never_overlapping(scene):
    _, seats, space = scene
    fields = seat_fields(space, seats)
    wide = SpawnParams(separation=2.0, keep_off_seats=0.8)
    for n in range(2, 30):
        pts = spawn_points(space, fields, n, np.random.default_rng(0), wide)
        gap = min(np.linalg.norm(a - b) for a, b in itertools.combinations(pts, 2))
        if gap < 2.0:  # the first count that needed the relaxed spacing
            assert gap >= 0.7 * 2.0 - 1e-9   # the tightest spacing tried still keeps bodies apart
            break
    else:
        pytest.fail("2 m spacing never needed relaxing in a 5 x 4 m room")


def test_one_per_seat_is_capped_to_the_people_with_room_to_stand(scene):
    model, seats, space = scene
    fields = seat_fields(space, seats)
    few = spawn_points(space, fields, 40, np.random.default_rng(5), fewer=True)
    assert 1 <= len(few) < 40
    assert min(np.linalg.norm(a - b) for a, b in itertools.combinations(few, 2)) >= 0.63 - 1e-9
    roomy = SpawnParams(separation=6.0)                     # 5 x 4 m: not 4 people 4.2 m or more apart
    with pytest.raises(ScenesitError, match="room for .* people to stand apart"):
        plan_room(model, seats, 4, np.random.default_rng(0), spawn=roomy)    # asked for: refused
    plan = plan_room(model, seats, None, np.random.default_rng(0), spawn=roomy)  # one per seat: as many as fit
    assert 1 <= len(plan.starts) < 4 and len(plan.routes) == len(plan.starts)
    assert len(set(plan.assignment.seat_of.tolist())) == len(plan.starts)
    assert len(plan_room(model, seats, 4, np.random.default_rng(0), spawn=roomy, cap=True).starts) == len(plan.starts)


def test_a_backless_seat_with_a_blocked_front_is_approached_from_another_side(scene):
    model, seats, _ = scene
    bench = replace(seats[2], id=7, kind="bench", has_backrest=False,
                    forward=np.array([0.0, -1.0, 0.0]))  # a sofa place taken the wrong way round: its front is the back
    plan = plan_room(model, [bench], None, np.random.default_rng(0))
    assert plan.unreachable == []
    turned = plan.approached[0]
    assert turned.id == 7 and turned.forward @ bench.forward < -0.99  # approached from the open side
    np.testing.assert_allclose(plan.routes[0].waypoints[-1], front_point(turned))
    with_back = plan_room(model, [replace(bench, has_backrest=True), *seats], None, np.random.default_rng(0))
    assert with_back.unreachable == [7]


def test_approach_route_ends_across_the_seats_front(scene):
    """The last leg runs sideways along the seat's front, from the corner with the cheaper path (length
    plus the walk's right turns, ``approach.path_cost``)."""
    from scenesit.populate.planner import route
    from scenesit.populate.seating import approach_route
    _, seats, space = scene
    sofa_mid = next(s for s in seats if s.kind == "sofa" and abs(s.center[0]) < 0.1)   # faces +Y, at y = -1.52
    front = front_point(sofa_mid)
    sides = set()
    for start in (np.array([-1.8, 1.4]), np.array([1.2, 1.2]), np.array([2.0, -1.0])):
        r = approach_route(space, start, sofa_mid)
        corner = r.waypoints[-2]
        np.testing.assert_allclose(r.waypoints[-1], front)
        assert abs(corner[1] - front[1]) < 1e-6                          # the last leg is parallel to the sofa
        assert abs(corner[0] - front[0]) >= sofa_mid.size[0] / 2 + approach.CORNER - 1e-6
        assert r.length >= np.linalg.norm(front - start)
        other = route(space, start, 2 * front - corner)                  # the mirror corner's way
        assert approach.path_cost(start, None, list(r.waypoints)) <= approach.path_cost(
            start, None, [*other.waypoints, front]) + 1e-9
        sides.add(float(np.sign(corner[0] - front[0])))
    assert sides == {-1.0, 1.0}                                          # not always the same side


def test_approach_route_goes_straight_in_where_the_sides_are_blocked(scene):
    """A seat hemmed in at both sides of its front keeps the plain path to the front point."""
    from scenesit.populate.seating import approach_route
    _, seats, space = scene
    seat = next(s for s in seats if s.kind == "chair")
    narrow = replace(seat, size=np.array([8.0, seat.size[1]]))   # corners 4.6 m out: off the floor
    r = approach_route(space, np.array([-1.8, 1.4]), narrow)
    plain = route(space, np.array([-1.8, 1.4]), front_point(narrow))
    np.testing.assert_allclose(r.waypoints, plain.waypoints)


def test_approach_route_keeps_its_last_leg_clear_of_a_seated_neighbours_legs(scene):
    """A keep-out disc on one corner's leg (someone seated on the next place of the sofa) rules that
    corner out: the route comes from the other side."""
    from scenesit.populate.planner import Disc
    from scenesit.populate.seating import approach_route
    from scenesit.populate.traffic import keep_out, seated_point
    _, seats, space = scene
    sofa_mid = next(s for s in seats if s.kind == "sofa" and abs(s.center[0]) < 0.1)
    start = np.array([-1.8, 1.4])
    free = approach_route(space, start, sofa_mid)
    side = float(np.sign(free.waypoints[-2][0] - front_point(sofa_mid)[0]))
    neighbour = np.array(sofa_mid.center[:2]) + np.array([side * 0.6, 0.0])   # the pelvis on the next place
    discs = keep_out([seated_point(neighbour, sofa_mid)], space)
    assert isinstance(discs[0], Disc) and discs[0].center[1] > neighbour[1]      # the disc sits on the legs
    blocked = approach_route(space, start, sofa_mid, blocked=discs)
    np.testing.assert_allclose(blocked.waypoints[-1], front_point(sofa_mid))
    assert np.sign(blocked.waypoints[-2][0] - front_point(sofa_mid)[0]) == -side   # the other corner
