"""Gymnasium environments of the subtasks, registered on ``import scenesit.control``.

============================  =========  ================================================
id                            obs        task
============================  =========  ================================================
``scenesit/Walk-v0``          (52,)      walk (``stage=1`` velocity imitation, ``2`` targets)
``scenesit/LeftTurn-v0``      (54,)      90-degree left turn in place
``scenesit/RightTurn-v0``     (54,)      90-degree right turn in place
``scenesit/Sit-v0``           (57,)      sit down on a procedural chair behind
``scenesit/Stop-v0``          (50,)      walk to a standstill (beyond the paper)
``scenesit/StepBack-v0``      (50,)      step 0.3 m back from standing (beyond the paper)
============================  =========  ================================================

Action: (21,) float64 in [-1, 1], PD-target residuals around the reference pose, radians
(``scenesit.control.tasks.base``). Reward: the sum of the task's named terms, each also in
``info["reward/<term>"]``. ``terminated``: a fall; ``truncated``: the time limit. The same task code
as training, on one world (``VecEnv`` with ``n = 1``).

    import gymnasium, scenesit.control
    env = gymnasium.make("scenesit/Sit-v0", chairs=2)
"""
from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from scenesit.control.tasks import TASKS
from scenesit.control.vec_env import VecEnv

ENV_IDS = {"scenesit/Walk-v0": "walk", "scenesit/LeftTurn-v0": "left-turn",
           "scenesit/RightTurn-v0": "right-turn", "scenesit/Sit-v0": "sit", "scenesit/Stop-v0": "stop",
           "scenesit/StepBack-v0": "step-back"}
"""Gymnasium id -> subtask name."""


class SubtaskEnv(gymnasium.Env):
    """One subtask world as a Gymnasium environment.

    Args:
        subtask: walk, left-turn, right-turn or sit.
        stage: walk only: 1 or 2.
        chairs: sit only: how many procedural chairs to draw from.
        max_steps: episode limit in control steps (default: the task's).
        rsi: probability of a reference-state start (default: the task's).
    """

    metadata = {"render_modes": []}

    def __init__(self, subtask: str, *, stage: int = 1, chairs: int = 12, max_steps: int | None = None,
                 rsi: float | None = None) -> None:
        cls = TASKS[subtask]
        base = cls.default_config()
        extra = {**base.extra, **({"stage": stage} if subtask == "walk" else {}),
                 **({"chairs": chairs} if subtask == "sit" else {})}
        overrides: dict[str, Any] = {"extra": extra}
        if max_steps is not None:
            overrides["max_steps"] = int(max_steps)
        if rsi is not None:
            overrides["rsi"] = float(rsi)
        self._env = VecEnv(cls, 1, config=cls.with_overrides(**overrides))
        high = np.full(self._env.obs_size, np.inf)
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (self._env.act_size,), dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; ``seed`` reseeds the start states and goals."""
        super().reset(seed=seed)
        if seed is not None:
            self._env.rng = np.random.default_rng(seed)
        return self._env.reset()[0].copy(), {}

    def step(self, action):
        """One control step (1/60 s)."""
        obs, reward, term, trunc, info = self._env.step(np.asarray(action, dtype=np.float64)[None])
        out = {k: float(v[0]) for k, v in info.items() if k.startswith("reward/")}
        if term[0] or trunc[0]:
            obs = info["final_obs"]
            out["success"] = bool(info["episode_success"][0])
        return obs[0].copy(), float(reward[0]), bool(term[0]), bool(trunc[0]), out

    def close(self) -> None:
        """Release the world."""
        self._env.close()


def register() -> None:
    """Register every id of ``ENV_IDS`` with Gymnasium (idempotent)."""
    for env_id, subtask in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=SubtaskEnv, kwargs={"subtask": subtask},
                               disable_env_checker=True)
