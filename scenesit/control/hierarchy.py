"""The subtask policies driven in any scene, and the rule-timed walk -> turn -> sit controller.

``SubtaskDriver`` runs one shipped subtask policy for one humanoid of any MuJoCo scene: it builds the
subtask's observation from that humanoid (``features``), keeps the subtask's reference clock, and
returns PD targets (reference pose + the policy's residual). The same observation and action layouts
as in training (``tasks``), so the policies see nothing new.

``ScriptedHierarchy`` is the paper's fixed-order baseline (walk -> turn -> sit) with rule-timed
transitions, a ``PersonController`` for ``populate-room`` and ``scenesit sit``:

- walk toward the next waypoint (the next one once within ``WAYPOINT_RADIUS``; the last one, the
  spot in front of the seat (``seat_front``), once within ``ARRIVE_RADIUS``);
- turn left or right by 90 degrees (the clip) while the heading is more than ``FACING_TOL`` from the
  seat's forward direction (the way a seated person faces), choosing the shorter way round;
- sit, until the episode ends.

While told to wait it holds the standing pose. The learned meta controller (issue 8) replaces these
rules with a policy choosing the subtask and the walk target at 2 Hz.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from scenesit.control.features import chair_feature, proprioception, walk_goal_feature
from scenesit.control.policy import Policy, load_policy
from scenesit.control.reference import Reference, angle_diff
from scenesit.motion.rotations import heading
from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex, standing_angles

WAYPOINT_RADIUS = 0.5
"""An intermediate waypoint counts as passed within this, metres."""
ARRIVE_RADIUS = 0.3
"""The last waypoint (in front of the seat) counts as reached within this, metres."""
FACING_TOL = math.radians(45.0)
"""Turn while the heading is further than this from the seat's forward direction, radians."""
SEAT_FRONT_MARGIN = 0.05
"""The walk ends this much further out than the sit start (``tasks.sit.start_distance``), metres."""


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

    def restart(self) -> None:
        """Start the subtask's reference clock from 0 (a new subtask episode)."""
        self.t = 0

    def observe(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, *,
                seat: Seat | None = None, target_xy: np.ndarray | None = None) -> np.ndarray:
        """The policy's observation for this humanoid now (sizes as in ``tasks``)."""
        obs = proprioception(model, data, idx)
        if self.name == "walk":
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


class ScriptedHierarchy:
    """Fixed order walk -> turn(s) -> sit over the shipped subtask policies, rule-timed (a ``PersonController``).

    Args:
        policies: subtask name -> policy; a subtask not given loads its shipped policy when first needed
            (``shipped_policy``), so a person who only sits needs only a sit policy.
    """

    name = "scripted"

    def __init__(self, policies: dict[str, Policy] | None = None) -> None:
        self._given = dict(policies or {})
        self._drivers: dict[str, SubtaskDriver] = {}
        self._subtask = "walk"
        self._waypoints = np.zeros((0, 2))
        self._next = 0
        self._waiting = False
        self.seat: Seat | None = None
        self.history: list[str] = []

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, seat: Seat,
              waypoints: np.ndarray) -> None:
        """Start walking the path toward ``seat``."""
        del model  # Unused.
        self.seat = seat
        self.set_waypoints(waypoints)
        self._waiting = False
        self.history = []
        self._switch("walk")
        if len(self._waypoints) and np.linalg.norm(data.qpos[idx.root_qpos:idx.root_qpos + 2]
                                                   - self._waypoints[-1]) < ARRIVE_RADIUS:
            self._switch(self._turn_or_sit(data, idx))

    def set_waypoints(self, waypoints: np.ndarray) -> None:
        """Re-plan: (k, 2) world xy, metres; the last one is the spot in front of the seat."""
        self._waypoints = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
        self._next = 0

    def set_waiting(self, waiting: bool) -> None:
        """Hold the standing pose while True (only between subtasks' natural breaks: walking)."""
        self._waiting = bool(waiting) and self._subtask == "walk"

    @property
    def subtask(self) -> str:
        """The current subtask ("walk", "left-turn", "right-turn", "sit" or "wait")."""
        return "wait" if self._waiting else self._subtask

    @property
    def drivers(self) -> dict[str, SubtaskDriver]:
        """Subtask name -> its driver (those used so far)."""
        return self._drivers

    def _driver(self, name: str) -> SubtaskDriver:
        """The running subtask's driver: its fine-tuned policy after its predecessor (turn after walk,
        sit after a turn), else its stage-1 policy (a subtask from a standstill starts like its clip)."""
        after = {"left-turn": ("walk",), "right-turn": ("walk",), "sit": ("left-turn", "right-turn")}
        previous = self.history[-2] if len(self.history) > 1 else None
        key = name if previous in after.get(name, ()) or name == "walk" else f"{name}-stage1"
        if key not in self._drivers:
            given = self._given.get(name)
            self._drivers[key] = SubtaskDriver(given or shipped_policy(name, fine_tuned=key == name))
        return self._drivers[key]

    def _switch(self, name: str) -> None:
        self._subtask = name
        self.history.append(name)
        self._driver(name).restart()

    def _turn_or_sit(self, data: mujoco.MjData, idx: HumanoidIndex) -> str:
        seat_yaw = math.atan2(self.seat.forward[1], self.seat.forward[0])
        diff = float(angle_diff(seat_yaw, heading(data.qpos[idx.root_qpos + 3:idx.root_qpos + 7])))
        if abs(diff) <= FACING_TOL:
            return "sit"
        return "left-turn" if diff > 0 else "right-turn"

    def act(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> np.ndarray:
        """(21,) PD targets for this 60 Hz step."""
        if self._waiting:
            return standing_angles()
        if self._subtask == "walk":
            root = data.qpos[idx.root_qpos:idx.root_qpos + 2]
            while self._next < len(self._waypoints) - 1 and \
                    np.linalg.norm(root - self._waypoints[self._next]) < WAYPOINT_RADIUS:
                self._next += 1
            if len(self._waypoints) == 0 or (self._next == len(self._waypoints) - 1 and
                                             np.linalg.norm(root - self._waypoints[-1]) < ARRIVE_RADIUS):
                self._switch(self._turn_or_sit(data, idx))
        elif self._subtask in ("left-turn", "right-turn"):
            driver = self._driver(self._subtask)
            if driver.t >= driver.ref.n_steps - 1:
                self._switch(self._turn_or_sit(data, idx))
        goal = {}
        if self._subtask == "walk":
            goal["target_xy"] = self._waypoints[self._next]
        elif self._subtask == "sit":
            goal["seat"] = self.seat
        return self._driver(self._subtask).act(model, data, idx, **goal)


def shipped_policy(subtask: str, *, fine_tuned: bool = True) -> Policy:
    """The shipped policy of a subtask: the fine-tuned one (``fine_tuned``) or its stage-1 policy,
    whichever is asked for first, else the other.

    Raises:
        InputError: neither is shipped (the message lists what is).
    """
    from scenesit.errors import InputError
    names = [subtask, f"{subtask}-stage1"] if fine_tuned else [f"{subtask}-stage1", subtask]
    try:
        return load_policy(names[0])
    except InputError:
        try:
            return load_policy(names[1])
        except InputError as exc:
            raise InputError(f"no trained {subtask} policy is shipped yet ({exc})") from exc


def seat_front(seat: Seat, distance: float | None = None) -> np.ndarray:
    """(2,) world xy, metres: the spot ``distance`` in front of a seat (default: just beyond where sit
    starts for its depth), where the walk ends."""
    from scenesit.control.tasks.sit import start_distance
    if distance is None:
        distance = start_distance(seat.size[1]) + SEAT_FRONT_MARGIN
    return np.asarray(seat.center[:2], dtype=np.float64) + distance * np.asarray(seat.forward[:2], dtype=np.float64)
