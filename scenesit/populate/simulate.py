"""Many people in one MuJoCo scene, each driven by its own ``PersonController``.

Clock: physics at ``model.opt.timestep`` (240 Hz), controllers at ``conventions.CONTROL_HZ``
(60 Hz: each ``act`` is applied for 4 physics steps), the traffic rule at
``TrafficParams.check_hz``. After every control step the loop reads the contacts once and
updates, per person: the sitting rule (``success.SitDetector``), the pelvis-to-seat-centre
distance, the subtask sequence, a fall (pelvis below ``fall_height`` off the seat), and the
deepest contact between two people and between a person and furniture or a wall. The whole
model's qpos is recorded at every control step (60 fps).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import mujoco
import numpy as np

from scenesit.conventions import CONTROL_HZ, CTRL_DT
from scenesit.populate import traffic
from scenesit.populate.controller import PersonController, SupportsWaiting
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.planner import Disc, route
from scenesit.populate.seating import front_point
from scenesit.populate.success import SitDetector, SuccessParams, on_seat
from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex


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

    duration_s: float = 20.0  # seconds of simulated time at most (DESIGN.md: a trial's limit)
    stop_when_seated: bool = True  # end early once everybody has sat (plus ``linger_s``)
    linger_s: float = 0.5  # seconds simulated after the last person sat
    fall_height: float = 0.4  # metres: a pelvis lower than this, off its seat, has fallen
    success: SuccessParams = SuccessParams()
    traffic: traffic.TrafficParams = traffic.TrafficParams()


@dataclass
class PersonOutcome:
    """What happened to one person.

    Attributes:
        success: sat by the success rule.
        time_to_sit: seconds from the start to the beginning of the unbroken seat contact (None: not seated).
        min_dist: metres: smallest 3-D distance from the pelvis to the seat centre.
        subtasks: the controller's subtasks in order (consecutive repeats merged).
        subtask_starts: (same length) seconds at which each began.
        waited_s: seconds spent yielding to others.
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
    """Owner of each geom (person index, -1: none) and which geoms are furniture or walls."""

    def __init__(self, model: mujoco.MjModel, people: Sequence[Person]) -> None:
        self.owner = np.full(model.ngeom, -1, dtype=np.int64)
        for k, p in enumerate(people):
            self.owner[p.idx.geoms] = k
        names = [model.geom(g).name for g in range(model.ngeom)]
        self.solid = np.array([n.startswith(("object_", "wall_")) for n in names], dtype=bool)

    def depths(self, geoms: np.ndarray, dist: np.ndarray) -> tuple[float, float]:
        """(deepest person-person, deepest person-solid) penetration, metres, of one step's contacts."""
        if len(geoms) == 0:
            return 0.0, 0.0
        o1, o2 = self.owner[geoms[:, 0]], self.owner[geoms[:, 1]]
        depth = np.maximum(-dist, 0.0)
        between = (o1 >= 0) & (o2 >= 0) & (o1 != o2)
        solid = ((o1 >= 0) & self.solid[geoms[:, 1]]) | ((o2 >= 0) & self.solid[geoms[:, 0]])
        return (float(depth[between].max()) if between.any() else 0.0,
                float(depth[solid].max()) if solid.any() else 0.0)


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
    outcomes = [PersonOutcome(waypoints=np.asarray(p.waypoints, dtype=np.float64).reshape(-1, 2)) for p in people]
    state = _Traffic(people, params.traffic)
    for p in people:
        p.controller.reset(model, data, p.idx, p.seat, np.asarray(p.waypoints, dtype=np.float64).reshape(-1, 2))
    names: list[str] = []
    frames_q, frames_t, frames_pelvis, frames_sub = [], [], [], []
    check_every = max(1, int(round(CONTROL_HZ / params.traffic.check_hz)))
    n_steps = int(round(params.duration_s * CONTROL_HZ))
    max_pp = max_pf = last_pp = last_pf = 0.0
    done_at: float | None = None
    start_wall, t0 = time.perf_counter(), float(data.time)

    def record() -> None:
        frames_q.append(data.qpos.copy())
        frames_t.append(float(data.time) - t0)
        frames_pelvis.append(np.array([data.xpos[p.idx.pelvis_body] for p in people]).reshape(-1, 3))
        frames_sub.append([_name_id(names, p.controller.subtask) for p in people])

    record()
    prev_xy = np.array([data.xpos[p.idx.pelvis_body][:2] for p in people]).reshape(-1, 2)
    steps = 0
    for step in range(n_steps):
        for p in people:
            data.ctrl[p.idx.actuators] = p.controller.act(model, data, p.idx)
        mujoco.mj_step(model, data, nstep=n_sub)
        steps += n_sub
        t = float(data.time) - t0
        geoms = np.array(data.contact.geom[:data.ncon], dtype=np.int64).reshape(-1, 2)
        points = np.array(data.contact.pos[:data.ncon]).reshape(-1, 3)
        last_pp, last_pf = contacts.depths(geoms, np.array(data.contact.dist[:data.ncon]))
        max_pp, max_pf = max(max_pp, last_pp), max(max_pf, last_pf)
        for k, (p, det, out) in enumerate(zip(people, detectors, outcomes)):
            pelvis = data.xpos[p.idx.pelvis_body]
            touching = on_seat(geoms, points, p.idx.pelvis_geoms, p.seat_geoms, p.seat, params.success)
            if det.update(t, touching) and not out.success:
                out.success, out.time_to_sit = True, det.time_to_sit
            out.min_dist = min(out.min_dist, float(np.linalg.norm(pelvis - p.seat.center)))
            if out.fell_at is None and pelvis[2] < params.fall_height and not touching:
                out.fell_at = t
            name = p.controller.subtask
            if not out.subtasks or out.subtasks[-1] != name:
                out.subtasks.append(name)
                out.subtask_starts.append(round(t - CTRL_DT, 4))
            out.walked_m += float(np.linalg.norm(pelvis[:2] - prev_xy[k]))
            prev_xy[k] = pelvis[:2]
        if (step + 1) % check_every == 0:
            state.check(model, data, t, outcomes, space)
        record()
        if on_progress is not None:
            on_progress(t)
        if params.stop_when_seated and all(o.success for o in outcomes):
            done_at = t if done_at is None else done_at
            if t - done_at >= params.linger_s:
                break
    state.finish(float(data.time) - t0, outcomes)
    for p, out in zip(people, outcomes):
        out.final_xy = np.array(data.xpos[p.idx.pelvis_body][:2])
    return SimResult(time=np.array(frames_t), qpos=np.array(frames_q), fps=float(CONTROL_HZ),
                     pelvis=np.array(frames_pelvis), subtask=np.array(frames_sub, dtype=np.int16),
                     subtask_names=names, people=outcomes, max_penetration_people=max_pp,
                     max_penetration_furniture=max_pf, final_penetration_people=last_pp,
                     final_penetration_furniture=last_pf, physics_steps=steps,
                     wall_s=time.perf_counter() - start_wall)


def _name_id(names: list[str], name: str) -> int:
    if name not in names:
        names.append(name)
    return names.index(name)


class _Traffic:
    """The traffic rule's state across checks (see ``traffic``): who waits since when, detours."""

    def __init__(self, people: Sequence[Person], params: traffic.TrafficParams) -> None:
        self.people, self.params = people, params
        n = len(people)
        self.next = np.zeros(n, dtype=np.int64)
        self.waiting_since: list[float | None] = [None] * n
        self.last_try = np.full(n, -np.inf)
        self.ignore: list[set[int]] = [set() for _ in range(n)]
        self.ignore_until = np.full(n, -np.inf)

    def check(self, model: mujoco.MjModel, data: mujoco.MjData, t: float, outcomes: list[PersonOutcome],
              space: FreeSpace | None) -> None:
        xy = np.array([data.xpos[p.idx.pelvis_body][:2] for p in self.people]).reshape(-1, 2)
        moving = np.array([not o.success and o.fell_at is None for o in outcomes])
        for i, (p, out) in enumerate(zip(self.people, outcomes)):
            if not moving[i]:
                self._set_waiting(i, False, t, out)
                continue
            self.next[i] = traffic.next_waypoint(xy[i], out.waypoints, self.next[i], self.params)
            heading = out.waypoints[self.next[i]] - xy[i] if len(out.waypoints) else np.zeros(2)
            if np.linalg.norm(heading) < self.params.reach:
                heading = np.zeros(2)  # arrived: turning and sitting, nobody to yield to
            ignore = self.ignore[i] if t < self.ignore_until[i] else set()
            block = [j for j in traffic.blockers(i, xy, heading, moving, self.params) if j not in ignore]
            if not block:
                self._set_waiting(i, False, t, out)
                continue
            self._set_waiting(i, True, t, out)
            if space is not None and t - max(self.waiting_since[i], self.last_try[i]) >= self.params.replan_after_s:
                self.last_try[i] = t
                self._detour(i, xy, block, moving, space, t, out)

    def _detour(self, i: int, xy: np.ndarray, block: list[int], moving: np.ndarray, space: FreeSpace,
                t: float, out: PersonOutcome) -> None:
        keep = self.params.blocker_radius + space.params.body_radius
        seated = [j for j in range(len(self.people)) if j != i and not moving[j]]
        discs = [Disc(center=tuple(xy[j]), radius=keep) for j in sorted(set(block) | set(seated))]
        found = route(space, xy[i], front_point(self.people[i].seat), blocked=discs)
        if found is None:
            return
        out.waypoints, out.replans = found.waypoints, out.replans + 1
        self.next[i] = 0
        self.people[i].controller.set_waypoints(found.waypoints)
        self.ignore[i], self.ignore_until[i] = set(block), t + self.params.replan_after_s
        self._set_waiting(i, False, t, out)

    def _set_waiting(self, i: int, waiting: bool, t: float, out: PersonOutcome) -> None:
        since = self.waiting_since[i]
        if waiting == (since is not None):
            return
        if waiting:
            self.waiting_since[i] = t
        else:
            out.waited_s += t - since
            self.waiting_since[i] = None
        ctrl = self.people[i].controller
        if isinstance(ctrl, SupportsWaiting):
            ctrl.set_waiting(waiting)

    def finish(self, t: float, outcomes: list[PersonOutcome]) -> None:
        """Close open waits at the end time ``t`` (seconds)."""
        for i, out in enumerate(outcomes):
            if self.waiting_since[i] is not None:
                out.waited_s += t - self.waiting_since[i]
                self.waiting_since[i] = None
