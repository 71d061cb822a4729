"""Step back: 0.3 m backwards, standing to standing (a recovery subtask beyond the paper's four).

Where the rule-timed chain hands over to sit, the seat lies 0.3 m or more further behind than the
sit clip's start in 39 % of 2,048 hand-overs, and sit succeeds from 42 % (0.3-0.45 m) and 9 %
(beyond) of those, against 71 % from 0-0.3 m (``control.banks.seat_relative``): the paper's "stuck
facing the chair, needs a step back" in our chain. The clip (``motion.authored.step_back_clip``) is the
turn's four steps without the turn, each foot ending 0.3 m behind.

State (50-d): proprioception. Goal reward: the root's velocity like the clip's (paper eq. 4, as stop).
Starts: the clip's first frame (stage 1), then end states of the fine-tuned turns. Success (at the
episode's end, the clip and 1 s): no fall, the root slower than ``stop.STILL`` m/s and at least
``TRAVEL_SHARE`` of the clip's remaining travel behind where it started, along its start heading.
"""
from __future__ import annotations

import numpy as np

from scenesit.control.batch import SimBatch, World
from scenesit.control.reference import yaw_pitch_roll
from scenesit.control.tasks.base import Task, TaskConfig
from scenesit.control.tasks.stop import STILL

TRAVEL_SHARE = 0.5
"""A step back counts when the root ends at least this share of the clip's travel behind its start."""


class StepBack(Task):
    """The step-back subtask."""

    name = "step-back"
    clip = "step-back"
    obs_size = 50

    def __init__(self, n: int, config: TaskConfig | None = None) -> None:
        super().__init__(n, config)
        self.start_xy = np.zeros((n, 2))
        self.start_yaw = np.zeros(n)

    @classmethod
    def default_config(cls) -> TaskConfig:
        # The clip (3.2 s) and 1 s standing after it; falls end early as in the turns.
        return TaskConfig(max_steps=252, fall_head_z=1.0, fall_up_z=0.5)

    def reset_goal(self, i: int, world: World, sim: SimBatch, rng: np.random.Generator) -> None:
        del world, rng  # Unused.
        self.start_xy[i] = sim.qpos[i, :2]
        self.start_yaw[i] = float(yaw_pitch_roll(sim.qpos[i, 3:7])[0])

    def goal_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        return {"root_velocity": self.root_velocity_term(sim)}

    def travelled_back(self, sim: SimBatch) -> np.ndarray:
        """(n,) metres the root moved backwards along its start heading since the episode began."""
        d = sim.qpos[:, :2] - self.start_xy
        return -(np.cos(self.start_yaw) * d[:, 0] + np.sin(self.start_yaw) * d[:, 1])

    def success(self, sim: SimBatch) -> np.ndarray:
        ref_x = self.ref.qpos[:, 0]
        remaining = ref_x[self.offset] - ref_x[-1]   # the clip's travel still to go from each start row
        moved = self.travelled_back(sim) >= TRAVEL_SHARE * remaining
        return moved & (np.linalg.norm(sim.qvel[:, :2], axis=1) < STILL) & ~self.fell
