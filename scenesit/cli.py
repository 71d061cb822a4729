"""The ``scenesit`` command line: parse arguments, call the library, report.

Thin on purpose: each verb's handler calls one library function (``pipeline`` for the
multi-stage verbs). Any ``ScenesitError`` becomes one line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

from scenesit.errors import ScenesitError

_Handler = Callable[[argparse.Namespace], int | None]


def _parse_floats(text: str, n: int, name: str) -> list[float]:
    """Parse 'a,b,c' into n floats, or raise a user error naming the argument."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != n:
        raise ScenesitError(f"{name} should be {n} comma-separated numbers: got {text!r}")
    return values


def _parse_size(text: str) -> tuple[int, int]:
    """Parse 'WxH' into positive ints, or raise a user error."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ScenesitError(f"--size should be WIDTHxHEIGHT in pixels, e.g. 640x480: got {text!r}") from None
    if w <= 0 or h <= 0:
        raise ScenesitError(f"--size should be positive: got {text!r}")
    return w, h


def _add_frame_args(p: argparse.ArgumentParser) -> None:
    """--up and --units: the input's frame, detected unless given."""
    p.add_argument("--up", choices=("auto", "z", "y"), default="auto", help="the scan's up axis")
    p.add_argument("--units", choices=("auto", "m", "cm", "mm"), default="auto", help="the scan's length unit")


# --- verbs -------------------------------------------------------------------------------
# Each verb: _add_<verb>(subparsers) builds its parser, _cmd_<verb>(args) runs it.


def _add_make_room(sub) -> None:
    p = sub.add_parser("make-room", help="procedural room + simulated scan + truth.json")
    p.add_argument("--seed", type=int, default=0, help="random seed of the room")
    p.add_argument("--out", required=True, help="output folder (scan.ply, room.ply, truth.json)")
    p.add_argument("--points", type=int, default=300_000, help="scan points (default 300000)")
    p.set_defaults(func=_cmd_make_room)


def _cmd_make_room(args: argparse.Namespace) -> int:
    from scenesit.schema import SeatsDocument
    from scenesit.synth import make_room

    out = make_room(args.seed, args.out, n_points=args.points)
    truth = SeatsDocument.load(out / "truth.json")
    print(f"{out}: scan.ply ({args.points} points), room.ply, truth.json "
          f"({len(truth.seats)} seats on {len({s.object_id for s in truth.seats})} objects)")
    return 0


def _add_reconstruct(sub) -> None:
    p = sub.add_parser("reconstruct", help="clean, align to gravity and mesh a scan")
    p.add_argument("scan", help="scan file (.ply .pcd .xyz .txt .npz .npy .obj .glb)")
    p.add_argument("--out", required=True, help="output mesh (.ply)")
    p.add_argument("--method", choices=("poisson", "bpa"), default="poisson",
                   help="screened Poisson (default) or ball pivoting")
    _add_frame_args(p)
    p.add_argument("--target-faces", type=int, default=200_000, help="decimate to at most N faces (0: never)")
    p.add_argument("--json", action="store_true", help="print a JSON summary (faces, input_to_world)")
    p.set_defaults(func=_cmd_reconstruct)


def _cmd_reconstruct(args: argparse.Namespace) -> int:
    import json
    import time

    from scenesit.reconstruct import MeshParams, reconstruct

    if args.target_faces < 0:
        raise ScenesitError(f"--target-faces should be >= 0: got {args.target_faces}")
    start = time.perf_counter()
    mesh = reconstruct(args.scan, args.out, method=args.method, up=args.up, units=args.units,
                       params=MeshParams(target_faces=args.target_faces), progress=not args.json)
    summary = {"input": args.scan, "out": args.out, "vertices": len(mesh.vertices), "faces": len(mesh.faces),
               "input_to_world": mesh.input_to_world.tolist(), "wall_s": round(time.perf_counter() - start, 2)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.out}: {summary['faces']} faces, {summary['vertices']} vertices ({summary['wall_s']} s)")
    return 0


def _add_detect_seats(sub) -> None:
    p = sub.add_parser("detect-seats", help="find every place a person can sit")
    p.add_argument("scan", help="scan or mesh file")
    p.add_argument("--json", action="store_true", help="print the seats JSON document")
    _add_frame_args(p)
    p.set_defaults(func=_cmd_detect_seats)


def _cmd_detect_seats(args: argparse.Namespace) -> int:
    from pathlib import Path

    from scenesit.affordance import detect, seats_document, seats_table
    from scenesit.reconstruct import prepare

    world = prepare(args.scan, up=args.up, units=args.units)
    doc = seats_document(detect(world), args.scan)
    if args.json:
        print(doc.dumps())
    else:
        seats_table(doc)
    if not doc.seats:
        print(f"scenesit detect-seats: no seats found in {Path(args.scan).name}", file=sys.stderr)
    return 0


def _add_build_scene(sub) -> None:
    p = sub.add_parser("build-scene", help="assemble a MuJoCo scene from a scan or mesh")
    p.add_argument("scan", help="scan or mesh file")
    p.add_argument("--out", required=True, help="output folder (scene.xml, meshes/, seats.json, manifest.json)")
    p.add_argument("--dynamic-furniture", action="store_true",
                   help="seating objects become free bodies (mass from volume); default: static")
    _add_frame_args(p)
    p.set_defaults(func=_cmd_build_scene)


def _cmd_build_scene(args: argparse.Namespace) -> int:
    import json

    from scenesit.pipeline import build_scene

    def note(text: str) -> None:
        print(f"scenesit build-scene: note: {text}", file=sys.stderr)

    out = build_scene(args.scan, args.out, dynamic_furniture=args.dynamic_furniture, up=args.up,
                      units=args.units, progress=True, note=note)
    manifest = json.loads((out / "manifest.json").read_text())
    hulls = sum(o["hulls"] for o in manifest["objects"])
    print(f"{out / 'scene.xml'}: {len(manifest['objects'])} objects ({hulls} hulls), {manifest['seats']} seats, "
          f"{manifest['walls']} walls, built in {sum(manifest['timings_s'].values()):.1f} s")
    return 0


def _add_play_clip(sub) -> None:
    p = sub.add_parser("play-clip", help="play a reference clip (or a BVH) kinematically")
    p.add_argument("clip", help="walk, left-turn, right-turn, sit, or FILE.bvh")
    p.add_argument("--scene", help="scene folder from build-scene (default: empty floor)")
    p.add_argument("--out", required=True, help="run folder to write")
    p.set_defaults(func=_cmd_play_clip)


def _cmd_play_clip(args: argparse.Namespace) -> int:
    from scenesit.motion.playback import play_clip
    res = play_clip(args.clip, args.out, scene=args.scene)
    if res.note:
        print(f"scenesit play-clip: note: {res.note}", file=sys.stderr)
    seat = "" if res.seat is None else f", ends on seat {res.seat} (min dist {res.min_dist:.3f} m)"
    print(f"{res.run}: {res.clip}, {res.frames} frames, {res.duration:.2f} s, kinematic{seat}")
    return 0


def _add_render(sub) -> None:
    p = sub.add_parser("render", help="render a run folder to mp4 (+ thumbnail and contact sheet PNGs)")
    p.add_argument("run", help="run folder (scene.xml + trajectory.npz, optional seats.json)")
    p.add_argument("--out", required=True, help="output video (.mp4, H.264 yuv420p)")
    p.add_argument("--camera", default="auto", choices=("auto", "fixed", "orbit", "follow"),
                   help="auto/fixed: one view framing the action; orbit: circle it; follow: track the first pelvis")
    p.add_argument("--eye", help="camera position X,Y,Z in metres (world frame)")
    p.add_argument("--target", help="point the camera looks at X,Y,Z in metres (world frame)")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels, both even")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second")
    p.add_argument("--thumbnail", help="thumbnail PNG (default: beside the video, NAME.png)")
    p.add_argument("--contact-sheet", help="contact sheet PNG (default: beside the video, NAME_sheet.png)")
    p.add_argument("--no-stills", action="store_true", help="write the video only")
    p.add_argument("--backend", help="headless GL backend: auto (EGL, then OSMesa), egl, osmesa")
    p.add_argument("--json", action="store_true", help="print what was written as JSON")
    p.set_defaults(func=_cmd_render)


def _cmd_render(args: argparse.Namespace) -> int:
    import json

    from scenesit.render import render_run

    eye = _parse_floats(args.eye, 3, "--eye") if args.eye else None
    target = _parse_floats(args.target, 3, "--target") if args.target else None
    result = render_run(args.run, args.out, camera=args.camera, size=_parse_size(args.size), fps=args.fps,
                        eye=eye, target=target, thumbnail=args.thumbnail, sheet=args.contact_sheet,
                        stills=not args.no_stills, progress=sys.stderr.isatty() and not args.json,
                        backend=args.backend)
    written = [p for p in (result.video, result.thumbnail, result.contact_sheet) if p is not None]
    if args.json:
        print(json.dumps({"video": str(result.video), "thumbnail": str(result.thumbnail or ""),
                          "contact_sheet": str(result.contact_sheet or ""), "frames": result.frames,
                          "size": list(result.size), "fps": result.fps, "wall_s": round(result.wall_s, 3),
                          "render_fps": round(result.render_fps, 2)}))
    else:
        print(f"wrote {', '.join(map(str, written))}: {result.frames} frames {result.size[0]}x{result.size[1]} "
              f"at {result.fps:g} fps ({result.render_fps:.1f} frames/s rendered)")
    return 0


_VERBS = (_add_make_room, _add_reconstruct, _add_detect_seats, _add_build_scene,
          _add_play_clip, _add_render)


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one line on stderr (exit 2), like every other error."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every verb."""
    parser = _Parser(
        prog="scenesit", description="scene-aware living-space simulation: scan -> scene -> seated humans")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    for add in _VERBS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``scenesit`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ScenesitError as exc:
        print(f"scenesit {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"scenesit {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
