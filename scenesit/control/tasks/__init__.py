"""One task per subtask: what is observed, rewarded and terminated (``base.Task`` documents the layer)."""
from scenesit.control.tasks.base import Task
from scenesit.control.tasks.base import TaskConfig
from scenesit.control.tasks.holistic import Holistic
from scenesit.control.tasks.sit import Sit
from scenesit.control.tasks.step_back import StepBack
from scenesit.control.tasks.stop import Stop
from scenesit.control.tasks.turn import LeftTurn
from scenesit.control.tasks.turn import RightTurn
from scenesit.control.tasks.walk import Walk

TASKS: dict[str, type[Task]] = {"walk": Walk, "left-turn": LeftTurn, "right-turn": RightTurn, "sit": Sit,
                                 "stop": Stop, "step-back": StepBack, "holistic": Holistic}
"""Subtask name -> task class (and ``holistic``, the non-hierarchical baseline's single task)."""

__all__ = [
    "TASKS",
    "Holistic",
    "LeftTurn",
    "RightTurn",
    "Sit",
    "StepBack",
    "Stop",
    "Task",
    "TaskConfig",
    "Walk",
]
