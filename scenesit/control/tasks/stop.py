"""Stop: come to a standstill from the walk (a recovery subtask beyond the paper's four).

The turns and sit start from standing, as their clips do; after the walk they must also absorb its
1.1 m/s, and fine-tuned on the walk's end states they reached the clip's final heading in 15 % and
12.5 % of trials (about half of the failures falls). Stop sits between walk and a turn: its clip
(``motion.authored.stop_clip``) starts at the walk clip's first frame and ends standing at rest.

State (50-d): proprioception. Goal reward: the root's velocity like the clip's (paper eq. 4, as walk
stage 1), which takes it to zero. Starts: the clip's first frame (stage 1), then end states of the
walk (fine-tuning). Success (at the episode's end, the clip and 1 s): no fall and the root's
horizontal speed under ``STILL`` m/s.
"""
from __future__ import annotations

import numpy as np

from scenesit.control.batch import SimBatch
from scenesit.control.tasks.base import Task, TaskConfig

STILL = 0.2
"""A stopped root moves slower than this, m/s."""


class Stop(Task):
    """The stop subtask."""

    name = "stop"
    clip = "stop"
    obs_size = 50

    @classmethod
    def default_config(cls) -> TaskConfig:
        # The clip (1.8 s) and 1 s standing after it; falls end early as in walk.
        return TaskConfig(max_steps=169, fall_head_z=1.0, fall_up_z=0.5)

    def goal_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        return {"root_velocity": self.root_velocity_term(sim)}

    def success(self, sim: SimBatch) -> np.ndarray:
        return (np.linalg.norm(sim.qvel[:, :2], axis=1) < STILL) & ~self.fell
