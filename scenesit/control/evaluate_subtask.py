"""Table 2 of the paper: each subtask's success rate from the clip's first frame or after its predecessor.

Success definitions (issue 6, DESIGN.md):

- turn: at the episode's end (the clip and 1 s more) the root heading is within 15 degrees of the
  clip's final heading, without a fall;
- stop: at the episode's end (the clip and 1 s more) the root slower than 0.2 m/s, without a fall;
- sit: the pelvis rests on the seat (DESIGN.md contact) for 3.0 s without a break, without a fall;
- walk (``mode="target"``): the root comes within 0.3 m of a target drawn 3-5 m away in any direction,
  without a fall, within 15 s; walk (``mode="endurance"``): 30 s of walking without a fall.

Starts: the clip's first frame (the paper's stage-1 start), end states of a preceding subtask
(``from_subtask``), or the standing pose at rest (``standing``: how a person spawned by
``populate-room`` or stopped by the hierarchy begins).

Trials run in waves of up to 64 worlds stepped on ``threads`` threads; each world's first episode of a
wave is one trial, so short (failed) episodes do not crowd out long ones. Trials are seeded.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from scenesit.control.policy import ActorCritic, load_policy
from scenesit.control.sequencing import FOLLOWS
from scenesit.control.tasks import TASKS
from scenesit.control.vec_env import VecEnv
from scenesit.conventions import CONTROL_HZ
from scenesit.errors import InputError

PREDECESSORS = FOLLOWS
"""Subtask -> the subtasks it may follow (``--from-subtask``)."""
SEATED = ("sit", "holistic")
"""Tasks whose trial ends at its success, 3.0 s on the seat (``tasks.sit.Sit`` and its subclass)."""
_WAVE = 64


@dataclass
class SubtaskReport:
    """One evaluation (the ``evaluate-subtask --json`` object)."""

    subtask: str
    trials: int
    seed: int
    success_rate: float
    falls: int
    mean_episode_length: float
    """Control steps (60 Hz)."""
    mean_rp: float
    """Mean unweighted pose similarity rp over every step of every trial."""
    min_dist_mean: float
    """sit: mean over trials of the minimum pelvis-seat-centre distance (m); walk: to the target; else 0."""
    min_dist_std: float
    wall_s: float
    from_subtask: str | None = None
    chairs: str = "train"
    mode: str = ""
    standing: bool = False

    def to_json(self) -> dict:
        """A JSON-ready dict."""
        return asdict(self)


def _config(subtask: str, mode: str, bank: str | None, standing: bool = False):
    cls = TASKS[subtask]
    extra = dict(cls.default_config().extra)
    overrides: dict = {"rsi": 0.0, "stand_prob": 1.0 if standing else 0.0}
    if subtask == "walk":
        extra["stage"] = 2 if mode == "target" else 1
        overrides["max_steps"] = 15 * CONTROL_HZ if mode == "target" else 30 * CONTROL_HZ
    if bank is not None:
        overrides.update(start_bank=bank, bank_prob=1.0)
    return cls.with_overrides(**overrides, extra=extra)


def evaluate_subtask(subtask: str, *, trials: int = 200, seed: int = 1000, from_subtask: str | None = None,
                     net: ActorCritic | None = None, chairs: str = "train", chair_mesh: str | None = None,
                     mode: str = "target", standing: bool = False, threads: int = 2,
                     progress: bool = False, from_policy: str | None = None) -> SubtaskReport:
    """Evaluate a subtask policy (the shipped one by default).

    Args:
        subtask: walk, left-turn, right-turn or sit.
        trials: number of trials.
        seed: seeds the chairs' placement noise, the targets and the start states.
        from_subtask: start from end states of this preceding subtask (its shipped policy runs first).
        net: the policy to evaluate; None: ``load_policy(subtask)``.
        chairs: sit only: "train" (the training styles, other dimensions) or "heldout" styles.
        chair_mesh: sit only: a user's chair mesh instead of procedural chairs.
        mode: walk only: "target" or "endurance".
        standing: start from the standing pose at rest instead of the clip's first frame.
        threads: stepping threads.
        progress: show a progress bar.
        from_policy: with ``from_subtask``, the shipped policy that runs it first, when not the subtask's own
            (``left-turn-goal`` before a sit).

    Raises:
        InputError: unknown subtask, predecessor or chair option, or ``standing`` with ``from_subtask``.
    """
    if subtask not in TASKS:
        raise InputError(f"unknown subtask {subtask!r}: expected one of {', '.join(TASKS)}")
    if from_subtask is not None and from_subtask not in PREDECESSORS.get(subtask, ()):
        raise InputError(f"{subtask} does not follow {from_subtask!r}: it may follow "
                         f"{', '.join(PREDECESSORS.get(subtask, ())) or 'nothing'}")
    if standing and from_subtask is not None:
        raise InputError("a trial starts either standing or from a preceding subtask, not both")
    if chairs not in ("train", "heldout"):
        raise InputError(f"`chairs` should be train or heldout: got {chairs!r}")
    t0 = time.perf_counter()
    net = net if net is not None else load_policy(subtask).net
    bank = None
    if from_subtask is not None:
        bank = _bank_file(from_subtask, trials, seed, threads, from_policy)
    worlds = None
    if subtask == "sit":
        from scenesit.control.worlds import HELDOUT_STYLES, TRAIN_STYLES, chair_world_from_mesh, procedural_chair_worlds
        if chair_mesh is not None:
            worlds = [chair_world_from_mesh(chair_mesh)]
        else:
            styles = TRAIN_STYLES if chairs == "train" else HELDOUT_STYLES
            worlds = procedural_chair_worlds(12, seed=seed, styles=styles)
    config = _config(subtask, mode, bank, standing)
    success, fell, length, rp, min_dist, _ = run_trials(subtask, net, config, worlds, trials, seed, threads, progress)
    return SubtaskReport(subtask=subtask, trials=trials, seed=seed, success_rate=float(np.mean(success)),
                         falls=int(np.sum(fell)), mean_episode_length=float(np.mean(length)), mean_rp=float(rp),
                         min_dist_mean=float(np.mean(min_dist)), min_dist_std=float(np.std(min_dist)),
                         wall_s=round(time.perf_counter() - t0, 2), from_subtask=from_subtask,
                         chairs="mesh" if chair_mesh else chairs, mode=mode if subtask == "walk" else "",
                         standing=standing)


def _bank_file(from_subtask: str, trials: int, seed: int, threads: int, policy: str | None = None) -> str:
    """End states of the shipped ``from_subtask`` policy (or the shipped ``policy`` running it) in a temporary
    npz (removed at exit)."""
    import atexit
    import os
    import tempfile

    from scenesit.control.banks import collect_bank, save_bank
    qpos, qvel = collect_bank(load_policy(policy or from_subtask).net, from_subtask, max(64, trials), seed=seed + 7,
                              threads=threads)
    fd, path = tempfile.mkstemp(suffix=".npz", prefix="scenesit-bank-")
    os.close(fd)
    atexit.register(lambda: os.path.exists(path) and os.remove(path))
    save_bank(path, qpos, qvel)
    return path


def run_trials(subtask: str, net: ActorCritic, config, worlds, trials: int, seed: int, threads: int,
               progress: bool) -> tuple[np.ndarray, ...]:
    """Seeded trials of a task (``TASKS`` name) with ``config``, in waves of up to 64 worlds.

    Returns:
        (success, fell, length in control steps, mean rp, min dist, final dist), each (trials,) but rp;
        distances as ``SubtaskReport.min_dist_mean`` (a seat task: pelvis to seat centre, m).
    """
    success, fell, length, min_dist, final = [], [], [], [], []
    rp_sum, rp_n = 0.0, 0
    bar = None
    if progress:
        from rich.progress import Progress
        bar = Progress(transient=True)
        bar.start()
        job = bar.add_task(f"evaluate {subtask}", total=trials)
    wave = 0
    try:
        while len(success) < trials:
            n = min(_WAVE, trials - len(success))
            env = VecEnv(TASKS[subtask], n, config=config, threads=threads, seed=seed * 1000 + wave, worlds=worlds)
            wave += 1
            obs = env.reset()
            alive = np.ones(n, dtype=bool)
            best, last = np.full(n, np.inf), np.zeros(n)
            w_success, w_fell, w_len = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n)
            while alive.any():
                obs, _, term, trunc, info = env.step(net.act(obs))
                task, sim = env.task, env.batch.sim
                rp = task.pose_similarity(sim)
                rp_sum += float(rp[alive].sum())
                rp_n += int(alive.sum())
                dist = _distance(subtask, task, sim)
                best = np.minimum(best, dist)
                last = np.where(alive, dist, last)
                if subtask in SEATED:  # a sit trial ends at its success
                    seated = task.done_sitting & alive
                    for i in np.flatnonzero(seated):
                        w_success[i], w_len[i], alive[i] = True, task.t[i], False
                if subtask == "walk" and task.stage == 2:
                    reached = task.reached & alive
                    for i in np.flatnonzero(reached):
                        w_success[i], w_len[i], alive[i] = True, task.t[i], False
                for j, i in enumerate(info.get("done_ids", [])):
                    if alive[i]:
                        w_success[i] = bool(info["episode_success"][j]) if not (subtask == "walk" and task.stage == 2) else False
                        w_fell[i] = bool(term[i])
                        w_len[i] = info["episode_length"][j]
                        alive[i] = False
            env.close()
            success += w_success.tolist()
            fell += w_fell.tolist()
            length += w_len.tolist()
            min_dist += best.tolist()
            final += last.tolist()
            if bar is not None:
                bar.update(job, completed=len(success))
    finally:
        if bar is not None:
            bar.stop()
    return (np.array(success[:trials]), np.array(fell[:trials]), np.array(length[:trials]),
            rp_sum / max(rp_n, 1), np.array(min_dist[:trials]), np.array(final[:trials]))


def _distance(subtask: str, task, sim) -> np.ndarray:
    if subtask in SEATED:
        return np.linalg.norm(sim.qpos[:, :3] - task.seat_center, axis=1)
    if subtask == "walk" and task.stage == 2:
        return np.linalg.norm(sim.qpos[:, :2] - task.target, axis=1)
    return np.zeros(len(sim.qpos))
