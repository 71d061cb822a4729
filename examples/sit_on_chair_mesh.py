"""Sit one person on a chair mesh of your own, from a start of your choosing.

    .venv/bin/python examples/sit_on_chair_mesh.py [CHAIR_MESH] [--start X,Y,YAW] [--out DIR]

CHAIR_MESH is any mesh scenesit reads (.obj, .ply, .glb, ...; metres; Z- or Y-up, found by where a seat
is); without one, a procedural armchair is written to DIR/armchair.obj first. The chair is stood at the
origin on a 6 x 6 m floor (``control.chair_mesh.chair_room_mesh``: DIR/chair_on_floor.ply), the
scene is built from that mesh like any scan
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


def main() -> None:
    """Prepare the chair, build its scene, sit, print the outcome."""
    from scenesit.control.chair_mesh import chair_room_mesh
    from scenesit.pipeline import build_scene, sit
    from scenesit.sim import load_scene

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("chair", nargs="?", help="chair mesh (default: a procedural armchair)")
    parser.add_argument("--start", help="x,y,yaw (world metres, radians; default 2 m in front of the seat)")
    parser.add_argument("--out", default=str(_ROOT / "runs" / "example_chair_mesh"))
    parser.add_argument("--no-video", action="store_true")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    chair = args.chair
    if chair is None:
        from scenesit.synth.furniture import make_chair
        chair = str(out / "armchair.obj")
        make_chair("armchair", np.random.default_rng(0)).mesh.export(chair)
    scene = build_scene(chair_room_mesh(chair, out / "chair_on_floor.ply"), out / "scene", progress=True)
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
