"""Environment speed: subtask samples per second against the raw physics they step, in one run.

For walk (empty floor) and sit (procedural chairs), ``VecEnv`` with 64 worlds and a fixed residual
action is stepped for ``_STEPS`` control steps on 1 and on 2 threads; the baseline is a plain Python
loop of ``mj_step`` (4 physics steps per sample) on the same worlds' models and states, on one thread,
with no observations, rewards or resets. Ratio = (environment time per sample) / (physics time per
sample), on one thread (issue target: at most 1.3).

Run: ``python -m benchmarks.bench_control`` (writes benchmarks/results/control.md).
"""
from __future__ import annotations

import os
import time

import mujoco
import numpy as np

from scenesit.control.batch import SUBSTEPS
from scenesit.control.tasks import TASKS
from scenesit.control.vec_env import VecEnv

_N = 64
_STEPS = 300
_COMMAND = "python -m benchmarks.bench_control"


def _env_rate(name: str, threads: int) -> tuple[float, float]:
    """(samples per wall second, seconds of raw physics per sample) for one task."""
    env = VecEnv(TASKS[name], _N, threads=threads, seed=0,
                 config=TASKS[name].with_overrides(max_steps=10_000, rsi=0.0))
    env.reset()
    action = np.zeros((_N, 21))
    for _ in range(20):
        env.step(action)
    t0 = time.perf_counter()
    for _ in range(_STEPS):
        env.step(action)
    rate = _N * _STEPS / (time.perf_counter() - t0)
    # Raw physics on copies of the same states, one thread.
    datas = [mujoco.MjData(env.batch.world(i).model) for i in range(_N)]
    for i, d in enumerate(datas):
        src = env.batch.datas[i]
        d.qpos[:], d.qvel[:], d.ctrl[:] = src.qpos, src.qvel, src.ctrl
        mujoco.mj_forward(env.batch.world(i).model, d)
    t0 = time.perf_counter()
    for _ in range(_STEPS // 3):
        for i, d in enumerate(datas):
            mujoco.mj_step(env.batch.world(i).model, d, nstep=SUBSTEPS)
    physics = (time.perf_counter() - t0) / (_N * (_STEPS // 3))
    env.close()
    return rate, physics


def main() -> str:
    """Measure walk and sit environments; return the markdown section."""
    rows = []
    for name in ("walk", "sit"):
        one, physics = _env_rate(name, 1)
        two, _ = _env_rate(name, 2)
        rows.append(f"| {name} | {one:,.0f} | {two:,.0f} | {1 / physics:,.0f} | {one * physics:.2f} |")
    load = os.getloadavg()[0]
    return "\n".join([
        "## control",
        "",
        f"Command: `{_COMMAND}`. {_N} worlds, {_STEPS} control steps (60 Hz, 4 physics steps each at 240 Hz), "
        f"zero residual actions from the clip's first frame (falls and resets included); {os.cpu_count()} cores, "
        f"1-min load average {load:.1f} at the end.",
        "",
        "| task | env samples/s, 1 thread | env samples/s, 2 threads | raw mj_step samples/s, 1 thread "
        "| env / physics time per sample, 1 thread |",
        "|---|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("control", main())
