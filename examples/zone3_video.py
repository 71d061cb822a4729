"""A Zone-3 start on video: the person begins behind the chair, walks round it and sits down.

    .venv/bin/python examples/zone3_video.py [--tries N] [--seed S] [--controller meta|scripted] [--out DIR] [--video PATH]

A procedural armchair stands on a floor (``control.chair_mesh.chair_room_mesh``) and its scene is
built like any scan. Starts are drawn by the DESIGN.md protocol in Zone 3 (``meta.spawn_pose``: 1.75-2.25
m from the seat centre, more than 150 degrees from its forward direction, facing the seat +- 15
degrees), one seeded start per try, and each runs ``pipeline.sit`` (the learned meta controller over the
shipped policies by default, or the rule-timed hierarchy; physics only) until one seats the person; that run is repeated with video (the
simulation is deterministic) and copied to PATH (default docs/zone3.mp4). Prints every try's outcome.
"""
from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Build the chair's scene, try Zone-3 starts, film the first success."""
    from scenesit.control.chair_mesh import chair_room_mesh
    from scenesit.control.meta import spawn_pose
    from scenesit.pipeline import build_scene, sit
    from scenesit.sim import load_scene
    from scenesit.synth.furniture import make_chair

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--controller", default="meta", help="meta (the full model) or scripted (rule-timed)")
    parser.add_argument("--out", default=str(_ROOT / "runs" / "zone3"))
    parser.add_argument("--video", default=str(_ROOT / "docs" / "zone3.mp4"))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    make_chair("armchair", np.random.default_rng(0)).mesh.export(out / "armchair.obj")
    scene = build_scene(chair_room_mesh(out / "armchair.obj", out / "chair_on_floor.ply"), out / "scene")
    seat = load_scene(scene)[1].seats[0]
    rng = np.random.default_rng(args.seed)
    for k in range(args.tries):
        start = tuple(float(v) for v in spawn_pose(seat.center, seat.forward, 3, rng))
        report = sit(scene, out / "try", seat=seat.id, start=start, force=True, controller=args.controller)
        person = report.people[0]
        print(f"try {k}: start {np.round(start, 2).tolist()} -> {'seated' if person.success else 'not seated'} "
              f"({' -> '.join(person.subtasks)}, min dist {person.min_dist:.2f} m)")
        if person.success:
            sit(scene, out / "run", seat=seat.id, start=start, video=True, force=True, controller=args.controller)
            Path(args.video).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(out / "run" / "video.mp4", args.video)
            print(f"video: {args.video} (run folder {out / 'run'})")
            return
    raise SystemExit(f"none of {args.tries} Zone-3 starts was seated")


if __name__ == "__main__":
    main()
