"""The subtask policies driven in any scene, and the rule-timed walk -> turn -> sit controller.

``SubtaskDriver`` runs one shipped subtask policy for one humanoid of any MuJoCo scene: it builds the
subtask's observation from that humanoid (``features``), keeps the subtask's reference clock, and
returns PD targets (reference pose + the policy's residual). The same observation and action layouts
as in training (``tasks``), so the policies see nothing new.

``HierarchicalController`` is the whole hierarchy for one person in any scene (a ``PersonController``
for ``populate-room`` and ``scenesit sit``): at 2 Hz its meta level picks the subtask and the walk
target, as in ``meta.MetaEnv`` and ``scenesit evaluate``; the meta level is either the scripted rules
of ``approach`` (``ScriptedHierarchy``: the paper's fixed-order baseline walk -> turn -> sit; walk the
waypoints by pursuit, a quarter turn at the seat's front point to face the seat's forward direction,
sit) or the learned meta policy (``LearnedHierarchy``). Told to wait while walking, it stops (the
stop policy, holding its final standing frame; at least until that clip ends) and walks on from a
standstill afterwards. The learned meta controller (issue 8) replaces these
rules with a policy choosing the subtask and the walk target at 2 Hz.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from scenesit.control.approach import ScriptedRules, advance, seat_offset
from scenesit.control.features import chair_feature, proprioception, walk_goal_feature
from scenesit.control.meta import DECISION_STEPS, plan_feature
from scenesit.control.meta import SUBTASKS as META_SUBTASKS
from scenesit.control.policy import Policy, load_policy, meta_stand_ins
from scenesit.control.reference import Reference, angle_diff, to_heading
from scenesit.control.sequencing import policy_name, shipped_policy
from scenesit.control.tasks import turn
from scenesit.control.tasks.sit import start_distance
from scenesit.motion.rotations import heading
from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex


class SubtaskDriver:
    """One subtask policy for one humanoid: observation, reference clock, PD targets.

    Args:
        policy: a shipped policy (``load_policy(name)``); its name is the subtask.
    """

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.name = policy.metadata.get("subtask", policy.name.removesuffix("-stage1"))
        self.ref = Reference.load(self.name)
        self.t = 0
        self.heading0 = 0.0   # a turn's: the heading where this turn began (its goal)

    def restart(self) -> None:
        """Start the subtask's reference clock from 0 (a new subtask episode)."""
        self.t = 0

    def observe(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, *,
                seat: Seat | None = None, target_xy: np.ndarray | None = None) -> np.ndarray:
        """The policy's observation for this humanoid now (sizes as in ``tasks``)."""
        obs = proprioception(model, data, idx)
        if self.name in ("left-turn", "right-turn"):
            if self.t == 0:
                self.heading0 = float(heading(data.qpos[idx.root_qpos + 3:idx.root_qpos + 7]))
            qpos = data.qpos[idx.root_qpos:idx.root_qpos + 7][None]
            qvel = data.qvel[idx.root_dof:idx.root_dof + 6][None]
            obs = np.concatenate([obs, turn.goal_feature(self.ref, qpos, qvel, np.array([self.heading0]),
                                                         self.ref.row(np.array([self.t])))[0]])
        elif self.name == "walk":
            obs = np.concatenate([obs, walk_goal_feature(model, data, idx, np.asarray(target_xy, dtype=np.float64))])
        elif self.name == "sit":
            yaw = math.atan2(seat.forward[1], seat.forward[0])
            obs = np.concatenate([obs, chair_feature(model, data, idx, seat.center, yaw)])
        return obs

    def act(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, **goal) -> np.ndarray:
        """(21,) PD targets for this control step; advances the clock."""
        residual = self.policy.act(self.observe(model, data, idx, **goal))[0]
        targets = self.ref.joints[self.ref.row(self.t + 1)] + np.clip(residual, -1.0, 1.0)
        self.t += 1
        lo, hi = model.actuator_ctrlrange[idx.actuators].T
        return np.clip(targets, lo, hi)


SIT_FACING_TOL = math.radians(45.0)
"""A learned meta's sit begun facing further than this off the seat's forward direction is turned into the
turn toward it. The sit trained from starts within 17 degrees (``tasks.sit``); in 20 generated rooms (seeds
3000-3019, ``meta-planned``) sits begun 45-90 degrees off seated 1 in 20 (beyond 90: 2 in 12) against 43 of
63 within 45. With the rule there, 49 of 118 people sat against 45 (seeds 3020-3039: 28 of 99 against 27): a
small gain, within run-to-run spread."""
SIT_REACH = 0.55
"""A learned meta's sit begun with the seat further than this (metres) behind where the sit clip starts
(``tasks.sit.start_distance``, ``approach.seat_offset``) is a step back first. In 10 generated rooms
(seeds 3000-3009, ``meta-planned``) the 8 sits begun 0.57 m or more short of the seat all fell, and those
begun 0.3-0.55 m short seated 13 of 17. ``evaluate`` runs the learned meta's choices as made: there (256 Easy
trials, seed 4000, the full model) both guards lowered success from 74.6 to 70.3 %, and a 0.3 m reach to 19.1 %.
Nor does the hierarchy replace the meta's walk target with the path's pursuit point (``approach.pursuit_point``):
in 6 generated rooms (``meta-planned``) that seated 2 of 31 people against 16, 26 of them falling, and the rules'
steered pursuit (``approach.steer``) while more than 1.5 m of path is left 4 of 14 against 9 in the first 3."""


class HierarchicalController:
    """meta -> subtask -> physics for one humanoid in any scene (a ``PersonController``).

    Every ``meta.DECISION_STEPS`` control steps (2 Hz) the meta level picks a subtask and, for walk, a
    target; between decisions the chosen subtask's policy runs on its own clock (restarted when the
    choice changes, as in ``meta.MetaEnv``). The meta level is the scripted rules (``approach``) or a
    learned meta policy, which sees the meta state (``meta.MetaEnv``: proprioception, chair feature and
    the plan over the waypoints given, ``meta.plan_feature``; a network trained on the paper's 57-d state
    the first 57) and returns ``[subtask index, target x, target y]`` (target in the heading frame, metres).

    Args:
        meta: "scripted", a shipped meta policy's name ("meta", "meta-planned", ...) or a meta ``Policy``.
        stop: the scripted rules stop walking before the turn (``approach``; off: with sit stage 4 the
            chain seated 41.0 % of Easy trials without it, 27.3 % with it). A wait always stops.
        step_back: the scripted rules step back before sitting when the seat lies too far behind
            (``approach.BACK_TRIGGER``).
        policies: subtask name -> policy; a subtask not given loads its shipped policy when first needed
            (``sequencing.shipped_policy``), so a person who only sits needs only a sit policy.
        sit_facing_tol: radians: a learned meta's sit chosen facing further than this off the seat's
            forward direction becomes the turn toward it (``SIT_FACING_TOL``; None: the choice as made,
            ``sit_reach`` too).
        sit_reach: metres: one chosen with the seat further than this behind where the sit clip starts
            becomes a step back (``SIT_REACH``).
        finish_clips: the step backs and turns the hierarchy starts play out: a learned meta's choice made
            while a step back (only ever the guard's) plays, or its turn chosen against the turn still playing,
            keeps the clip playing. Facing a seat's back, the full model switched turns at every decision (a
            generated room's stool: 24 switches in 12 s, each restarting a clip from its first frame) and never
            turned round; in the real room a bench place's sit became a step back 11 times, each cut off after
            one decision by the meta's turn, 1.0 m in front of the seat. Over the rooms of
            ``benchmarks.bench_populate`` (3-6 seats) 47 of 93 easy and 28 of 76 hard people sat with the rule,
            40 and 25 with its turns' part alone, 38 of 93 easy with neither; the real room (seeds 0-2) 6 of 9,
            3 of 9 with the turns' part.
    """

    def __init__(self, meta: str | Policy = "scripted", policies: dict[str, Policy] | None = None,
                 stop: bool = False, step_back: bool = False, sit_facing_tol: float | None = SIT_FACING_TOL,
                 sit_reach: float = SIT_REACH, finish_clips: bool = True) -> None:
        self.name = meta if isinstance(meta, str) else "meta"
        self.sit_facing_tol, self.sit_reach, self.finish_clips = sit_facing_tol, sit_reach, finish_clips
        self._meta = None if meta == "scripted" else (load_policy(meta) if isinstance(meta, str) else meta)
        self._stop, self._step_back = stop, step_back
        # a meta policy trained over stand-in subtask policies runs them (policies given here still win)
        self._given = {**(meta_stand_ins(self._meta) if self._meta is not None else {}), **dict(policies or {})}
        self._drivers: dict[str, SubtaskDriver] = {}
        self._subtask = ""
        self._target: np.ndarray | None = None
        self._rules = ScriptedRules([], 0.0)
        self._steps = 0
        self._waiting = False
        self._release = False   # told to go on while the wait's stop still plays
        self.seat: Seat | None = None
        self.history: list[str] = []

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, seat: Seat,
              waypoints: np.ndarray) -> None:
        """Start walking the path toward ``seat`` (the last waypoint: its front point)."""
        self.seat = seat
        self._rules = ScriptedRules([], math.atan2(seat.forward[1], seat.forward[0]), stop=self._stop,
                                    seat_center=np.asarray(seat.center)[:2].copy() if self._step_back else None,
                                    sit_distance=start_distance(float(seat.size[1])))
        self.set_waypoints(waypoints)
        self._waiting = self._release = False
        self._subtask, self._steps = "", 0
        self.history = []
        self._decide(model, data, idx)

    def set_waypoints(self, waypoints: np.ndarray) -> None:
        """Re-plan: (k, 2) world xy, metres; the last one is the spot in front of the seat."""
        self._rules.set_legs(list(np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)))

    def set_waiting(self, waiting: bool) -> None:
        """Wait while True (only while walking): the stop policy brings the person to a standstill and
        holds it (its clip ends standing). A wait ends only once the stop clip has played out
        (released earlier, the walk would restart from its first frame mid-stop: in rooms, people told
        to wait and go every half second fell); then the walk starts again from its clip's first
        frame, from a standstill."""
        waiting = bool(waiting) and self._subtask == "walk"
        if waiting and not self._waiting:
            self._driver("stop", after="walk").restart()
        self._release = self._waiting and not waiting
        if waiting or not self._release:
            self._waiting = waiting
        elif self._standing_still():
            self._end_wait()

    def _standing_still(self) -> bool:
        """The wait's stop has played out."""
        stop = self._driver("stop", after="walk")
        return stop.t >= stop.ref.n_steps - 1

    def _end_wait(self) -> None:
        self._waiting = self._release = False
        self._driver("walk").restart()

    @property
    def subtask(self) -> str:
        """The current subtask ("walk", "left-turn", "right-turn", "step-back", "sit", "stop" or "wait")."""
        return "wait" if self._waiting else self._subtask

    @property
    def walk_target(self) -> np.ndarray | None:
        """(2,) world xy, metres: the walk's current target (None when not walking)."""
        return None if self._target is None else self._target.copy()

    @property
    def drivers(self) -> dict[str, SubtaskDriver]:
        """Subtask name -> its driver (those used so far)."""
        return self._drivers

    def _driver(self, name: str, after: str | None = None) -> SubtaskDriver:
        """The driver of subtask ``name``, its policy chosen by what came before (``sequencing``):
        ``after``, else the subtask before it in ``history``."""
        previous = after or (self.history[-2] if len(self.history) > 1 else None)
        key = policy_name(name, previous)
        if key not in self._drivers:
            given = self._given.get(name)
            self._drivers[key] = SubtaskDriver(given or shipped_policy(key))
        return self._drivers[key]

    def _decide(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> None:
        root = data.qpos[idx.root_qpos:idx.root_qpos + 7]
        yaw = float(heading(root[3:7]))
        running = self._driver(self._subtask) if self._subtask else None
        clock, steps = (running.t, running.ref.n_steps) if running else (0, 0)
        replay = False   # the guard's turn again, from its start (chosen again, a clip would not restart)
        if self._meta is None:
            name, self._target = self._rules.decide(root[:2].copy(), yaw, self._subtask, clock, steps)
        else:
            seat_yaw = math.atan2(self.seat.forward[1], self.seat.forward[0])
            legs = self._rules.legs
            advance(root[:2], legs)
            k = META_SUBTASKS.index(self._subtask) if self._subtask else -1
            obs = np.concatenate([proprioception(model, data, idx),
                                  chair_feature(model, data, idx, self.seat.center, seat_yaw),
                                  plan_feature(root[:2].copy(), yaw, legs, k, clock, steps)])
            k, x, y = self._meta.act(obs[:self._meta.net.obs_size])[0]
            name = META_SUBTASKS[int(np.clip(round(k), 0, len(META_SUBTASKS) - 1))]
            self._target = root[:2] + to_heading(np.array([[x, y, 0.0]]), np.array([-yaw]))[0, :2]  # heading -> world
            playing = clock < steps - 1
            guarded = self._guard(name, root[:2], yaw, seat_yaw, playing)
            replay = guarded != name and guarded == self._subtask and not playing
            name = guarded
        if name != self._subtask or replay:
            self._subtask = name
            self.history.append(name)
            self._driver(name).restart()

    def _guard(self, name: str, pos: np.ndarray, yaw: float, seat_yaw: float, playing: bool) -> str:
        """The learned meta's choice, with any choice made while a step back plays, or a turn chosen against the
        turn still playing (``playing``: its clip has not ended), kept as it was (``finish_clips``), and a sit
        begun where it cannot reach the seat made what gets it there: facing more than ``sit_facing_tol`` off
        the seat's forward direction, the turn toward it (the rules' ``approach.FACING_TOL`` does the same); the
        seat more than ``sit_reach`` further behind than the sit clip's start, a step back (the rules'
        ``approach.BACK_TRIGGER``)."""
        if self.finish_clips and playing and (self._subtask == "step-back"
                                              or {name, self._subtask} == {"left-turn", "right-turn"}):
            return self._subtask
        if name != "sit" or self._subtask == "sit" or self.sit_facing_tol is None:
            return name
        diff = float(angle_diff(seat_yaw, yaw))
        if abs(diff) > self.sit_facing_tol:
            return "left-turn" if diff > 0 else "right-turn"
        behind = seat_offset(pos, yaw, np.asarray(self.seat.center)[:2], start_distance(float(self.seat.size[1])))[0]
        return "step-back" if behind > self.sit_reach else name

    def act(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> np.ndarray:
        """(21,) PD targets for this 60 Hz step."""
        if self._waiting and self._release and self._standing_still():
            self._end_wait()
        if self._waiting:
            return self._driver("stop", after="walk").act(model, data, idx)
        if self._steps and self._steps % DECISION_STEPS == 0:
            self._decide(model, data, idx)
        self._steps += 1
        goal = {}
        if self._subtask == "walk":
            goal["target_xy"] = self._target
        elif self._subtask == "sit":
            goal["seat"] = self.seat
        return self._driver(self._subtask).act(model, data, idx, **goal)


class ScriptedHierarchy(HierarchicalController):
    """The fixed order walk -> turn(s) -> sit with rule-timed transitions (``approach``), the paper's
    baseline; ``stop=True``: walk -> stop -> turn(s) -> sit."""

    def __init__(self, policies: dict[str, Policy] | None = None, stop: bool = False, step_back: bool = False) -> None:
        super().__init__("scripted", policies, stop, step_back)


class LearnedHierarchy(HierarchicalController):
    """A shipped meta policy (default ``meta``) over the shipped subtask policies (``populate-room
    --controller meta``, or the meta policy's name)."""

    def __init__(self, policies: dict[str, Policy] | None = None, meta_policy: str = "meta") -> None:
        super().__init__(meta_policy, policies)
