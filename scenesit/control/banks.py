"""Start-state banks: end states of one subtask that start the next in its fine-tuning stage.

The paper fine-tunes each subtask "by setting the initial pose to a sampled ending pose of another
subtask" (turn after walk, sit after a turn). ``collect_bank`` runs a trained policy of the preceding
subtask and records, once per episode at a random step in a window, the humanoid's state moved to the
origin with heading 0 (``normalise_state``); a bank is an npz of ``qpos`` (m, 28) and ``qvel`` (m, 27).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenesit.control.policy import ActorCritic
from scenesit.control.reference import yaw_pitch_roll
from scenesit.control.tasks import TASKS
from scenesit.control.tasks.base import place_state
from scenesit.control.vec_env import VecEnv

WINDOWS: dict[str, tuple[int, int]] = {
    "walk": (60, 300),                 # 1-5 s into a walk
    "left-turn": (192, 251),           # the turn done, standing (clip end to the episode's end)
    "right-turn": (192, 251),
}
"""Preceding subtask -> (first, last) control step at which its state may be recorded."""


def normalise_state(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Move a humanoid state so its root is over the origin with heading 0 (height kept)."""
    h = float(yaw_pitch_roll(qpos[3:7])[0])
    c, s = np.cos(-h), np.sin(-h)
    x, y = qpos[0], qpos[1]
    return place_state(qpos, qvel, -(c * x - s * y), -(s * x + c * y), -h)


def collect_bank(net: ActorCritic, subtask: str, n_states: int, *, seed: int = 0, n_envs: int = 32,
                 threads: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Run ``net`` on ``subtask`` (deterministic actions) and record ``n_states`` end states.

    Returns:
        qpos (n_states, 28) and qvel (n_states, 27), each normalised by ``normalise_state``.

    Raises:
        ValueError: ``subtask`` has no recording window (see ``WINDOWS``).
    """
    if subtask not in WINDOWS:
        raise ValueError(f"`subtask` should be one of {sorted(WINDOWS)}: got {subtask!r}")
    lo, hi = WINDOWS[subtask]
    cls = TASKS[subtask]
    config = cls.with_overrides(rsi=0.0, max_steps=hi + 1,
                                extra={**cls.default_config().extra, "stage": 2} if subtask == "walk" else {})
    env = VecEnv(cls, n_envs, config=config, threads=threads, seed=seed)
    rng = np.random.default_rng(seed + 1)
    record_at = rng.integers(lo, hi + 1, n_envs)
    qpos, qvel = [], []
    obs = env.reset()
    try:
        while len(qpos) < n_states:
            obs, _, _, _, info = env.step(net.act(obs))
            task, sim = env.task, env.batch.sim
            done = set(info.get("done_ids", np.zeros(0, int)).tolist())
            ready = np.flatnonzero((task.t == record_at) & ~task.fell)
            for i in ready:
                if i in done or (subtask != "walk" and not task.success(sim)[i]):
                    continue
                q, v = normalise_state(sim.qpos[i], sim.qvel[i])
                qpos.append(q)
                qvel.append(v)
            for i in set(ready.tolist()) | done:
                record_at[i] = rng.integers(lo, hi + 1)
            if len(ready):
                env.reset_worlds(np.array(sorted(set(ready.tolist()) - done), dtype=int))
                obs = env.observe()
    finally:
        env.close()
    return np.array(qpos[:n_states]), np.array(qvel[:n_states])


def save_bank(path: str | Path, qpos: np.ndarray, qvel: np.ndarray) -> None:
    """Write a bank npz atomically."""
    from scenesit.atomic import atomic_path
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, qpos=qpos, qvel=qvel)
