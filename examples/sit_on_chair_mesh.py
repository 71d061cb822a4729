"""Sit one person on a chair mesh of your own, from a start of your choosing.

    .venv/bin/python examples/sit_on_chair_mesh.py [CHAIR_MESH] [--start X,Y,YAW] [--out DIR]

CHAIR_MESH is any mesh trimesh reads (.obj, .ply, .glb, ...; metres; ``--y-up`` for a Y-up one); without
one, a procedural armchair is written to DIR/armchair.obj first. The chair is stood at the origin on a
6 x 6 m floor slab (DIR/chair_on_floor.ply), the scene is built from that mesh like any scan
(``build-scene``: seats detected, the chair repaired and convex-decomposed), and ``scenesit.pipeline.sit``
walks the person from the start (default: 2 m in front of the seat, facing it) to the seat and sits down
with the rule-timed hierarchy; DIR/run/video.mp4 shows it.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]


def chair_on_floor(chair: str, out: Path, y_up: bool) -> Path:
    """Write ``out``: the chair mesh standing on z = 0 over the origin (Z-up), on a 6 x 6 m floor slab."""
    import trimesh
    mesh = trimesh.load(chair, force="mesh")
    if y_up:
        mesh.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))
    lo, hi = mesh.bounds
    mesh.apply_translation([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    floor = trimesh.creation.box([6.0, 6.0, 0.05])
    floor.apply_translation([0.0, 0.0, -0.025])
    trimesh.util.concatenate([mesh, floor]).export(out)
    return out


def main() -> None:
    """Prepare the chair, build its scene, sit, print the outcome."""
    from scenesit.pipeline import build_scene, sit
    from scenesit.sim import load_scene

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("chair", nargs="?", help="chair mesh (default: a procedural armchair)")
    parser.add_argument("--start", help="x,y,yaw (world metres, radians; default 2 m in front of the seat)")
    parser.add_argument("--out", default=str(_ROOT / "runs" / "example_chair_mesh"))
    parser.add_argument("--y-up", action="store_true", help="the mesh is Y-up")
    parser.add_argument("--no-video", action="store_true")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    chair = args.chair
    if chair is None:
        from scenesit.synth.furniture import make_chair
        chair = str(out / "armchair.obj")
        make_chair("armchair", np.random.default_rng(0)).mesh.export(chair)
    scene = build_scene(chair_on_floor(chair, out / "chair_on_floor.ply", args.y_up), out / "scene", progress=True)
    seats = load_scene(scene)[1].seats
    if not seats:
        raise SystemExit(f"no seat found on {chair}")
    seat = seats[0]
    if args.start:
        start = tuple(float(v) for v in args.start.split(","))
    else:
        xy = seat.center[:2] + 2.0 * seat.forward[:2]
        start = (float(xy[0]), float(xy[1]), math.atan2(-seat.forward[1], -seat.forward[0]))
    report = sit(scene, out / "run", seat=seat.id, start=start, video=not args.no_video, force=True, progress=True)
    person = report.people[0]
    print(f"seat {seat.id} ({seat.kind}, {seat.height:.2f} m): {'seated' if person.success else 'not seated'} "
          f"after {' -> '.join(person.subtasks)}; min dist {person.min_dist:.2f} m; run folder {out / 'run'}")


if __name__ == "__main__":
    main()
