"""How the scripted hierarchy approaches a seat: the front point, the legs round the seat, the rules.

One rule set serves both places it runs: ``evaluate`` (batched, procedural chairs, no room) and
``hierarchy.ScriptedHierarchy`` (one person in any scene, ``populate-room`` and ``scenesit sit``).
Both decide at the meta controller's 2 Hz (``meta.DECISION_STEPS``), so the baseline is the same
wherever it is measured.

- The front point: ``front_distance(depth)`` in front of the seat centre, ``LEG_CLEARANCE`` clear of
  the seat's front edge.
- The last leg runs across the seat's front from a corner ``CORNER`` metres to one side of the front
  point, so a quarter turn (the turn clips are 90 degrees) ends facing the seat's forward direction:
  left when coming from the seat's left (+v), right from its right. The legs to the corner go round
  the seating object's footprint (``legs_round``), and of the two sides the one with the cheaper path
  wins (``path_cost``: its length plus the walk's right turns, which the shipped walk does badly).
- Walk targets are pursuit points ``LOOKAHEAD`` metres along the legs (the last leg extended past its
  end): the walk policy sees only the target's direction, and its training targets were 3-5 m away,
  so a near waypoint's direction swinging round would be new to it.
- The walk hands over to the turn (or first to ``stop``, a recovery subtask beyond the paper, whose
  clip ends standing still) ``HANDOVER`` metres before the front point (its momentum carries it on),
  or level with it within ``PASS`` of the leg's line; past it, it walks back to the point.
- After the turn clip, sit when facing within ``FACING_TOL`` of the seat's forward direction, else
  turn the shorter way, unless that is the turn just done (chosen again, a subtask goes on from its
  clip's end rather than restart, as the meta controller's choices do): then sit.
- Given the seat's centre, before sitting it steps back once (``step-back``, a recovery subtask beyond
  the paper) when the seat lies more than ``BACK_TRIGGER`` further behind than the sit clip's start.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from scenesit.control.reference import angle_diff
from scenesit.motion.authored import StopParams, WalkParams

LEG_CLEARANCE = 0.25
"""The last leg runs this far in front of the seat's front edge, metres: a body walking sideways past the
seat (torso and hands about 0.15 m toward it; the arms swing along the leg) and the walk's drift off
its line (about 0.1 m) clear the seat, and the sit that follows starts close to where its clip does."""
CORNER = 1.0
"""The last leg starts this far beyond the seating object's side, metres: long enough for the walk to
settle on the leg's line (passing the corner within ``PASS``) before it hands over (with stop, 0.9 m
before the front point)."""
PASS = 0.5
"""A waypoint before the last counts as passed within this, metres."""
HANDOVER = 0.45
"""The walk ends this close to the front point, metres (straight into a turn)."""
STOP_TRAVEL = StopParams().final_x
"""The stop clip's travel, metres: with ``stop``, the walk ends this far before the front point."""
DECISION_TRAVEL = 0.5 * WalkParams().speed * 0.5
"""Half the walk's travel between two 2 Hz decisions, metres: handing over when this much short of the
mark centres the error the decision times leave (+- 0.28 m instead of 0 to 0.55 m late)."""
LOOKAHEAD = 1.2
"""Pursuit distance along the legs, metres."""
FACING_TOL = math.radians(40.0)
"""Sit when the heading is within this of the seat's forward direction, radians."""
BACK_TRIGGER = 0.3
"""With ``step_back``: before sitting, step back once when the seat lies more than this further behind
than the sit clip's start puts it, metres (``banks.seat_relative``; sit succeeded from 71 % of the
chain's hand-overs within 0-0.3 m, 42 % at 0.3-0.45 m, 9 % beyond)."""
TURNS = ("left-turn", "right-turn")


def seat_axes(forward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(forward (2,), left (2,)) unit axes of a seat's frame from its forward direction (2+,): u along
    the way a seated person faces, v to their left."""
    f = np.asarray(forward, dtype=np.float64)[:2]
    return f, np.array([-f[1], f[0]])


def _ahead(center: np.ndarray, forward: np.ndarray, distance: float) -> np.ndarray:
    """(2,) world xy ``distance`` metres in front of a seat centre."""
    return np.asarray(center, dtype=np.float64)[:2] + distance * seat_axes(forward)[0]


def front_distance(seat_depth: float) -> float:
    """Metres from the seat centre to its front point, along the seat's forward direction: where the
    walk ends and the turn begins, ``LEG_CLEARANCE`` in front of the seat's front edge (about 0.17 m
    beyond where the sit clip starts, ``tasks.sit.start_distance``; the sit after a turn trains from
    such distances)."""
    return 0.5 * float(seat_depth) + LEG_CLEARANCE


def front_point(center: np.ndarray, forward: np.ndarray, seat_depth: float) -> np.ndarray:
    """(2,) world xy, metres: where the walk ends for a seat (centre (2+,), forward (2+,) unit)."""
    return _ahead(center, forward, front_distance(seat_depth))


def sit_ready_point(center: np.ndarray, forward: np.ndarray, seat_depth: float) -> np.ndarray:
    """(2,) world xy, metres: where the sit clip starts for a seat (``tasks.sit.start_distance`` in front
    of its centre), for a person placed ready to sit."""
    from scenesit.control.tasks.sit import start_distance
    return _ahead(center, forward, start_distance(seat_depth))


def corner_point(center: np.ndarray, forward: np.ndarray, seat_depth: float, side: float,
                 reach: float) -> np.ndarray:
    """(2,) world xy: the start of the last leg, on the seat's left (``side`` +1) or right (-1), ``reach``
    metres being how far the seating object extends from the seat centre on that side."""
    return front_point(center, forward, seat_depth) + side * (reach + CORNER) * seat_axes(forward)[1]


def turn_for_side(side: float) -> str:
    """The quarter turn that faces the seat's forward direction after walking the last leg from ``side``."""
    return "left-turn" if side > 0 else "right-turn"


CLEAR = 0.5
"""The legs keep this far from the seating object's sides and back, metres (half a body's width plus the
arms' swing and the walk's drift off its line)."""


def _blocked(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the segment a -> b (seat frame, (2,) each) passes through the open box lo < p < hi."""
    t = np.linspace(0.0, 1.0, 65)[:, None]
    p = a + t * (b - a)
    return bool(np.any(np.all((p > lo + 1e-6) & (p < hi - 1e-6), axis=1)))


def legs_round(pos: np.ndarray, center: np.ndarray, forward: np.ndarray, seat_depth: float, sides: np.ndarray,
               back: float, side: float) -> list[np.ndarray]:
    """Waypoints (2,) each from ``pos`` to the front point in open floor round a lone seating object.

    The shortest path to the last leg's corner (``corner_point``) that keeps out of the object's footprint
    grown by ``CLEAR`` at its sides and back (seat frame: u from ``back - CLEAR``, ``back`` its rearmost u,
    metres, negative, to just short of the last leg; v from ``-(sides[0] + CLEAR)`` to ``sides[1] + CLEAR``,
    ``sides`` (2,) how far the object extends from the seat centre to the seat's right and left, metres:
    a bench's end place has its bench on one side only), through that box's corners when the straight way
    is blocked; then the front point.
    """
    f, lat = seat_axes(forward)
    c = np.asarray(center, dtype=np.float64)[:2]
    frame = np.stack([f, lat])                                  # world offset -> (u, v)
    right, left = float(sides[0]), float(sides[1])
    lo = np.array([back - CLEAR, -(right + CLEAR)])
    hi = np.array([front_distance(seat_depth) - 0.05, left + CLEAR])
    goal = frame @ (corner_point(c, f, seat_depth, side, left if side > 0 else right) - c)
    nodes = [frame @ (np.asarray(pos, dtype=np.float64)[:2] - c), goal,
             *(np.array([u, v]) for u in (lo[0], hi[0]) for v in (lo[1], hi[1]))]
    # a start inside the grown box need only keep out of the footprint itself on its first leg
    first = (lo + [CLEAR, CLEAR], hi - [0.0, CLEAR]) if np.all((nodes[0] > lo) & (nodes[0] < hi)) else (lo, hi)
    # Dijkstra over the start, the goal and the box's corners (six nodes)
    dist, prev, todo = {0: 0.0}, {}, set(range(len(nodes)))
    while todo:
        k = min(todo, key=lambda n: dist.get(n, np.inf))
        todo.discard(k)
        if k == 1 or k not in dist:
            break
        for m in todo:
            if not _blocked(nodes[k], nodes[m], *(first if k == 0 else (lo, hi))):
                d = dist[k] + float(np.linalg.norm(nodes[m] - nodes[k]))
                if d < dist.get(m, np.inf):
                    dist[m], prev[m] = d, k
    path, k = [], 1
    while k in prev:  # the goal is always reachable: the corners see each other round the box
        path.append(nodes[k])
        k = prev[k]
    legs = [c + u * f + v * lat for u, v in reversed(path)]
    return legs + [front_point(c, f, seat_depth)]


RIGHT_TURN_COST = 2.0
"""Metres of path one radian of walking right turn costs when choosing the side to approach from: the
shipped walk turns toward a target 90-150 degrees to its left (about 70 degrees in 2 s) but hardly toward
one 150 degrees to its right (0-15 degrees in 2 s), and a walk that turns right onto the last leg overruns
the corner toward the seat."""


def path_cost(pos: np.ndarray, yaw: float | None, legs: list[np.ndarray]) -> float:
    """Metres: the length of the path from ``pos`` (2,) heading ``yaw`` (radians; None: toward the first
    waypoint) through ``legs`` ((2,) each), plus ``RIGHT_TURN_COST`` per radian of right turn along it
    (the heading changes at each waypoint)."""
    pts = [np.asarray(pos, dtype=np.float64)[:2], *(np.asarray(p, dtype=np.float64)[:2] for p in legs)]
    heading, cost = yaw, 0.0
    for a, b in zip(pts[:-1], pts[1:]):
        d = b - a
        length = float(np.linalg.norm(d))
        cost += length
        if length > 1e-6:
            new = math.atan2(d[1], d[0])
            if heading is not None:
                cost += RIGHT_TURN_COST * max(0.0, -float(angle_diff(new, heading)))
            heading = new
    return cost


def advance(pos: np.ndarray, legs: list[np.ndarray]) -> np.ndarray | None:
    """Drop from ``legs`` (in place) the waypoints before the last that ``pos`` (2,) has come within
    ``PASS`` of; returns the last one dropped (None: none)."""
    passed = None
    while len(legs) > 1 and np.linalg.norm(np.asarray(pos)[:2] - legs[0]) < PASS:
        passed = legs.pop(0)
    return passed


def path_left(pos: np.ndarray, legs: list[np.ndarray]) -> float:
    """Metres from ``pos`` (2,) through ``legs`` to their end."""
    pts = [np.asarray(pos, dtype=np.float64)[:2], *legs]
    return float(sum(np.linalg.norm(b - a) for a, b in zip(pts[:-1], pts[1:])))


def pursuit_point(pos: np.ndarray, legs: list[np.ndarray], lookahead: float = LOOKAHEAD) -> np.ndarray:
    """(2,) the walk target ``lookahead`` metres on along the path from ``pos`` through ``legs``, the last
    leg extended past its end."""
    pts = [np.asarray(pos, dtype=np.float64), *[np.asarray(p, dtype=np.float64) for p in legs]]
    left = lookahead
    for k, (a, b) in enumerate(zip(pts[:-1], pts[1:])):
        seg = float(np.linalg.norm(b - a))
        if seg >= left or k == len(pts) - 2:
            return a + left * (b - a) / max(seg, 1e-9)
        left -= seg
    return pts[-1]


def seat_offset(pos: np.ndarray, yaw: float, seat_center: np.ndarray, sit_distance: float) -> tuple[float, float]:
    """(how much further behind the heading than ``sit_distance`` the seat centre lies, how far to the
    left), metres, for a person at ``pos`` (2+,) world xy heading ``yaw`` (radians)."""
    rel = np.asarray(seat_center, dtype=np.float64)[:2] - np.asarray(pos, dtype=np.float64)[:2]
    ahead = math.cos(yaw) * rel[0] + math.sin(yaw) * rel[1]
    left = -math.sin(yaw) * rel[0] + math.cos(yaw) * rel[1]
    return -ahead - sit_distance, left


STEER_GAIN = 2.0
"""The walk target's azimuth is this many times the heading error to the pursuit point (clipped)."""
STEER_MAX = math.radians(150.0)


def steer(pos: np.ndarray, yaw: float, aim: np.ndarray) -> np.ndarray:
    """(2,) the walk target that turns the walker toward ``aim`` (2,): the heading error amplified by
    ``STEER_GAIN`` (the walk policy turns less than the target's azimuth asks, and its turning circle
    is wide), 2 m out."""
    d = np.asarray(aim, dtype=np.float64) - np.asarray(pos, dtype=np.float64)
    err = float(angle_diff(math.atan2(d[1], d[0]), yaw))
    az = yaw + float(np.clip(STEER_GAIN * err, -STEER_MAX, STEER_MAX))
    return np.asarray(pos, dtype=np.float64) + 2.0 * np.array([math.cos(az), math.sin(az)])


@dataclass
class ScriptedRules:
    """One person's walk -> turn -> sit rules, asked once per decision (2 Hz).

    Args:
        legs: waypoints (2,) world xy to the front point (the last one).
        seat_yaw: the seat's forward direction, radians.
        turns: the turn subtasks it may use.
        stop: stop walking before turning (a turn from standing runs its stage-1 policy).
    """

    legs: list[np.ndarray]
    seat_yaw: float
    turns: tuple[str, ...] = TURNS
    stop: bool = False
    """Come to a standstill (the stop subtask) between the walk and the turn."""
    seat_center: np.ndarray | None = None
    """(2+,) world xy of the seat centre: with it, the rules may step back before sitting."""
    sit_distance: float = 0.0
    """How far in front of the seat centre the sit clip starts, metres (``tasks.sit.start_distance``)."""
    phase: str = field(default="walk")
    """walk, stop, turn, step-back or sit."""
    _from: np.ndarray | None = field(default=None, repr=False)
    """Where the current leg started (the last waypoint passed; the first position seen)."""

    def set_legs(self, legs: list[np.ndarray]) -> None:
        """Re-plan: new waypoints (2,) each, the last the front point; the next leg starts where the
        person is at the next decision."""
        self.legs = [np.asarray(p, dtype=np.float64) for p in legs]
        self._from = None

    def _leg_frame(self, pos: np.ndarray) -> tuple[float, float]:
        """(metres still to go along the last leg, metres off its line) at ``pos``."""
        end = self.legs[0]
        d = end - self._from
        d = d / max(float(np.linalg.norm(d)), 1e-9)
        rel = end - np.asarray(pos, dtype=np.float64)
        return float(rel @ d), float(abs(rel[0] * d[1] - rel[1] * d[0]))

    def _arrived(self, pos: np.ndarray) -> bool:
        """Within ``HANDOVER`` (with stop: ``STOP_TRAVEL``) of the front point, or that close along the
        last leg and within ``PASS`` of its line: a walk that misses the point by a little still hands
        over instead of walking on past it."""
        to_go, off = self._leg_frame(pos)
        handover = (STOP_TRAVEL if self.stop else HANDOVER) + DECISION_TRAVEL
        return bool(np.linalg.norm(pos - self.legs[0]) < handover or (abs(to_go) < handover and off < PASS))

    def _overshot(self, pos: np.ndarray) -> bool:
        """Past the front point's line along the last leg (the pursuit target would lead on away)."""
        return self._leg_frame(pos)[0] < 0.0

    def decide(self, pos: np.ndarray, yaw: float, running: str, clock: int, clip_steps: int
               ) -> tuple[str, np.ndarray | None]:
        """The subtask for the next decision and, for walk, its target (2,) world xy.

        Args:
            pos: (2,) root xy, world metres; yaw: heading, radians.
            running: the subtask running now ("" before the first); clock: its control steps so far.
            clip_steps: the running subtask's clip length, control steps.
        """
        if self.phase == "walk":
            if self._from is None:
                self._from = np.asarray(pos, dtype=np.float64).copy()
            passed = advance(pos, self.legs)
            if passed is not None:
                self._from = passed
            if not self.legs or (len(self.legs) == 1 and self._arrived(pos)):
                self.phase = "stop" if self.stop and running == "walk" else "turn"   # standing: no stop
            elif len(self.legs) == 1 and self._overshot(pos):
                return "walk", steer(pos, yaw, self.legs[0])   # back to the front point, not on past it
            else:
                return "walk", steer(pos, yaw, pursuit_point(pos, self.legs))
        if self.phase == "stop":
            if running != "stop" or clock < clip_steps - 1:
                return "stop", None
            self.phase = "turn"
        if self.phase == "turn":
            if running in self.turns and clock < clip_steps - 1:
                return running, None
            diff = float(angle_diff(self.seat_yaw, yaw))
            want = "left-turn" if diff > 0 else "right-turn"
            want = want if want in self.turns else self.turns[0]
            if abs(diff) > FACING_TOL and want != running:  # a subtask chosen again would not restart its clip
                return want, None
            self.phase = "step-back" if self._too_far(pos, yaw) else "sit"
        if self.phase == "step-back":
            if running != "step-back" or clock < clip_steps - 1:
                return "step-back", None
            self.phase = "sit"   # once: chosen again, step-back would not restart its clip
        return "sit", None

    def _too_far(self, pos: np.ndarray, yaw: float) -> bool:
        """Whether the seat lies more than ``BACK_TRIGGER`` further behind than the sit clip's start."""
        if self.seat_center is None:
            return False
        return seat_offset(pos, yaw, self.seat_center, self.sit_distance)[0] > BACK_TRIGGER
