"""Many people in one MuJoCo scene, each driven by its own ``PersonController``.

Clock: physics at ``model.opt.timestep`` (240 Hz), controllers at ``conventions.CONTROL_HZ``
(60 Hz: each ``act`` is applied for 4 physics steps), the traffic rule at
``TrafficParams.check_hz``. After every control step the loop reads the contacts once and
updates, per person: the sitting rule (``success.SitDetector``), the pelvis-to-seat-centre
distance, the subtask sequence, a fall (pelvis below ``fall_height`` off the seat), and the
deepest contact between two people and between a person and furniture or a wall. The whole
model's qpos is recorded at every control step (60 fps).

People bound for neighbouring seats take turns (``turns``): until their turn a person stands where
they spawned, holding the standing pose's PD targets (their subtask reads "wait"), and each person has
``SimParams.duration_s`` (the DESIGN.md trial's 20 s) from setting off. The run ends once everybody is
over (seated, fallen or out of time; ``linger_s`` more when all sat).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import mujoco
import numpy as np

from scenesit.control.approach import path_left
from scenesit.control.batch import geom_mask, pelvis_seat_points
from scenesit.conventions import CONTROL_HZ, CTRL_DT
from scenesit.populate import traffic
from scenesit.populate.controller import PersonController
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.seating import approach_route, front_point
from scenesit.populate.success import SitDetector, SuccessParams, in_footprint, on_seat
from scenesit.populate.turns import TurnParams, Turns
from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex, standing_angles


@dataclass
class Person:
    """One simulated person.

    Attributes:
        label: short name, the humanoid's prefix without ``_`` (``h0``).
        idx: the humanoid's addresses.
        seat: the assigned seat.
        seat_geoms: (m,) int geom ids of the seat's object.
        start: (3,) float64 x, y (world, metres), yaw (radians) at the start.
        waypoints: (k, 2) float64 world xy, metres: the planned path (last: the seat's front point).
        controller: what moves the person.
    """

    label: str
    idx: HumanoidIndex
    seat: Seat
    seat_geoms: np.ndarray
    start: np.ndarray
    waypoints: np.ndarray
    controller: PersonController


@dataclass(frozen=True)
class SimParams:
    """Simulation settings."""

    duration_s: float = 20.0  # seconds each person has from setting off (DESIGN.md: a trial's limit)
    take_turns: bool = True  # people bound for neighbouring seats set off one after another (``turns``)
    stop_when_seated: bool = True  # end early once everybody has sat (plus ``linger_s``)
    linger_s: float = 0.5  # seconds simulated after the last person sat
    fall_height: float = 0.4  # metres: a pelvis lower than this, off its seat, has fallen
    success: SuccessParams = SuccessParams()
    traffic: traffic.TrafficParams = traffic.TrafficParams()
    turns: TurnParams = TurnParams()


@dataclass
class PersonOutcome:
    """What happened to one person.

    Attributes:
        success: sat by the success rule.
        time_to_sit: seconds from the start to the beginning of the unbroken seat contact (None: not seated).
        min_dist: metres: smallest 3-D distance from the pelvis to the seat centre.
        subtasks: the controller's subtasks in order (consecutive repeats merged).
        subtask_starts: (same length) seconds at which each began.
        departed_at: seconds at which the person set off (later than 0 when waiting for their turn).
        waited_s: seconds spent yielding to others on the way.
        replans: detours planned around others.
        fell_at: seconds at which the pelvis first fell below ``fall_height`` off the seat, or None.
        walked_m: metres the pelvis moved over the floor.
        waypoints: (k, 2) the last path it was given, world xy, metres.
        final_xy: (2,) pelvis xy at the end, world, metres.
    """

    success: bool = False
    time_to_sit: float | None = None
    min_dist: float = float("inf")
    subtasks: list[str] = field(default_factory=list)
    subtask_starts: list[float] = field(default_factory=list)
    departed_at: float = 0.0
    waited_s: float = 0.0
    replans: int = 0
    fell_at: float | None = None
    walked_m: float = 0.0
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    final_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))


@dataclass
class SimResult:
    """A finished simulation.

    Attributes:
        time: (T,) float64 seconds of each recorded frame (every control step, from 0).
        qpos: (T, nq) float64 whole-model qpos per frame.
        fps: recorded frames per second.
        pelvis: (T, n, 3) float64 each person's pelvis position per frame, world, metres.
        subtask: (T, n) int16 index into ``subtask_names`` per frame and person.
        subtask_names: names of the subtasks seen.
        people: one outcome per person.
        max_penetration_people: metres: deepest contact between two people over the run (0: none).
        max_penetration_furniture: metres: deepest contact of a person with furniture or a wall.
        final_penetration_people, final_penetration_furniture: the same, at the last step.
        physics_steps: physics steps taken.
        wall_s: seconds of wall time in the loop.
    """

    time: np.ndarray
    qpos: np.ndarray
    fps: float
    pelvis: np.ndarray
    subtask: np.ndarray
    subtask_names: list[str]
    people: list[PersonOutcome]
    max_penetration_people: float
    max_penetration_furniture: float
    final_penetration_people: float
    final_penetration_furniture: float
    physics_steps: int
    wall_s: float


class _Contacts:
    """Each step's contacts, and the deepest person-person and person-solid (furniture, wall) ones."""

    def __init__(self, model: mujoco.MjModel, people: Sequence[Person]) -> None:
        self.owner = np.full(model.ngeom, -1, dtype=np.int64)  # person index of each geom, -1: none
        for k, p in enumerate(people):
            self.owner[p.idx.geoms] = k
        names = [model.geom(g).name for g in range(model.ngeom)]
        self.solid = np.array([n.startswith(("object_", "wall_")) for n in names], dtype=bool)
        self.max_pp = self.max_pf = self.last_pp = self.last_pf = 0.0  # metres

    def read(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(ncon, 2) int geom pairs and (ncon, 3) world points of this step; updates the depths."""
        geoms = np.array(data.contact.geom[:data.ncon], dtype=np.int64).reshape(-1, 2)
        points = np.array(data.contact.pos[:data.ncon]).reshape(-1, 3)
        depth = np.maximum(-np.array(data.contact.dist[:data.ncon]), 0.0)
        o1, o2 = self.owner[geoms[:, 0]], self.owner[geoms[:, 1]]
        between = (o1 >= 0) & (o2 >= 0) & (o1 != o2)
        solid = ((o1 >= 0) & self.solid[geoms[:, 1]]) | ((o2 >= 0) & self.solid[geoms[:, 0]])
        self.last_pp = float(depth[between].max()) if between.any() else 0.0
        self.last_pf = float(depth[solid].max()) if solid.any() else 0.0
        self.max_pp, self.max_pf = max(self.max_pp, self.last_pp), max(self.max_pf, self.last_pf)
        return geoms, points


class _Recorder:
    """Frames of the run: whole-model qpos, pelvis positions and subtask ids per control step."""

    def __init__(self, people: Sequence[Person], t0: float, subtask: Callable[[int], str]) -> None:
        self.people, self.t0, self.subtask_of = people, t0, subtask
        self.names: list[str] = []
        self.qpos, self.time, self.pelvis, self.subtask = [], [], [], []

    def __call__(self, data: mujoco.MjData) -> None:
        self.qpos.append(data.qpos.copy())
        self.time.append(float(data.time) - self.t0)
        self.pelvis.append(np.array([data.xpos[p.idx.pelvis_body] for p in self.people]).reshape(-1, 3))
        self.subtask.append([self._name_id(self.subtask_of(k)) for k in range(len(self.people))])

    def _name_id(self, name: str) -> int:
        if name not in self.names:
            self.names.append(name)
        return self.names.index(name)


def simulate(model: mujoco.MjModel, data: mujoco.MjData, people: Sequence[Person],
             params: SimParams = SimParams(), *, space: FreeSpace | None = None,
             on_progress: Callable[[float], None] | None = None) -> SimResult:
    """Run everyone's controller in the shared scene until all sit or time runs out.

    Args:
        model, data: the scene with the people posed (``data`` is stepped in place).
        people: the people, in id order (lower ids have right of way).
        params: settings.
        space: the free-space grid, for detours; None: people wait but never re-plan.
        on_progress: called after every control step with the simulated time, seconds.

    Raises:
        ValueError: the physics timestep does not divide the control step.
    """
    n_sub = int(round(CTRL_DT / model.opt.timestep))
    if n_sub < 1 or abs(n_sub * model.opt.timestep - CTRL_DT) > 1e-6:
        raise ValueError(f"physics timestep {model.opt.timestep} s should divide the control step {CTRL_DT} s")
    contacts = _Contacts(model, people)
    detectors = [SitDetector(params.success) for _ in people]
    masks = [(geom_mask(model, p.idx.pelvis_geoms), geom_mask(model, p.seat_geoms)) for p in people]
    outcomes = [PersonOutcome(waypoints=np.asarray(p.waypoints, dtype=np.float64).reshape(-1, 2),
                              final_xy=np.array(data.xpos[p.idx.pelvis_body][:2])) for p in people]
    rule = traffic.Traffic(people, params.traffic)
    turns = _turns(people, params)
    started = np.zeros(len(people), dtype=bool)
    standing = standing_angles()
    check_every = max(1, int(round(CONTROL_HZ / params.traffic.check_hz)))
    start_wall, t0, done_at = time.perf_counter(), float(data.time), None
    record = _Recorder(people, t0, lambda k: people[k].controller.subtask if started[k] else "wait")
    _set_off(turns, people, outcomes, started, model, data, 0.0, space, params)
    record(data)
    for step in range(_step_limit(turns, params)):
        for p, go in zip(people, started):
            data.ctrl[p.idx.actuators] = p.controller.act(model, data, p.idx) if go else standing
        mujoco.mj_step(model, data, nstep=n_sub)
        t = float(data.time) - t0
        geoms, points = contacts.read(data)
        for k, (p, det, out, mask) in enumerate(zip(people, detectors, outcomes, masks)):
            _observe(p, det, out, model, data, mask, geoms, points, t, params, record.subtask_of(k))
        if (step + 1) % check_every == 0:
            _set_off(turns, people, outcomes, started, model, data, t, space, params)
            rule.check(model, data, t, outcomes, space, active=started)
        record(data)
        if on_progress is not None:
            on_progress(t)
        if params.stop_when_seated and all(o.success for o in outcomes):
            done_at = t if done_at is None else done_at
            if t - done_at >= params.linger_s:
                break
        elif turns.all_over(t, [o.success for o in outcomes], [o.fell_at is not None for o in outcomes]):
            break
    rule.finish(float(data.time) - t0, outcomes)
    return SimResult(time=np.array(record.time), qpos=np.array(record.qpos), fps=float(CONTROL_HZ),
                     pelvis=np.array(record.pelvis), subtask=np.array(record.subtask, dtype=np.int16),
                     subtask_names=record.names, people=outcomes, max_penetration_people=contacts.max_pp,
                     max_penetration_furniture=contacts.max_pf, final_penetration_people=contacts.last_pp,
                     final_penetration_furniture=contacts.last_pf, physics_steps=n_sub * (len(record.time) - 1),
                     wall_s=time.perf_counter() - start_wall)


def max_steps(people: Sequence[Person], params: SimParams = SimParams()) -> int:
    """Control steps a run takes at most: ``duration_s`` for each person of the longest queue (``turns``), and
    one traffic check each (people set off at the checks)."""
    return _step_limit(_turns(people, params), params)


def _step_limit(turns: Turns, params: SimParams) -> int:
    longest = max((len(q) for q in turns.queues), default=1)
    return int(round((params.duration_s + 1.0 / params.traffic.check_hz) * CONTROL_HZ)) * longest


def _turns(people: Sequence[Person], params: SimParams) -> Turns:
    """The run's turn taking; without ``take_turns`` everyone is a group of one and sets off at once."""
    fronts = np.array([front_point(p.seat) for p in people]).reshape(-1, 2)
    ways = [np.asarray(p.waypoints, dtype=np.float64).reshape(-1, 2) for p in people]
    lengths = [path_left(p.start[:2], list(w)) for p, w in zip(people, ways)]
    turn = params.turns if params.take_turns else TurnParams(group_radius=0.0)
    return Turns(fronts, ways, lengths, params.duration_s, turn)


def _set_off(turns: Turns, people: Sequence[Person], outcomes: list[PersonOutcome], started: np.ndarray,
             model: mujoco.MjModel, data: mujoco.MjData, t: float, space: FreeSpace | None, params: SimParams) -> None:
    """Start the people whose turn it is at ``t`` seconds: one setting off re-plans round those seated
    by then (their legs are in front of their seats), those fallen and those still waiting for their turn
    (``traffic.obstacles``), then its controller is reset."""
    going = turns.set_off(t, [o.success for o in outcomes], [o.fell_at is not None for o in outcomes])
    started[going] = True   # those setting off together are no obstacles to each other
    waiting = [k for k in range(len(people)) if not started[k]]
    for i in going:
        p, out = people[i], outcomes[i]
        here = np.array(data.xpos[p.idx.pelvis_body][:2])
        discs = traffic.obstacles(i, data, people, outcomes, space, params.traffic, waiting) if space else []
        if discs:
            found = approach_route(space, here, p.seat, blocked=discs)
            if found is not None:
                out.waypoints = found.waypoints
        out.departed_at = t
        p.controller.reset(model, data, p.idx, p.seat, out.waypoints)


def _observe(p: Person, det: SitDetector, out: PersonOutcome, model: mujoco.MjModel, data: mujoco.MjData,
             masks: tuple[np.ndarray, np.ndarray], geoms: np.ndarray, points: np.ndarray, t: float,
             params: SimParams, name: str) -> None:
    """Update one person's outcome after a control step (t seconds) from its pelvis and the contacts.

    A pelvis within ``conventions.SEAT_TOUCH`` of the seat with no listed contact (a resting body drops
    out of the contact list for single solver steps) touches it too, as in ``control.batch``; ``masks``
    are the person's pelvis and seat geom masks (``control.batch.geom_mask``); ``name`` the subtask now.
    """
    pelvis = data.xpos[p.idx.pelvis_body]
    touching = on_seat(geoms, points, p.idx.pelvis_geoms, p.seat_geoms, p.seat, params.success)
    if not touching and np.linalg.norm(pelvis - p.seat.center) < 0.4:
        near = pelvis_seat_points(model, data, *masks)
        touching = bool(len(near)) and bool(in_footprint(near, p.seat, params.success).any())
    if det.update(t, touching) and not out.success:
        out.success, out.time_to_sit = True, det.time_to_sit
    out.min_dist = min(out.min_dist, float(np.linalg.norm(pelvis - p.seat.center)))
    if out.fell_at is None and pelvis[2] < params.fall_height and not touching:
        out.fell_at = t
    if not out.subtasks or out.subtasks[-1] != name:
        out.subtasks.append(name)
        out.subtask_starts.append(round(t - CTRL_DT, 4))
    out.walked_m += float(np.linalg.norm(pelvis[:2] - out.final_xy))
    out.final_xy = np.array(pelvis[:2])
