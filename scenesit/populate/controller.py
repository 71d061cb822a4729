"""The per-person controller interface the simulation loop drives, and a scripted baseline.

``PersonController`` is what ``scenesit.control`` implements with the learned hierarchy (meta
controller 2 Hz over walk / turn / sit subtask policies at 60 Hz). ``HoldPoseController`` is
an honest scripted stand-in until then: it holds the standing pose with its PD targets, so
people stay standing where they spawn and nobody sits (every ``success`` is false).

Call order, per person: ``reset`` once after the scene is posed, then ``act`` once per 60 Hz
control step (the loop applies the targets for 4 physics steps of 240 Hz), ``set_waypoints``
whenever the planner re-plans; ``subtask`` is read after each ``act``. A controller that also
has ``set_waiting`` (``SupportsWaiting``) is told when the traffic rule makes its person wait.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Protocol, runtime_checkable

import mujoco
import numpy as np

from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex, standing_angles

if TYPE_CHECKING:
    from scenesit.control.policy import Policy

SUBTASKS = ("stand", "walk", "left-turn", "right-turn", "sit", "wait")
"""Subtask names a controller may report (a learned one may add its own)."""


@runtime_checkable
class PersonController(Protocol):
    """One person's controller: 60 Hz PD joint targets for one humanoid in a shared scene."""

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, seat: Seat,
              waypoints: np.ndarray) -> None:
        """Start an episode.

        Args:
            model, data: the shared scene, already posed (``data`` is read, not stepped).
            idx: this person's humanoid.
            seat: the seat to sit on (world frame).
            waypoints: (k, 2) float64, world frame xy, metres: the path to the seat's front;
                the last point is where to turn and sit.
        """
        ...

    def act(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> np.ndarray:
        """(21,) float64 PD joint targets, radians, ``humanoid_constants.JOINTS`` order, for this step."""
        ...

    def set_waypoints(self, waypoints: np.ndarray) -> None:
        """Re-plan: (k, 2) float64 world xy, metres, as in ``reset``."""
        ...

    @property
    def subtask(self) -> str:
        """The current subtask ("walk", "left-turn", "right-turn", "sit", "wait", ...)."""
        ...


@runtime_checkable
class SupportsWaiting(Protocol):
    """Optional: a controller that can stop on the spot when its person must yield."""

    def set_waiting(self, waiting: bool) -> None:
        """True: stand still (finish the current step and hold); False: go on along the path."""
        ...


class HoldPoseController:
    """Scripted baseline: hold the standing pose (PD targets = ``standing_angles()``) forever.

    People stay standing where they spawn, never walk and never sit: a run with it tests
    spawning, planning, contacts, recording and reporting, never seating. Its ``subtask`` is
    always "stand" ("wait" while told to wait).
    """

    name = "hold-pose"

    def __init__(self) -> None:
        self._targets = standing_angles()
        self._waypoints = np.zeros((0, 2))
        self._waiting = False

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex, seat: Seat,
              waypoints: np.ndarray) -> None:
        del model, data, idx, seat  # Unused: the pose is the same everywhere.
        self.set_waypoints(waypoints)
        self._waiting = False

    def act(self, model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> np.ndarray:
        del model, data, idx  # Unused: open loop.
        return self._targets.copy()

    def set_waypoints(self, waypoints: np.ndarray) -> None:
        self._waypoints = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)

    def set_waiting(self, waiting: bool) -> None:
        self._waiting = bool(waiting)

    @property
    def waypoints(self) -> np.ndarray:
        """(k, 2) float64 world xy, metres: the path it was last given (it does not follow it)."""
        return self._waypoints

    @property
    def subtask(self) -> str:
        return "wait" if self._waiting else "stand"


_CONTROLLERS: dict[str, str] = {
    "hold-pose": "scenesit.populate.controller:HoldPoseController",
    "scripted": "scenesit.control.hierarchy:ScriptedHierarchy",
    "meta": "scenesit.control.hierarchy:LearnedHierarchy",
}
"""Controller name -> ``module:callable`` making one ``PersonController`` (imported when asked for).
Besides these, the name of any shipped meta policy (``meta-planned``, ``meta-clone``, ...) is the learned
hierarchy with that meta policy."""


def _is_meta_policy(name: str) -> bool:
    """Whether ``scenesit/policies/<name>`` is a shipped meta policy (its JSON's ``subtask`` is ``meta``)."""
    import json

    from scenesit.control.policy import POLICIES_DIR

    meta = POLICIES_DIR / f"{name}.json"
    return meta.is_file() and meta.with_suffix(".pt").is_file() and json.loads(meta.read_text()).get("subtask") == "meta"


def meta_policy_names() -> list[str]:
    """The shipped meta policies (``scenesit/policies/<name>.json`` whose ``subtask`` is ``meta``)."""
    from scenesit.control.policy import POLICIES_DIR

    return sorted(p.stem for p in POLICIES_DIR.glob("*.json") if _is_meta_policy(p.stem))


def controller_names() -> list[str]:
    """Names ``make_controller`` accepts."""
    return sorted(set(_CONTROLLERS) | set(meta_policy_names()))


def make_controller(name: str, policies: Mapping[str, Policy] | None = None) -> PersonController:
    """A fresh controller by name (``controller_names``: a shipped meta policy's name is the learned
    hierarchy with it), or by ``module:callable`` (any zero-argument factory).

    Args:
        name: the controller.
        policies: subtask name -> policy run instead of the shipped one (``control.policy.load_policy_file``);
            only for the hierarchies (``scripted``, ``meta`` and the shipped meta policies' names).

    Raises:
        InputError: unknown name (the message lists the valid ones), a ``module:callable`` that does not
            import or does not make a ``PersonController``, or ``policies`` for a controller that runs none.
    """
    import importlib

    from scenesit.errors import InputError

    meta_policy = name not in _CONTROLLERS and ":" not in name and _is_meta_policy(name)
    if not meta_policy and name not in _CONTROLLERS and ":" not in name:
        raise InputError(f"unknown controller {name!r}: expected one of {', '.join(controller_names())} "
                         "or module:callable")
    if policies and not (meta_policy or name in ("scripted", "meta")):
        raise InputError(f"controller {name!r} runs no subtask policies: a policy given in place of a shipped "
                         "one needs scripted or a meta policy's name")
    if meta_policy:
        from scenesit.control.hierarchy import LearnedHierarchy

        return LearnedHierarchy(policies=dict(policies or {}), meta_policy=name)
    module, attr = _CONTROLLERS.get(name, name).split(":", 1)
    try:
        factory = getattr(importlib.import_module(module), attr)
        controller = factory(policies=dict(policies)) if policies else factory()
    except (ImportError, AttributeError) as exc:
        raise InputError(f"controller {name!r} does not load: {exc}") from exc
    if not isinstance(controller, PersonController):
        raise InputError(f"controller {name!r} makes a {type(controller).__name__}, not a PersonController "
                         "(reset, act, set_waypoints, subtask)")
    return controller
