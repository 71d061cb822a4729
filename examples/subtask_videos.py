"""Record one seeded physics trial of each shipped floor subtask policy and render it.

    python examples/subtask_videos.py [OUT_DIR]      # default docs/subtasks

For walk, left turn and right turn: the shipped policy (``walk``, ``left-turn-stage1``,
``right-turn-stage1``) runs from its clip's first frame on the empty floor (walk: 8 s toward a
target 4 m ahead and to the left), joint actuators and contact physics only. Each trial becomes a
run folder (``scene.xml``, ``trajectory.npz``, ``result.json``) that ``scenesit render`` replays, and
``OUT_DIR/<subtask>.mp4`` with a follow camera. The sit video is ``make demo``'s
(``docs/sit_default.mp4``).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from scenesit.control.policy import load_policy
from scenesit.control.tasks import TASKS
from scenesit.control.vec_env import VecEnv
from scenesit.schema import Trajectory
from scenesit.sim.humanoid import add_humanoids, floor_spec

_TRIALS = {"walk": ("walk", 8.0), "left-turn": ("left-turn-stage1", 4.2), "right-turn": ("right-turn-stage1", 4.2)}


def record(subtask: str, policy: str, seconds: float, seed: int = 0) -> tuple[np.ndarray, dict]:
    """(qpos (T, 28) at 60 Hz, result) of one trial of ``policy`` from its clip's first frame."""
    cls = TASKS[subtask]
    extra = {**cls.default_config().extra, **({"stage": 2} if subtask == "walk" else {})}
    config = cls.with_overrides(rsi=0.0, start_yaw_noise=0.0, max_steps=int(seconds * 60) + 1, extra=extra)
    env = VecEnv(cls, 1, config=config, seed=seed)
    net = load_policy(policy).net
    obs = env.reset()
    if subtask == "walk":
        env.task.set_target(0, env.batch.sim.qpos[0, :2] + [3.0, 2.0], env.batch.sim)
        obs = env.observe()
    frames, fell = [env.batch.sim.qpos[0].copy()], False
    for _ in range(int(seconds * 60)):
        obs, _, term, _, _ = env.step(net.act(obs))
        if term[0]:
            fell = True
            break
        frames.append(env.batch.sim.qpos[0].copy())
    success = bool(env.task.success(env.batch.sim)[0]) and not fell
    env.close()
    return np.array(frames), {"subtask": subtask, "policy": policy, "kinematic": False, "fell": fell,
                              "success": success, "seconds": round(len(frames) / 60, 3)}


def main(out_dir: str = "docs/subtasks") -> None:
    """Record and render every floor subtask into ``out_dir``."""
    from scenesit.render import render_run

    out = Path(out_dir)
    for subtask, (policy, seconds) in _TRIALS.items():
        qpos, result = record(subtask, policy, seconds)
        run = Path("runs/subtasks") / subtask
        run.mkdir(parents=True, exist_ok=True)
        spec = floor_spec()
        add_humanoids(spec, 1)
        (run / "scene.xml").write_text(spec.to_xml())
        Trajectory(qpos=qpos, time=np.arange(len(qpos)) / 60.0, fps=60.0).save(run / "trajectory.npz")
        (run / "result.json").write_text(json.dumps({"people": [result]}, indent=1) + "\n")
        render_run(run, out / f"{subtask}.mp4", camera="follow", size=(480, 360), fps=30, stills=False)
        print(subtask, result)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", nargs="?", default="docs/subtasks")
    main(parser.parse_args().out_dir)
