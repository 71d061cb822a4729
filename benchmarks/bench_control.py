"""Environment speed: subtask samples per second against the raw physics they step, in one run.

For walk (empty floor) and sit (procedural chairs), ``VecEnv`` with 64 worlds and a fixed residual
action is stepped for ``_STEPS`` control steps on 1 and on 2 threads. The physics baseline is the time
spent inside ``mj_step`` (4 physics steps per sample) in the same one-thread run, so both see the same
states; ratio = environment time / physics time (issue target: at most 1.3).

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
    """(samples per wall second, share of that time spent inside ``mj_step``) for one task.

    The physics share is measured in the same run: ``mj_step`` as ``control.batch`` calls it is wrapped
    in a timer (on one thread only; with two threads the calls overlap).
    """
    import scenesit.control.batch as batch

    env = VecEnv(TASKS[name], _N, threads=threads, seed=0,
                 config=TASKS[name].with_overrides(max_steps=10_000, rsi=0.0))
    env.reset()
    action = np.zeros((_N, 21))
    for _ in range(20):
        env.step(action)
    inside = [0.0]
    raw = mujoco.mj_step

    def timed(m, d, nstep=1):
        t = time.perf_counter()
        raw(m, d, nstep=nstep)
        inside[0] += time.perf_counter() - t

    batch.mujoco.mj_step = timed if threads == 1 else raw
    try:
        t0 = time.perf_counter()
        for _ in range(_STEPS):
            env.step(action)
        wall = time.perf_counter() - t0
    finally:
        batch.mujoco.mj_step = raw
    env.close()
    return _N * _STEPS / wall, inside[0] / wall


def main() -> str:
    """Measure walk and sit environments; return the markdown section."""
    rows = []
    for name in ("walk", "sit"):
        one, share = _env_rate(name, 1)
        two, _ = _env_rate(name, 2)
        rows.append(f"| {name} | {one:,.0f} | {two:,.0f} | {one / share:,.0f} | {1 / share:.2f} |")
    load = os.getloadavg()[0]
    return "\n".join([
        "## control",
        "",
        f"Command: `{_COMMAND}`. {_N} worlds, {_STEPS} control steps (60 Hz, 4 physics steps each at 240 Hz), "
        f"zero residual actions from the clip's first frame (falls and resets included); {os.cpu_count()} cores, "
        f"1-min load average {load:.1f} at the end.",
        "",
        "| task | env samples/s, 1 thread | env samples/s, 2 threads | physics alone, samples/s (1 thread) "
        "| env time / physics time, 1 thread |",
        "|---|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("control", main())
