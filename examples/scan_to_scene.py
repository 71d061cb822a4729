"""From a room scan to a MuJoCo scene with a seated humanoid, and a picture of it.

    .venv/bin/python examples/scan_to_scene.py [SCAN] [--out DIR]

Detects the seats of SCAN (default: the bundled default room), builds its physics scene,
places a humanoid in the sitting pose on the first seat, lets physics settle for 2 s, and
renders the result to DIR/seated.png.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np

from scenesit.pipeline import build_scene
from scenesit.render import Camera, Renderer
from scenesit.sim import HumanoidIndex, add_humanoids, load_scene, set_pose, sitting_qpos
from scenesit.render.video import write_png

_ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Parse arguments, build, settle, render."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scan", nargs="?", default=str(_ROOT / "scenes" / "default" / "scan.ply"))
    parser.add_argument("--out", default=str(_ROOT / "runs" / "example"))
    args = parser.parse_args()
    out = Path(args.out)

    spec, seats = load_scene(build_scene(args.scan, out / "scene", progress=True))
    if not seats.seats:
        raise SystemExit(f"no seats found in {args.scan}")
    seat = seats.seats[0]
    print(f"{len(seats.seats)} seats; sitting on seat {seat.id} ({seat.kind}) at {np.round(seat.center, 2)}")

    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = HumanoidIndex.from_model(model, prefix)
    set_pose(model, data, idx, sitting_qpos(seat.center, seat.yaw))  # PD targets hold the pose
    mujoco.mj_step(model, data, nstep=int(2.0 / model.opt.timestep))
    pelvis = data.xpos[idx.pelvis_body]
    print(f"after 2 s of physics the pelvis is {np.linalg.norm(pelvis - seat.center):.3f} m from the seat center")

    xml = out / "seated.xml"
    xml.write_text(spec.to_xml())  # load_scene's meshdir is absolute: this file loads from here
    eye = seat.center + 2.2 * seat.forward + [0.0, 0.0, 1.2]
    with Renderer(model, 640, 480, model_path=xml, seats=seats.seats) as renderer:
        image = renderer.render(data, Camera(eye=eye, target=seat.center + [0.0, 0.0, 0.2]))
    write_png(out / "seated.png", image)
    print(f"wrote {out / 'seated.png'}")


if __name__ == "__main__":
    main()
