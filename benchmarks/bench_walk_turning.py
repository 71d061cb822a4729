"""How the shipped walks turn toward a target at each azimuth: the measurement behind ``approach.RIGHT_TURN_COST``.

Each trial walks 2 s toward a target straight ahead (a DESIGN.md Zone-1 spawn on a procedural chair,
``meta.MetaEnv``), then 2 s toward a target 2 m out at a fixed azimuth in the heading frame (re-aimed at
every 2 Hz decision, as the rules do); the figure is the heading change over those 2 s, degrees (+ left).
A trial that falls is left out (its world respawns). Each walk runs the same seeded trials: ``walk`` and
``walk-sym`` (the same network run mirrored toward targets more than 45 degrees to its right,
``policy.SymmetricWalk``).

    .venv/bin/python -m benchmarks.bench_walk_turning [--trials 12]
"""
from __future__ import annotations

import argparse
import math

import numpy as np

AZIMUTHS = (-150, -120, -90, -60, -30, 30, 60, 90, 120, 150)
"""Target azimuths, degrees (+ left)."""


WALKS = ("walk", "walk-sym")
"""The shipped walks measured."""


def measure(trials: int = 12, seed: int = 5, walk: str = "walk") -> dict[int, np.ndarray]:
    """Azimuth (degrees) -> the heading changes (degrees) of the trials that did not fall, for the shipped
    policy ``walk``."""
    from scenesit.control.meta import MetaEnv
    from scenesit.control.policy import load_policy
    from scenesit.control.reference import yaw_pitch_roll
    n = len(AZIMUTHS) * trials
    env = MetaEnv(n, zones=(1,), seed=seed, policies={"walk": load_policy(walk).net})
    try:
        env.reset()
        action = np.zeros((n, 3))
        action[:, 1] = 2.0
        fell = np.zeros(n, dtype=bool)
        for _ in range(4):
            _, _, term, _, _ = env.step(action)
            fell |= term
        yaw0 = yaw_pitch_roll(env.batch.sim.qpos[:, 3:7])[:, 0].copy()
        az = np.radians(np.tile(AZIMUTHS, trials))
        action[:, 1], action[:, 2] = 2.0 * np.cos(az), 2.0 * np.sin(az)
        for _ in range(4):
            _, _, term, _, _ = env.step(action)
            fell |= term
        yaw1 = yaw_pitch_roll(env.batch.sim.qpos[:, 3:7])[:, 0]
    finally:
        env.close()
    turn = np.degrees((yaw1 - yaw0 + math.pi) % (2 * math.pi) - math.pi)
    return {a: turn[(np.tile(AZIMUTHS, trials) == a) & ~fell] for a in AZIMUTHS}


def main(trials: int = 12) -> str:
    """Measure and return the markdown section."""
    res = {walk: measure(trials, walk=walk) for walk in WALKS}
    columns = " | ".join(f"`{w}`: trials, median (deg), 10-90 % (deg)" for w in WALKS)
    rows = [f"| target azimuth (deg, + left) | {columns} |", "|---|" + "---|" * len(WALKS)]
    for a in AZIMUTHS:
        cells = []
        for w in WALKS:
            t = res[w][a]
            lo, mid, hi = (np.percentile(t, q) if len(t) else float("nan") for q in (10, 50, 90))
            cells.append(f"{len(t)}, {mid:+.0f}, {lo:+.0f} to {hi:+.0f}")
        rows.append(f"| {a:+d} | " + " | ".join(cells) + " |")
    return "\n".join(["## The walk's turning toward a target", "",
                      f"Command: `.venv/bin/python -m benchmarks.bench_walk_turning --trials {trials}` (each shipped "
                      "walk, 2 s straight, then 2 s toward a target 2 m out at the azimuth: the heading change in those "
                      "2 s; falls left out).", "", *rows, ""])


if __name__ == "__main__":
    from benchmarks.run import write_section

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=12)
    a = parser.parse_args()
    write_section("walk_turning", main(a.trials))
