"""Left and right turn: imitate the 90-degree turn in place (paper eq. 6).

State (54-d): proprioception, then (beyond the paper) the turn goal feature (``features.turn_goal_batch``:
the turn still to go to the clip's final heading, the yaw rate, and the clip's phase), ``goal_feature``. A network
trained on the paper's 50-d state reads the first 50. Goal reward ``0.1 exp(-10 sum_i d(theta_i, theta^_i)^2)`` on the root's
pitch, yaw and roll; the reference yaw is the start heading plus the clip's turn so far. Success (at
the episode's end): no fall and the heading within 15 degrees of the clip's final heading.

Beyond the paper: ``extra["rotation_weight"]`` (default 0.1, eq. 6's) scales the goal term. After a walk
the paper's weight leaves the heading to chance: the pose term pays about 0.45 a step whatever the
body's yaw, the rotation term at most 0.1, and of 128 shipped left turns after a walk (seed 1000) 102
stood, but their final heading spread from 22 degrees short to 7 beyond (quartiles) and only 46 ended
within 15 degrees.
"""
from __future__ import annotations

import numpy as np

from scenesit.control.batch import SimBatch, World
from scenesit.control.features import PROPRIOCEPTION_SIZE, TURN_GOAL_SIZE, turn_goal_batch
from scenesit.control.reference import Reference, angle_diff, yaw_pitch_roll
from scenesit.control.tasks.base import Task, TaskConfig

SUCCESS_TOL = np.deg2rad(15.0)
"""Final heading tolerance, radians."""


def final_heading(ref: Reference, heading0: np.ndarray, row0: np.ndarray | int = 0) -> np.ndarray:
    """(n,) world yaw at the turn's end, radians: the start heading ``heading0`` (n,) plus the clip's turn
    from its row ``row0`` (where the turn started in the clip) to its last row."""
    return heading0 + ref.root_ypr[-1, 0] - ref.root_ypr[row0, 0]


def goal_feature(ref: Reference, qpos: np.ndarray, qvel: np.ndarray, heading0: np.ndarray, rows: np.ndarray,
                 row0: np.ndarray | int = 0) -> np.ndarray:
    """(n, 4) the turn goal feature (``features.turn_goal_batch``) of humanoids ``qpos`` (n, 28), ``qvel``
    (n, 27) that started the turn clip ``ref`` at its row ``row0`` facing ``heading0`` (n,) and are at its
    rows ``rows`` (n,) now."""
    return turn_goal_batch(qpos, qvel, final_heading(ref, heading0, row0), np.asarray(rows) / (ref.n_steps - 1))


class LeftTurn(Task):
    """The left (counter-clockwise) turn; ``config.extra``: ``rotation_weight`` (the goal term's weight,
    default eq. 6's 0.1)."""

    name = "left-turn"
    clip = "left-turn"
    obs_size = PROPRIOCEPTION_SIZE + TURN_GOAL_SIZE
    paper_obs_size = PROPRIOCEPTION_SIZE

    def __init__(self, n: int, config: TaskConfig | None = None) -> None:
        super().__init__(n, config)
        self.heading0 = np.zeros(n)

    @classmethod
    def default_config(cls) -> TaskConfig:
        # The clip (3.2 s) and 1 s standing after it; falls end early as in walk.
        return TaskConfig(max_steps=252, fall_head_z=1.0, fall_up_z=0.5)

    def reset_goal(self, i: int, world: World, sim: SimBatch, rng: np.random.Generator) -> None:
        del world, rng  # Unused.
        self.heading0[i] = float(yaw_pitch_roll(sim.qpos[i, 3:7])[0])

    def target_ypr(self, ahead: int = 0) -> np.ndarray:
        """(n, 3) the reference root yaw (world), pitch and roll at each world's time."""
        ypr = self.ref.root_ypr[self.ref_rows(ahead)].copy()
        ypr[:, 0] += self.heading0 - self.ref.root_ypr[self.offset, 0]
        return ypr

    def observe(self, sim: SimBatch, worlds: list[World], world_of: np.ndarray) -> np.ndarray:
        """(n, 54) proprioception and the turn goal feature."""
        return np.concatenate([super().observe(sim, worlds, world_of),
                               goal_feature(self.ref, sim.qpos, sim.qvel, self.heading0, self.ref_rows(), self.offset)], axis=1)

    def goal_terms(self, sim: SimBatch) -> dict[str, np.ndarray]:
        d = angle_diff(yaw_pitch_roll(sim.qpos[:, 3:7]), self.target_ypr())
        weight = float(self.config.extra.get("rotation_weight", 0.1))
        return {"root_rotation": weight * np.exp(-10.0 * np.sum(d * d, axis=1))}

    def success(self, sim: SimBatch) -> np.ndarray:
        yaw = yaw_pitch_roll(sim.qpos[:, 3:7])[:, 0]
        return (np.abs(angle_diff(yaw, final_heading(self.ref, self.heading0, self.offset))) < SUCCESS_TOL) & ~self.fell


class RightTurn(LeftTurn):
    """The right (clockwise) turn: the mirror clip."""

    name = "right-turn"
    clip = "right-turn"
