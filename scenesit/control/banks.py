"""Start-state banks: end states of one subtask that start the next in its fine-tuning stage.

The paper fine-tunes each subtask "by setting the initial pose to a sampled ending pose of another
subtask" (turn after walk, sit after a turn). ``collect_bank`` runs a trained policy of the preceding
subtask and records, once per episode at a random step in a window, the humanoid's state moved to the
origin with heading 0 (``normalise_state``); a bank is an npz of ``qpos`` (m, 28) and ``qvel`` (m, 27).

``collect_handover_bank`` records where the whole scripted chain hands over to a subtask (``evaluate``'s
rule-timed controllers over the shipped policies, spawned by the DESIGN.md protocol): the humanoid's
state and the seat's pose relative to it, ``seat`` (m, 3). A subtask then trains from the states the
chain really reaches: after a real walk and turn, the seat lay up to 0.4-0.7 m further behind, 0.5 m
aside and 0.5-0.9 rad off where stage 2's placements put it (35 of 40 sits outside them).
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


def seat_relative(qpos: np.ndarray, seat_center: np.ndarray, seat_yaw: float, seat_depth: float) -> np.ndarray:
    """(3,) a seat's pose relative to a humanoid ``qpos`` (28,): (how much further behind the heading
    than the sit clip's start puts it, ``tasks.sit.start_distance``; to the left; seat yaw minus
    heading), metres, metres, radians. What ``tasks.sit.Sit`` places the seat by for a bank row."""
    from scenesit.control.approach import seat_offset
    from scenesit.control.reference import angle_diff
    from scenesit.control.tasks.sit import start_distance
    h = float(yaw_pitch_roll(qpos[3:7])[0])
    behind, left = seat_offset(qpos[:2], h, seat_center, start_distance(seat_depth))
    return np.array([behind, left, float(angle_diff(seat_yaw, h))])


def collect_handover_bank(n_states: int, subtask: str = "sit", *, controller: str = "scripted-nostop",
                          zones: tuple[int, ...] = (1, 2, 3), seed: int = 0, n_envs: int = 64, threads: int = 1,
                          policies: dict | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run a rule-timed ``evaluate`` controller from DESIGN.md spawns on the procedural training chairs
    and record, at each trial's first decision for ``subtask``, the humanoid's state and the seat's pose.

    Args:
        n_states: states to record (one per trial that reaches ``subtask``; one that falls first gives none).
        subtask: one of ``meta.SUBTASKS``.
        controller: one of ``evaluate.CONTROLLERS`` but ``meta``, or a shipped meta policy's name (``meta``,
            ``meta-planned``, ...: its hand-overs, deterministic).
        zones: spawn zones; seed: seeds the chairs (12, ``worlds.procedural_chair_worlds``) and spawns.
        policies: subtask networks replacing the shipped ones (``meta.MetaEnv``).

    Returns:
        qpos (n_states, 28) and qvel (n_states, 27) normalised by ``normalise_state``, and seat
        (n_states, 3) from ``seat_relative``.
    """
    from scenesit.control.evaluate import CONTROLLERS, _controller, drive_step
    from scenesit.control.meta import SUBTASKS, MetaEnv
    from scenesit.control.worlds import TRAIN_STYLES, procedural_chair_worlds
    if controller not in CONTROLLERS:  # a shipped meta policy runs the subtask policies it was trained over
        from scenesit.control.policy import with_stand_in_nets
        policies = with_stand_in_nets(controller, policies)
    env = MetaEnv(n_envs, zones=zones, policies=policies, threads=threads, seed=seed,
                  worlds=procedural_chair_worlds(12, seed=seed, styles=TRAIN_STYLES))
    k = SUBTASKS.index(subtask)
    qpos, qvel, seat = [], [], []
    try:
        ctrl = _controller(controller, env) if controller in CONTROLLERS else _controller("meta", env, controller)
        obs = env.reset()
        ctrl.start(np.arange(env.n))
        while len(qpos) < n_states:
            action = ctrl.act(obs)
            ready = np.flatnonzero((np.round(action[:, 0]) == k) & (env.choice != k))
            sim = env.batch.sim
            for i in ready:
                world = env.batch.world(i)
                seat.append(seat_relative(sim.qpos[i], env.seat_center[i], float(env.seat_yaw[i]), world.seat_size[1]))
                q, v = normalise_state(sim.qpos[i], sim.qvel[i])
                qpos.append(q)
                qvel.append(v)
            if len(ready):  # recorded: spawn afresh rather than watch the rest
                env.reset_worlds(ready)
                ctrl.start(ready)
                action[ready] = ctrl.act(env.observe())[ready]
            obs = drive_step(env, ctrl, action)[0]
    finally:
        env.close()
    return np.array(qpos[:n_states]), np.array(qvel[:n_states]), np.array(seat[:n_states])


def save_bank(path: str | Path, qpos: np.ndarray, qvel: np.ndarray, seat: np.ndarray | None = None) -> None:
    """Write a bank npz atomically (``seat``: a handover bank's seat poses, ``collect_handover_bank``)."""
    from scenesit.atomic import atomic_path
    extra = {} if seat is None else {"seat": seat}
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, qpos=qpos, qvel=qvel, **extra)
