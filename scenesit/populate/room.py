"""Set a built scene up for a run: the free-space grid, start points, seats, paths, humanoids.

``plan_room`` works on the scene alone (no humanoids yet): grid, one cost field per seat, N
seeded start points, the seat assignment and each person's route. ``populate_model`` then
adds the N humanoids (touching each other), compiles, stands each at its start facing its
first waypoint and hands each a fresh controller.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import mujoco
import numpy as np

from scenesit.control.approach import sit_ready_point
from scenesit.errors import NoSeatsError, ScenesitError
from scenesit.populate.controller import PersonController
from scenesit.populate.freespace import FreeSpace, GridParams, free_space
from scenesit.populate.planner import Route
from scenesit.populate.seating import Assignment, approach_fields, approach_route, assign, cost_matrix
from scenesit.populate.simulate import Person
from scenesit.populate.spawn import SpawnParams, main_region, reachable, spawn_points
from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, set_pose


@dataclass(frozen=True, eq=False)
class RoomPlan:
    """Who starts where and goes to which seat along which path.

    Attributes:
        space: the free-space grid.
        seats: the scene's seats.
        starts: (n, 3) float64 x, y (world, metres), yaw (radians: towards the first waypoint).
        assignment: seat of each person (indices into ``seats``) and path costs.
        routes: each person's route to their seat's front point.
        unreachable: ids of the seats left out: no way to them from the open floor.
        approached: each seat as it is approached (``seating.approach_fields``: a backless seat
            whose front is blocked comes turned); people sit facing its ``forward``.
    """

    space: FreeSpace
    seats: list[Seat]
    starts: np.ndarray
    assignment: Assignment
    routes: list[Route]
    unreachable: list[int]
    approached: list[Seat]


def plan_room(scene_model: mujoco.MjModel, seats: Sequence[Seat], n: int | None, rng: np.random.Generator, *,
              grid: GridParams = GridParams(), spawn: SpawnParams = SpawnParams(), cap: bool = False) -> RoomPlan:
    """Plan a run in a scene without humanoids.

    Seats that cannot be reached from the room's main open floor (``spawn.main_region``: e.g. a
    chair pushed in under a table, its front point under the top) are left out of the assignment.

    Args:
        scene_model: the compiled scene (``load_scene(...)[0].compile()``).
        seats: its seats.
        n: people, 1..len(seats); None: one per reachable seat, or as many as have room to stand apart
            on the open floor when that is fewer (``len(starts)`` says how many).
        rng: seeded generator (start points).
        grid, spawn: settings.
        cap: more people than reachable seats, or than have room to stand, are capped to those (else refused).

    Raises:
        NoSeatsError: no seats. ScenesitError: n out of range or above the reachable seats, no
            room to stand.
    """
    seats = list(seats)
    if not seats:
        raise NoSeatsError("the room has no seats: nobody can sit")
    if n is not None and not 1 <= n <= len(seats):
        raise ScenesitError(f"{n} people for {len(seats)} seats: ask for 1 to {len(seats)}")
    space = free_space(scene_model, grid)
    region = main_region(space)
    fields, approached = approach_fields(space, seats, region)
    open_seats = [k for k, f in enumerate(fields) if reachable(f, region)]
    shut = [seats[k].id for k in range(len(seats)) if k not in open_seats]
    if not open_seats:
        raise ScenesitError(f"none of the {len(seats)} seats can be reached from the open floor")
    fewer = n is None or cap
    n = len(open_seats) if n is None or (cap and n > len(open_seats)) else n
    if n > len(open_seats):
        raise ScenesitError(f"{n} people but only {len(open_seats)} of {len(seats)} seats can be reached from the "
                            f"open floor (no free floor in front of seat {', '.join(map(str, shut))})")
    starts_xy = spawn_points(space, fields, n, rng, spawn, fewer=fewer)
    n = len(starts_xy)
    costs = np.full((n, len(seats)), np.inf)
    costs[:, open_seats] = cost_matrix(space, [fields[k] for k in open_seats], starts_xy)
    assignment = assign(costs)
    routes = []
    for p, s in zip(starts_xy, assignment.seat_of):
        r = approach_route(space, p, approached[s], field=fields[s])
        if r is None:  # cannot happen: the cost was finite; kept as a guard with a clear message
            raise ScenesitError(f"no path from {p.round(2).tolist()} to seat {seats[s].id}")
        routes.append(r)
    yaws = [_heading(p, r.waypoints[0]) for p, r in zip(starts_xy, routes)]
    starts = np.column_stack([starts_xy, yaws])
    return RoomPlan(space=space, seats=seats, starts=starts, assignment=assignment, routes=routes, unreachable=shut,
                    approached=approached)


def populate_model(spec: mujoco.MjSpec, plan: RoomPlan, make_controller: Callable[[int], PersonController],
                   ) -> tuple[mujoco.MjModel, mujoco.MjData, list[Person]]:
    """Add the plan's people to the scene spec (edited), compile, and pose them standing at their starts.

    Args:
        spec: the scene spec the plan was made on.
        plan: the plan.
        make_controller: called with each person's index, returns a fresh controller.

    Returns:
        (model, data, people), the people in id order.
    """
    n = len(plan.starts)
    prefixes = add_humanoids(spec, n, poses=[tuple(s) for s in plan.starts], collide=True)
    model = spec.compile()
    data = mujoco.MjData(model)
    people = []
    for k, prefix in enumerate(prefixes):
        idx = HumanoidIndex.from_model(model, prefix)
        set_pose(model, data, idx, plan.starts[k])
        seat = plan.approached[int(plan.assignment.seat_of[k])]
        people.append(Person(label=prefix.rstrip("_"), idx=idx, seat=seat, seat_geoms=_object_geoms(model, seat),
                             start=plan.starts[k].copy(), waypoints=plan.routes[k].waypoints.copy(),
                             controller=make_controller(k)))
    mujoco.mj_forward(model, data)
    return model, data, people


def _heading(start_xy: np.ndarray, toward_xy: np.ndarray) -> float:
    d = np.asarray(toward_xy) - np.asarray(start_xy)
    return float(np.arctan2(d[1], d[0])) if np.linalg.norm(d) > 1e-9 else 0.0


def _object_geoms(model: mujoco.MjModel, seat: Seat) -> np.ndarray:
    """(m,) int geom ids of the seat's object (body ``object_<object_id>``).

    Raises:
        ScenesitError: the scene has no such body.
    """
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"object_{seat.object_id}")
    if body < 0:
        raise ScenesitError(f"seat {seat.id} belongs to object {seat.object_id}, which is not in the scene")
    return np.flatnonzero(model.geom_bodyid == body)



def plan_person(scene_model: mujoco.MjModel, seats: Sequence[Seat], seat_id: int | str | None,
                start: Sequence[float] | None, *, grid: GridParams = GridParams()) -> RoomPlan:
    """Plan one person for one seat (``scenesit sit``).

    Args:
        scene_model: the compiled scene without humanoids.
        seats: its seats.
        seat_id: the seat's ``id``, or a kind (its first seat of that kind); None: the first seat the
            open floor reaches.
        start: (x, y, yaw) world metres and radians, the person's start (a path is planned from it to
            the seat's front); None: standing where the sit clip starts, facing the seat's forward
            direction, ready to sit.
        grid: free-space grid settings.

    Raises:
        NoSeatsError: no seats. ScenesitError: unknown seat id, a start inside furniture, or no way
            from the start to the seat.
    """
    seats = list(seats)
    if not seats:
        raise NoSeatsError("the scene has no seats: nobody can sit")
    space = free_space(scene_model, grid)
    region = main_region(space)
    fields, approached = approach_fields(space, seats, region)
    if seat_id is None:
        open_seats = [k for k, f in enumerate(fields) if reachable(f, region)]
        k = open_seats[0] if open_seats else 0
    elif isinstance(seat_id, str):
        kinds = [s.kind for s in seats]
        if seat_id not in kinds:
            raise ScenesitError(f"no {seat_id} in the scene: its seats are {', '.join(sorted(set(kinds)))}")
        k = kinds.index(seat_id)
    else:
        ids = [s.id for s in seats]
        if seat_id not in ids:
            raise ScenesitError(f"no seat {seat_id} in the scene: its seats are {', '.join(map(str, ids))}")
        k = ids.index(seat_id)
    way = approached[k]
    if start is None:
        front = sit_ready_point(way.center, way.forward, float(way.size[1]))
        yaw = float(np.arctan2(way.forward[1], way.forward[0]))
        starts = np.array([[front[0], front[1], yaw]])
        path = Route(cells=np.zeros((0, 2), dtype=np.int64), waypoints=front[None].copy(), length=0.0)
    else:
        x, y, yaw = (float(v) for v in start)
        lo, hi = space.extent()
        inside = bool(np.all([lo[0] <= x <= hi[0], lo[1] <= y <= hi[1]]))
        if not inside or space.clearance_at(np.array([x, y]))[0] < space.params.goal_radius:
            raise ScenesitError(f"--start {x:g},{y:g} is not free floor (inside furniture or a wall, or off the room)")
        path = approach_route(space, np.array([x, y]), way, field=fields[k], yaw=yaw) if fields[k] is not None else None
        if path is None:
            raise ScenesitError(f"no way from ({x:g}, {y:g}) to seat {way.id} over the free floor")
        starts = np.array([[x, y, yaw]])
    costs = np.full((1, len(seats)), np.inf)
    costs[0, k] = path.length
    assignment = Assignment(seat_of=np.array([k]), cost=np.array([path.length]), costs=costs)
    return RoomPlan(space=space, seats=seats, starts=starts, assignment=assignment, routes=[path], unreachable=[],
                    approached=approached)
