"""Walk: imitate the walk clip, then steer toward a target (paper eqs. 4 and 5).

State (52-d): proprioception (50) + goal [sin psi, cos psi] (2), psi the target's azimuth in the
heading frame. Stage 1 (``stage=1``): the goal reward matches the root's linear velocity to the
clip's, ``0.5 exp(-10 sum_i (v_i - v^_i)^2)`` (heading frame), with the target far straight ahead.
Stage 2 (``stage=2``): the goal reward is progress toward a target ``0.1 / (1 + exp(10 V))``,
``V = (D_{t+1} - D_t) / dt`` the rate of change of the horizontal root-target distance; targets are
drawn 3-5 m away in any direction and a new one is drawn when the root comes within 0.3 m.
Success: a target reached (stage 2) or no fall (stage 1).

``extra["progress_weight"]`` (default 0.1, eq. 5's) scales the stage-2 progress term: beyond the paper,
stage 3 raises it, since at 0.1 (against about 0.45 per step of pose similarity) the stage-2 walk
learned to reach targets on its left but hardly turns toward one behind it on its right
(``benchmarks/bench_walk_turning.py``).
"""
from __future__ import annotations

import numpy as np

from scenesit.control.batch import SimBatch, World
from scenesit.control.features import proprioception_batch, walk_goal_batch
from scenesit.control.reference import yaw_pitch_roll
from scenesit.control.tasks.base import Task, TaskConfig
from scenesit.conventions import CTRL_DT

REACHED = 0.3
"""A target is reached within this horizontal distance, metres."""
TARGET_RANGE = (3.0, 5.0)
"""Distance of a stage-2 target, metres."""


class Walk(Task):
    """The walk subtask; ``config.extra["stage"]`` is 1 or 2."""

    name = "walk"
    clip = "walk"
    obs_size = 52

    def __init__(self, n: int, config: TaskConfig | None = None) -> None:
        super().__init__(n, config)
        self.stage = int(self.config.extra.get("stage", 1))
        self.progress_weight = float(self.config.extra.get("progress_weight", 0.1))
        self.target = np.zeros((n, 2))
        self.dist = np.zeros(n)
        self.reached = np.zeros(n, dtype=bool)

    @classmethod
    def default_config(cls) -> TaskConfig:
        # Standing tasks end early once the fall is beyond recovery (the clip's head stays above 1.5 m).
        return TaskConfig(max_steps=600, fall_head_z=1.0, fall_up_z=0.5, extra={"stage": 1})

    def reset_goal(self, i: int, world: World, sim: SimBatch, rng: np.random.Generator) -> None:
        del world  # Unused.
        self.reached[i] = False
        self._new_target(i, sim, rng)

    def _new_target(self, i: int, sim: SimBatch, rng: np.random.Generator) -> None:
        yaw = float(yaw_pitch_roll(sim.qpos[i, 3:7])[0])
        if self.stage == 1:
            r, az = 100.0, 0.0
        else:
            r, az = rng.uniform(*TARGET_RANGE), rng.uniform(-np.pi, np.pi)
        self.set_target(i, sim.qpos[i, :2] + r * np.array([np.cos(yaw + az), np.sin(yaw + az)]), sim)

    def set_target(self, i: int, target_xy: np.ndarray, sim: SimBatch) -> None:
        """Aim world ``i`` at ``target_xy`` (2,) world metres (the meta controller's walk target)."""
        self.target[i] = target_xy
        self.dist[i] = np.linalg.norm(sim.qpos[i, :2] - self.target[i])

    def observe(self, sim: SimBatch, worlds: list[World], world_of: np.ndarray) -> np.ndarray:
        del worlds, world_of  # Unused.
        return np.concatenate([proprioception_batch(sim.qpos, sim.qvel, sim.feet),   # [0:50]
                               walk_goal_batch(sim.qpos, self.target)], axis=1)     # [50:52]

    def goal_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        if self.stage == 1:
            return {"root_velocity": self.root_velocity_term(sim)}
        dist = np.linalg.norm(sim.qpos[:, :2] - self.target, axis=1)
        rate = (dist - self.dist) / CTRL_DT
        self.dist = dist
        return {"progress": self.progress_weight / (1.0 + np.exp(np.clip(10.0 * rate, -50.0, 50.0)))}

    def after_reward(self, sim: SimBatch, rng: np.random.Generator) -> None:
        """Count reached targets and draw new ones (stage 2)."""
        if self.stage == 1:
            return
        for i in np.flatnonzero(self.dist < REACHED):
            self.reached[i] = True
            self._new_target(i, sim, rng)

    def success(self, sim: SimBatch) -> np.ndarray:
        return self.reached.copy() if self.stage == 2 else ~self.fell
