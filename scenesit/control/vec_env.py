"""A task on a batch of worlds, as the learner sees it: vectorised reset/step with auto-reset.

``VecEnv(task_cls, n)`` builds the task's worlds, steps them with ``BatchEnv`` and returns arrays:
``obs (n, d)``, ``reward (n,)``, ``terminated (n,)`` (a fall), ``truncated (n,)`` (the time limit),
and ``info`` with each named reward term (``reward/<term>``), per-episode results of the worlds that
just ended (``episode_return``, ``episode_length``, ``episode_success``), and ``final_obs`` (the last
observation of every world that ended, before its reset, for bootstrapping a truncated episode).
"""
from __future__ import annotations

import numpy as np

from scenesit.control.batch import BatchEnv
from scenesit.control.tasks.base import Task, TaskConfig


class VecEnv:
    """Vectorised subtask environment.

    Args:
        task_cls: a ``Task`` subclass (``scenesit.control.tasks.TASKS[name]``).
        n: number of worlds.
        config: task settings (default: the task's ``default_config()``).
        threads: stepping threads.
        seed: seeds every start state and goal.
        worlds: scene variants to use instead of the task's own (e.g. a user's chair).
    """

    def __init__(self, task_cls: type[Task], n: int, *, config: TaskConfig | None = None, threads: int = 1,
                 seed: int = 0, worlds=None) -> None:
        self.rng = np.random.default_rng(seed)
        self.task = task_cls(n, config)
        self.batch = BatchEnv(worlds if worlds is not None else self.task.worlds(self.rng), n, threads=threads)
        self.n = n
        self.obs_size = self.task.obs_size
        self.act_size = self.batch.ctrl.shape[1]
        self._return = np.zeros(n)

    def close(self) -> None:
        """Release the stepping threads."""
        self.batch.close()

    def reset_worlds(self, ids: np.ndarray) -> None:
        """Start the worlds ``ids`` afresh (new start states and goals)."""
        for i in ids:
            w = self.batch.world(int(i))
            qpos, qvel = self.task.start_state(int(i), w, self.rng)
            self.batch.set_state(int(i), qpos, qvel)
            self.task.reset_goal(int(i), w, self.batch.sim, self.rng)
        self._return[ids] = 0.0

    def reset(self) -> np.ndarray:
        """Start every world; returns (n, obs_size) observations."""
        self.reset_worlds(np.arange(self.n))
        return self.observe()

    def observe(self) -> np.ndarray:
        """(n, obs_size) observations of the current state."""
        return self.task.observe(self.batch.sim, self.batch.worlds, self.batch.world_of)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control step with residual actions (n, 21); worlds that end are reset at once."""
        task = self.task
        sim = self.batch.step(task.targets(np.asarray(action, dtype=np.float64)))
        task.advance()
        terms = task.reward_terms(sim)
        reward = np.sum(list(terms.values()), axis=0)
        task.after_reward(sim, self.rng)
        fell = task.fallen(sim)
        task.fell |= fell
        truncated = (task.t >= task.config.max_steps) & ~fell
        self._return += reward
        info: dict = {f"reward/{k}": v for k, v in terms.items()}
        done = np.flatnonzero(fell | truncated)
        if len(done):
            obs_end = self.observe()
            info["final_obs"] = obs_end
            info["done_ids"] = done
            info["episode_return"] = self._return[done].copy()
            info["episode_length"] = task.t[done].copy()
            info["episode_success"] = task.success(sim)[done]
            self.reset_worlds(done)
        return self.observe(), reward, fell, truncated, info
