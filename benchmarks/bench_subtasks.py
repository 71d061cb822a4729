"""Table 2: every shipped subtask policy's success rate, from the clip's first frame and after its predecessor.

Each row is one ``scenesit evaluate-subtask`` call (seeds from 1000, never used by the tests or in
training) with the policy named in its column, run as its metadata says (``walk-sym`` mirrored toward its
right); policies not shipped yet are listed as such. Sit is also measured on held-out chair styles. The training cost comes from each policy's metadata.

Run: ``python -m benchmarks.bench_subtasks [TRIALS]`` (default 200; writes benchmarks/results/subtasks.md).
"""
from __future__ import annotations

import json
import os
import sys

from scenesit.control.evaluate_subtask import evaluate_subtask
from scenesit.control.policy import POLICIES_DIR, load_policy_file

_ROWS = (  # (label, subtask, policy file, from_subtask, chairs, walk mode, paper figure)
    ("walk to a target 3-5 m away", "walk", "walk", None, "train", "target", "-"),
    ("walk to a target 3-5 m away, from standing", "walk", "walk", None, "train", "target-standing", "-"),
    ("walk 30 s without a fall", "walk", "walk", None, "train", "endurance", "-"),
    ("walk to a target 3-5 m away, mirrored toward targets on its right (beyond the paper)", "walk", "walk-sym", None,
     "train", "target", "-"),
    ("the same from standing", "walk", "walk-sym", None, "train", "target-standing", "-"),
    ("left turn, clip's first frame", "left-turn", "left-turn-stage1", None, "train", "", "87.02 %"),
    ("right turn, clip's first frame", "right-turn", "right-turn-stage1", None, "train", "", "67.59 %"),
    ("sit, clip's first frame", "sit", "sit-stage1", None, "train", "", "99.25 %"),
    ("sit, clip's first frame, held-out chair styles", "sit", "sit-stage1", None, "heldout", "", "-"),
    ("left turn after walk (fine-tuned)", "left-turn", "left-turn", "walk", "train", "", "51.12 %"),
    ("right turn after walk (fine-tuned)", "right-turn", "right-turn", "walk", "train", "", "58.31 %"),
    ("sit after a left turn (fine-tuned)", "sit", "sit", "left-turn", "train", "", "87.41 %"),
    ("sit after a right turn (fine-tuned)", "sit", "sit", "right-turn", "train", "", "87.41 %"),
    ("stop, clip's first frame (beyond the paper)", "stop", "stop-stage1", None, "train", "", "-"),
    ("stop after walk (fine-tuned; beyond the paper)", "stop", "stop", "walk", "train", "", "-"),
    ("step back, clip's first frame (beyond the paper)", "step-back", "step-back-stage1", None, "train", "", "-"),
    ("step back after a left turn (beyond the paper)", "step-back", "step-back", "left-turn", "train", "", "-"),
    ("step back after a right turn (beyond the paper)", "step-back", "step-back", "right-turn", "train", "", "-"),
)


def main(trials: int = 200) -> str:
    """Evaluate every row whose policy is shipped; return the markdown section."""
    lines = []
    for label, subtask, policy, after, chairs, mode, paper in _ROWS:
        path = POLICIES_DIR / f"{policy}.pt"
        if not path.is_file() or (after and not (POLICIES_DIR / f"{after}.pt").is_file()):
            lines.append(f"| {label} | `{policy}` | not shipped yet | | | | {paper} |")
            continue
        r = evaluate_subtask(subtask, trials=trials, seed=1000, from_subtask=after,
                             net=load_policy_file(subtask, path).net, chairs=chairs,
                             mode=(mode or "target").removesuffix("-standing"), standing=mode.endswith("standing"),
                             threads=2)
        meta_path = path.with_suffix(".json")
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
        cost = f"{meta.get('samples', 0) / 1e6:.1f}M / {meta.get('cpu_hours', 0):.2f} h"
        lines.append(f"| {label} | `{policy}` | {100 * r.success_rate:.1f} % ({r.falls} falls) | {r.mean_rp:.3f} "
                     f"| {r.min_dist_mean:.3f} | {cost} | {paper} |")
    return "\n".join([
        "## subtasks",
        "",
        f"Command: `python -m benchmarks.bench_subtasks {trials}` ({trials} trials per row, seed 1000, 2 stepping "
        f"threads, {os.cpu_count()} cores). Success definitions: `scenesit.control.evaluate_subtask`. rp: mean "
        "pose similarity; min dist: sit, pelvis to seat centre (m), walk, root to target (m). Training cost: "
        "samples / CPU-hours of the policy and the stages it was fine-tuned from.",
        "",
        "| trial | policy | success | mean rp | min dist mean (m) | training samples / CPU-hours | paper |",
        "|---|---|---|---|---|---|---|",
        *lines,
    ])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("subtasks", main(int(sys.argv[1]) if len(sys.argv) > 1 else 200))
