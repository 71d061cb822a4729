"""Tables 1 and 3 of the paper: sitting down from a DESIGN.md spawn, every controller in the same run.

Each row is one ``scenesit evaluate`` call (seed 2000, never used by tests or checkpoint selection):
the Easy setting (Zone 1) and the Hard zones 2 and 3, on the procedural training chair styles, and
Easy on held-out styles. Controllers not shipped yet (the learned meta controller) are listed as such;
the non-hierarchical baselines (kinematic, holistic) run Easy only, as in the paper; kinematic success
is not defined (no physics: shown as -).

Run: ``python -m benchmarks.bench_evaluate [TRIALS] [WORKERS]`` (default 200 trials per row, 2 worker
processes; writes benchmarks/results/evaluate.md).
"""
from __future__ import annotations

import os
import sys

from scenesit.control.evaluate import evaluate
from scenesit.control.policy import POLICIES_DIR

_CONTROLLERS = (  # (controller, meta policy, label, paper Easy success / min dist)
    ("kinematic", None, "kinematic (holistic clip played, no physics)", "- / 1.266 m"),
    ("holistic", None, "physics, one imitation policy on the holistic clip", "0.00 % / 1.332 m"),
    ("scripted-left", None, "walk / left turn / sit (rule-timed)", "29.38 % / 0.391 m"),
    ("scripted-right", None, "walk / right turn / sit (rule-timed)", "23.01 % / 0.362 m"),
    ("scripted-nostop", None, "walk -> either turn -> sit (rule-timed)", "-"),
    ("scripted", None, "walk -> stop -> either turn -> sit (rule-timed; stop is beyond the paper)", "-"),
    ("scripted-back", None, "walk -> either turn -> step back if far -> sit (rule-timed; step back is beyond the paper)",
     "-"),
    ("meta", "meta-zone3", "learned meta, the paper's 57-d state and zone curriculum (PPO from scratch)",
     "31.61 % / 0.330 m"),
    ("meta", "meta-clone", "learned meta, planned state, the rules cloned (no PPO)", "-"),
    ("meta", "meta", "full model: learned meta, planned state, cloned then PPO, over the goal turns and its own sit",
     "31.61 % / 0.330 m"),
)
_SETTINGS = (("easy", "train"), ("zone2", "train"), ("zone3", "train"), ("easy", "heldout"))


def main(trials: int = 200, workers: int = 2) -> str:
    """Evaluate every controller in every setting; return the markdown section."""
    lines = []
    for controller, policy, label, paper in _CONTROLLERS:
        name = policy or controller
        if controller in ("meta", "holistic") and not (POLICIES_DIR / f"{name}.pt").is_file():
            lines.append(f"| {label} | not shipped yet | | | | | {paper} |")
            continue
        cells, wall = [], 0.0
        for setting, chairs in _SETTINGS:
            if controller in ("kinematic", "holistic") and setting != "easy":
                cells.append("-")
                continue
            r = evaluate(setting, controller, trials=trials, seed=2000, chairs=chairs, workers=workers, net=policy)
            wall += r.wall_s
            rate = "-" if controller == "kinematic" else f"{100 * r.success_rate:.1f} %"
            cells.append(rate + (f" / {r.min_dist_mean:.3f} m" if setting == "easy" else ""))
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {wall:.0f} | {paper} |")
    return "\n".join([
        "## evaluate",
        "",
        f"Command: `python -m benchmarks.bench_evaluate {trials} {workers}` ({trials} trials per cell, seed 2000, "
        f"{workers} worker processes, {os.cpu_count()} cores). Protocol: DESIGN.md (spawn 1.75-2.25 m from the seat, "
        "zone by azimuth, success = pelvis on the seat 3.0 s unbroken, 20 s limit); `scenesit.control.evaluate`.",
        "",
        "| controller | Easy success / min dist | Zone 2 | Zone 3 | Easy, held-out chairs | wall (s) | paper Easy |",
        "|---|---|---|---|---|---|---|",
        *lines,
    ])


if __name__ == "__main__":
    from benchmarks.run import write_section

    args = [int(a) for a in sys.argv[1:3]]
    write_section("evaluate", main(*args))
