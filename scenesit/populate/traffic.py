"""Who waits for whom, and when to walk around: the traffic rule between people.

Rule (checked at ``TrafficParams.check_hz``): person i is *blocked* while some person j with a lower id
who is still on their way (not yet on their seat), or anyone standing still (waiting for their turn,
``turns``, stopped for someone else, or fallen), is within ``yield_radius`` of i's pelvis and ahead of
i (within ``cone_deg`` of i's direction to its next waypoint). Blocked only by people standing still,
i walks round them at once: a path on the grid that keeps ``blocker_radius`` plus i's body radius away
from each person who blocks it, from the legs of those seated and from every body part of those fallen
(``obstacles``). Otherwise, or when there is no such path, i stops and waits, and after
``replan_after_s`` of waiting tries that detour again each ``replan_after_s``. Ids order those under
way; two people stopped for each other (no detour for either) stay so until one finds a way round: a
walker that only a lower id stopped for would otherwise walk into them (in a generated room, two walkers
meeting head-on both fell).

Waiting reaches the controller through ``set_waiting`` when it has one (``SupportsWaiting``);
a re-plan through ``set_waypoints``. ``blockers`` and ``next_waypoint`` are the rule as pure
functions; ``Traffic`` keeps its state through a run (the simulation loop calls it).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import mujoco
import numpy as np

from scenesit.populate.controller import SupportsWaiting
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.planner import Disc
from scenesit.populate.seating import approach_route
from scenesit.schema import Seat

if TYPE_CHECKING:
    from scenesit.populate.simulate import Person, PersonOutcome


@dataclass(frozen=True)
class TrafficParams:
    """Traffic rule settings."""

    yield_radius: float = 1.0  # metres between pelvises within which the higher id waits
    cone_deg: float = 60.0  # degrees either side of the walking direction that count as ahead
    replan_after_s: float = 2.0  # seconds of waiting before a detour is planned
    blocker_radius: float = 0.3  # metres kept around a blocking person's pelvis (plus body radius)
    check_hz: float = 2.0  # how often the rule runs, per second of simulated time
    reach: float = 0.3  # metres from a waypoint at which it counts as passed


def blockers(i: int, positions_xy: np.ndarray, heading_xy: np.ndarray, moving: np.ndarray,
             params: TrafficParams = TrafficParams(), standing: np.ndarray | None = None) -> list[int]:
    """Ids of the people person ``i`` must yield to now.

    Args:
        i: the person.
        positions_xy: (n, 2) float64 pelvis xy of everyone, world frame, metres.
        heading_xy: (2,) float64 i's walking direction, world frame (need not be unit; zero: i is
            not walking and yields to nobody).
        moving: (n,) bool: who is still on their way (not seated, not given up).
        params: the rule's settings.
        standing: (n,) bool: who stands still (waiting for their turn, ``turns``, stopped for someone, or
            fallen; those fallen count only when ``moving`` includes them): they block whatever their id
            (None: nobody).
    """
    positions_xy = np.asarray(positions_xy, dtype=np.float64).reshape(-1, 2)
    norm = float(np.linalg.norm(heading_xy))
    if norm < 1e-9:
        return []
    direction = np.asarray(heading_xy, dtype=np.float64) / norm
    cos_cone = np.cos(np.radians(params.cone_deg))
    out = []
    for j in range(len(positions_xy)):
        if j == i or not moving[j] or (j > i and (standing is None or not standing[j])):
            continue
        rel = positions_xy[j] - positions_xy[i]
        dist = float(np.linalg.norm(rel))
        if dist < params.yield_radius and (dist < 1e-9 or rel @ direction / dist >= cos_cone):
            out.append(j)
    return out


SEATED_LEGS = 0.3
"""Metres in front of a seated person's pelvis, along their seat's forward direction, where the keep-out
disc round them is centred: their knees and feet reach about 0.6 m out, so a disc at the pelvis let the
walk across a sofa's front pass through a neighbour's legs."""


def keep_out(points_xy: Sequence[np.ndarray], space: FreeSpace, params: TrafficParams = TrafficParams()) -> list[Disc]:
    """Keep-out discs round people (pelvis xy (2,) each, world metres; for someone seated, ``seated_point``):
    ``blocker_radius`` plus the grid's body radius, so a path planned past them keeps a body clear."""
    keep = params.blocker_radius + space.params.body_radius
    return [Disc(center=tuple(np.asarray(xy, dtype=np.float64)[:2]), radius=keep) for xy in points_xy]


def seated_point(pelvis_xy: np.ndarray, seat: Seat) -> np.ndarray:
    """(2,) world xy, metres: where the keep-out disc of someone seated on ``seat`` goes (``SEATED_LEGS``)."""
    return np.asarray(pelvis_xy, dtype=np.float64)[:2] + SEATED_LEGS * np.asarray(seat.forward, dtype=np.float64)[:2]


LYING_MARGIN = 0.1
"""Metres kept (besides the grid's body radius) from each body part of someone lying on the floor: a disc
round the pelvis alone left the legs and head of a fallen person on the next walker's path (in 6 generated
rooms, 4 people set off after a fall and walked into the body)."""


def obstacles(i: int, data: mujoco.MjData, people: Sequence[Person], outcomes: Sequence[PersonOutcome],
              space: FreeSpace, params: TrafficParams = TrafficParams(), standing: Sequence[int] = ()) -> list[Disc]:
    """Keep-out discs for planning person ``i``'s path among the others now: round the legs of those seated
    (``seated_point``) and the pelvis of those in ``standing`` (``keep_out``), and round every body part of
    those fallen (``LYING_MARGIN``)."""
    centres, lying = [], []
    for j, (q, o) in enumerate(zip(people, outcomes)):
        pelvis = data.xpos[q.idx.pelvis_body]
        if j == i:
            continue
        if o.success:
            centres.append(seated_point(pelvis, q.seat))
        elif o.fell_at is not None:
            lying.extend(data.geom_xpos[q.idx.geoms, :2])
        elif j in standing:
            centres.append(np.array(pelvis[:2]))
    lie = space.params.body_radius + LYING_MARGIN
    return keep_out(centres, space, params) + [Disc(center=tuple(xy), radius=lie) for xy in lying]


def next_waypoint(position_xy: np.ndarray, waypoints: np.ndarray, current: int,
                  params: TrafficParams = TrafficParams()) -> int:
    """Index of the waypoint a person heads for: ``current``, advanced past those within ``reach``.

    Args:
        position_xy: (2,) pelvis xy, world frame, metres.
        waypoints: (k, 2) the person's path, world frame, metres.
        current: the index it headed for so far.
    """
    k = int(current)
    while k < len(waypoints) - 1 and np.linalg.norm(waypoints[k] - position_xy) < params.reach:
        k += 1
    return k


class Traffic:
    """The rule's state across a run: who waits since when, where each heads, detours taken.

    ``people`` are ``simulate.Person`` (their ``idx``, ``seat`` and ``controller`` are read);
    ``check`` updates the ``simulate.PersonOutcome`` of each (``waypoints``, ``waited_s``, ``replans``).
    """

    def __init__(self, people: Sequence[Person], params: TrafficParams) -> None:
        self.people, self.params = people, params
        n = len(people)
        self.next = np.zeros(n, dtype=np.int64)
        self.waiting_since: list[float | None] = [None] * n
        self.last_try = np.full(n, -np.inf)
        self.ignore: list[set[int]] = [set() for _ in range(n)]
        self.ignore_until = np.full(n, -np.inf)

    def check(self, model: mujoco.MjModel, data: mujoco.MjData, t: float, outcomes: list[PersonOutcome],
              space: FreeSpace | None, active: np.ndarray | None = None) -> None:
        """Apply the rule at time ``t`` (seconds). ``active``: (n,) bool, who is under way (None: everyone);
        the others stand still (waiting for their turn, ``turns``): they block, but are not told to wait."""
        xy = np.array([data.xpos[p.idx.pelvis_body][:2] for p in self.people]).reshape(-1, 2)
        moving = np.array([not o.success and o.fell_at is None for o in outcomes])
        fallen = np.array([not o.success and o.fell_at is not None for o in outcomes])
        halted = np.array([w is not None for w in self.waiting_since])   # stopped for someone else
        still = fallen | halted | (False if active is None else ~np.asarray(active, dtype=bool))
        for i, (p, out) in enumerate(zip(self.people, outcomes)):
            if active is not None and not active[i]:
                continue
            if not moving[i]:
                self._set_waiting(i, False, t, out)
                continue
            self.next[i] = next_waypoint(xy[i], out.waypoints, self.next[i], self.params)
            heading = out.waypoints[self.next[i]] - xy[i] if len(out.waypoints) else np.zeros(2)
            if np.linalg.norm(heading) < self.params.reach:
                heading = np.zeros(2)  # arrived: turning and sitting, nobody to yield to
            ignore = self.ignore[i] if t < self.ignore_until[i] else set()
            block = [j for j in blockers(i, xy, heading, moving | fallen, self.params, still) if j not in ignore]
            if not block:
                self._set_waiting(i, False, t, out)
                continue
            fixed = all(still[j] for j in block) and t - self.last_try[i] >= self.params.replan_after_s
            if space is not None and fixed:   # someone lying, waiting their turn or stopped: round them at once
                self.last_try[i] = t
                if self._detour(i, data, xy, block, outcomes, space, t, out):
                    continue
            self._set_waiting(i, True, t, out)
            if space is not None and t - max(self.waiting_since[i], self.last_try[i]) >= self.params.replan_after_s:
                self.last_try[i] = t
                self._detour(i, data, xy, block, outcomes, space, t, out)

    def _detour(self, i: int, data: mujoco.MjData, xy: np.ndarray, block: list[int], outcomes: list[PersonOutcome],
                space: FreeSpace, t: float, out: PersonOutcome) -> bool:
        """Re-plan person i round those blocking it, those seated (their legs) and those fallen; False: no way."""
        discs = obstacles(i, data, self.people, outcomes, space, self.params, standing=block)
        found = approach_route(space, xy[i], self.people[i].seat, blocked=discs)
        if found is None:
            return False
        out.waypoints, out.replans = found.waypoints, out.replans + 1
        self.next[i] = 0
        self.people[i].controller.set_waypoints(found.waypoints)
        self.ignore[i], self.ignore_until[i] = set(block), t + self.params.replan_after_s
        self._set_waiting(i, False, t, out)
        return True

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
