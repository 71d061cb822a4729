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


def _parse_policies(items: list[str] | None) -> dict[str, str]:
    """Parse repeated 'SUBTASK=FILE' into {subtask: file}, or raise a user error."""
    out = {}
    for item in items or ():
        subtask, sep, path = item.partition("=")
        if not sep or not subtask or not path:
            raise ScenesitError(f"--policy should be SUBTASK=FILE (e.g. sit=training/sit-stage4/best.pt): got {item!r}")
        out[subtask] = path
    return out


def _add_policy_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--policy", action="append", metavar="SUBTASK=FILE",
                   help="run this weights file (a training run's best.pt or policy.pt) instead of the shipped "
                        "policy of SUBTASK (walk, left-turn, right-turn, sit, stop, step-back); repeatable")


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


def _add_input_args(p: argparse.ArgumentParser) -> None:
    """--allow-partial and the RGB-D frame flags (SCAN is then the colour image)."""
    p.add_argument("--allow-partial", action="store_true",
                   help="read what a truncated file holds (a warning) instead of failing")
    p.add_argument("--depth", help="depth image (16-bit PNG, NYU .pgm): SCAN is then its colour image")
    p.add_argument("--intrinsics", help="with --depth: fx,fy,cx,cy in pixels, e.g. 525,525,319.5,239.5")
    p.add_argument("--depth-scale", type=float, default=1000.0,
                   help="with --depth: depth units per metre (1000: mm, as RealSense/Kinect; TUM 5000)")
    p.add_argument("--depth-trunc", type=float, default=8.0, help="with --depth: ignore depth beyond this (m)")


def _input_kwargs(args: argparse.Namespace) -> dict:
    """{allow_partial, rgbd} for ``prepare``/``reconstruct``/``build_scene`` from _add_input_args' flags."""
    from scenesit.reconstruct import Intrinsics, RGBDInput

    if args.depth is None:
        if args.intrinsics is not None:
            raise ScenesitError("--intrinsics goes with --depth D.png (an RGB-D frame)")
        return {"allow_partial": args.allow_partial}
    if args.intrinsics is None:
        raise ScenesitError("--depth needs --intrinsics fx,fy,cx,cy (pixels) of the camera")
    rgbd = RGBDInput(depth=args.depth, intrinsics=Intrinsics.parse(args.intrinsics),
                     depth_scale=args.depth_scale, depth_trunc=args.depth_trunc)
    return {"allow_partial": args.allow_partial, "rgbd": rgbd}


# --- verbs -------------------------------------------------------------------------------
# Each verb: _add_<verb>(subparsers) builds its parser, _cmd_<verb>(args) runs it.


def _add_make_room(sub) -> None:
    p = sub.add_parser("make-room", help="procedural room + simulated scan + truth.json")
    p.add_argument("--seed", type=int, default=0, help="random seed of the room")
    p.add_argument("--out", required=True, help="output folder (scan.ply, room.ply, truth.json)")
    p.add_argument("--points", type=int, default=300_000, help="scan points (default 300000)")
    p.add_argument("--realism", choices=("easy", "hard"), default="easy",
                   help="easy: one room, pieces apart (default); hard: L-shaped/multi-room plans, furniture "
                        "touching, bar stools, sectionals, clutter, one walking scan path")
    p.set_defaults(func=_cmd_make_room)


def _cmd_make_room(args: argparse.Namespace) -> int:
    from scenesit.schema import SeatsDocument
    from scenesit.synth import make_room

    out = make_room(args.seed, args.out, n_points=args.points, realism=args.realism)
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
    _add_input_args(p)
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
                       params=MeshParams(target_faces=args.target_faces), progress=not args.json,
                       **_input_kwargs(args))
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
    _add_input_args(p)
    p.set_defaults(func=_cmd_detect_seats)


def _cmd_detect_seats(args: argparse.Namespace) -> int:
    from pathlib import Path

    from scenesit.affordance import detect, seats_document, seats_table
    from scenesit.reconstruct import prepare

    world = prepare(args.scan, up=args.up, units=args.units, **_input_kwargs(args))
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
    _add_input_args(p)
    p.set_defaults(func=_cmd_build_scene)


def _cmd_build_scene(args: argparse.Namespace) -> int:
    import json

    from scenesit.pipeline import build_scene

    def note(text: str) -> None:
        print(f"scenesit build-scene: note: {text}", file=sys.stderr)

    out = build_scene(args.scan, args.out, dynamic_furniture=args.dynamic_furniture, up=args.up,
                      units=args.units, progress=True, note=note, **_input_kwargs(args))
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


def _add_train(sub) -> None:
    p = sub.add_parser("train", help="train a subtask controller with PPO (resumable), or every stage in order")
    p.add_argument("subtask", choices=("walk", "left-turn", "right-turn", "sit", "stop", "step-back", "subtasks", "meta",
                                       "baselines"),
                   help="the subtask, 'subtasks' for the whole staged curriculum (training/<stage>/), 'meta' "
                        "for the meta controller's zone curriculum over the shipped subtask policies, or "
                        "'baselines' for the holistic imitation baseline")
    p.add_argument("--out", help="run folder (default training/<subtask>; the curriculum: its root folder)")
    p.add_argument("--resume", action="store_true", help="continue from the run folder's checkpoint")
    p.add_argument("--samples", type=int, default=2_000_000, help="total environment samples to train to")
    p.add_argument("--stage", type=int, choices=(1, 2), default=1,
                   help="walk: 1 imitates the clip's velocity, 2 walks toward targets")
    p.add_argument("--init-from", help="start from these weights (a policy.pt): fine-tuning")
    p.add_argument("--start-bank", help="npz of start states (end states of the preceding subtask)")
    p.add_argument("--only", nargs="*", default=(), metavar="STAGE",
                   help="with 'subtasks', 'meta' or 'baselines': train only these stages (names as in training/)")
    p.add_argument("--envs", type=int, default=64, help="parallel worlds")
    p.add_argument("--threads", type=int, default=1, help="physics stepping threads (cores)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_cmd_train)


def _cmd_train(args: argparse.Namespace) -> int:
    if args.envs <= 0 or args.threads <= 0 or args.samples <= 0:
        raise ScenesitError("--envs, --threads and --samples should be positive")
    if args.subtask in ("subtasks", "meta", "baselines"):
        from scenesit.control.curriculum import BASELINE_STAGES, META_STAGES, STAGES, run_curriculum
        stages = {"subtasks": STAGES, "meta": META_STAGES, "baselines": BASELINE_STAGES}[args.subtask]
        unknown = sorted(set(args.only) - {s.run for s in stages})
        if unknown:
            raise ScenesitError(f"unknown stage {unknown[0]!r}: expected one of {', '.join(s.run for s in stages)}")
        run_curriculum(args.out or "training", only=tuple(args.only), threads=args.threads, n_envs=args.envs,
                       stages=stages)
        return 0
    from pathlib import Path

    from scenesit.control.ppo import Args, train
    for path in (args.init_from, args.start_bank):
        if path is not None and not Path(path).is_file():
            raise ScenesitError(f"file not found: {path}")
    overrides: dict = {"extra": {"stage": args.stage}} if args.subtask == "walk" else {}
    if args.start_bank:
        overrides["start_bank"] = args.start_bank
    out = train(Args(task=args.subtask, out=args.out or f"training/{args.subtask}", samples=args.samples,
                     resume=args.resume, init_from=args.init_from, task_overrides=overrides, n_envs=args.envs,
                     threads=args.threads, seed=args.seed))
    print(f"trained {args.subtask}: {out}/policy.pt (log {out}/log.csv, curve {out}/curve.png)")
    return 0


def _add_evaluate_subtask(sub) -> None:
    p = sub.add_parser("evaluate-subtask", help="success rate of a shipped subtask policy (paper Table 2)")
    p.add_argument("subtask", choices=("walk", "left-turn", "right-turn", "sit", "stop", "step-back"))
    p.add_argument("--from-subtask", help="start from end states of this preceding subtask")
    p.add_argument("--chair", help="sit: a chair mesh (.obj/.ply/.glb, metres) instead of procedural chairs")
    p.add_argument("--chairs", choices=("train", "heldout"), default="train", help="sit: procedural chair styles")
    p.add_argument("--mode", choices=("target", "endurance"), default="target",
                   help="walk: reach a target 3-5 m away, or walk 30 s without a fall")
    p.add_argument("--standing", action="store_true",
                   help="start from the standing pose at rest (as populate-room spawns people)")
    p.add_argument("--policy", help="a policy.pt to evaluate instead of the shipped one (a shipped .pt runs as "
                   "its metadata JSON says)")
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--threads", type=int, default=2, help="stepping threads (cores)")
    p.add_argument("--json", action="store_true", help="print the JSON report")
    p.set_defaults(func=_cmd_evaluate_subtask)


def _cmd_evaluate_subtask(args: argparse.Namespace) -> int:
    import json

    from scenesit.control.evaluate_subtask import evaluate_subtask
    from scenesit.control.policy import load_policy_file
    if args.trials <= 0 or args.threads <= 0:
        raise ScenesitError("--trials and --threads should be positive")
    net = load_policy_file(args.subtask, args.policy).net if args.policy else None
    report = evaluate_subtask(args.subtask, trials=args.trials, seed=args.seed, from_subtask=args.from_subtask,
                              net=net, chairs=args.chairs, chair_mesh=args.chair, mode=args.mode,
                              standing=args.standing, threads=args.threads, progress=sys.stderr.isatty() and not args.json)
    if args.json:
        print(json.dumps(report.to_json()))
    else:
        print(f"{args.subtask}: success {100 * report.success_rate:.1f} % of {report.trials} trials "
              f"({report.falls} falls, mean rp {report.mean_rp:.3f}, {report.wall_s:.0f} s)")
    return 0


def _add_evaluate(sub) -> None:
    p = sub.add_parser("evaluate", help="sit down from a spawn about 2 m from a chair (the paper's Tables 1 and 3)")
    p.add_argument("--setting", choices=("easy", "hard", "zone1", "zone2", "zone3", "far"), default="easy",
                   help="spawn zones: easy = zone 1 (front), hard = zones 2 and 3 (sides and back), about 2 m "
                        "out; far: any side, 2.25-5 m out (beyond the paper)")
    p.add_argument("--controller", default="scripted",
                   help="meta: the learned meta controller; scripted, scripted-nostop, scripted-left, scripted-right: "
                        "rule-timed baselines; scripted-back: scripted-nostop with a step back where the seat is "
                        "too far behind; kinematic, holistic: the paper's non-hierarchical baselines (Easy only)")
    p.add_argument("--meta-policy", default="meta",
                   help="with --controller meta: the shipped meta policy (meta, meta-clone, meta-zone1..3)")
    p.add_argument("--chairs", choices=("train", "heldout"), default="train", help="procedural chair styles")
    p.add_argument("--chair", help="a chair mesh (.obj/.ply/.glb, metres) instead of procedural chairs")
    p.add_argument("--trials", type=int, default=100)
    p.add_argument("--seed", type=int, default=2000)
    p.add_argument("--workers", type=int, default=1, help="processes running trials in parallel")
    p.add_argument("--threads", type=int, default=1, help="stepping threads per process")
    p.add_argument("--plot", help="write the subtask transition matrix (paper Fig. 6) to this PNG")
    p.add_argument("--json", action="store_true", help="print the JSON report")
    p.set_defaults(func=_cmd_evaluate)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    import json

    from scenesit.control.evaluate import evaluate, plot_transitions
    report = evaluate(args.setting, args.controller, trials=args.trials, seed=args.seed, chairs=args.chairs,
                      chair_mesh=args.chair, workers=args.workers, threads=args.threads,
                      progress=sys.stderr.isatty() and not args.json,
                      net=args.meta_policy if args.controller == "meta" else None)
    if args.plot:
        plot_transitions(report, args.plot)
    if args.json:
        print(json.dumps(report.to_json()))
    else:
        print(f"{args.controller}, {args.setting}: seated {100 * report.success_rate:.1f} % of {report.trials} trials "
              f"(within 20 cm {100 * report.success_within_20cm:.1f} %, min dist {report.min_dist_mean:.3f} "
              f"+- {report.min_dist_std:.3f} m, {report.falls} falls, {report.wall_s:.0f} s)")
        if report.bumped is not None:
            print(f"touched the seating object before the sit in {100 * report.bumped:.1f} % of trials")
        print("by chair style: " + ", ".join(f"{name} {100 * s['success_rate']:.0f} % of {s['trials']}"
                                             for name, s in report.styles.items()))
    return 0


def _add_populate_room(sub) -> None:
    p = sub.add_parser("populate-room", help="fill a room with people who walk to its seats and sit down")
    p.add_argument("room", nargs="?", help="scan, mesh or scene folder (default: the bundled default room)")
    p.add_argument("--out", required=True, help="output folder (report.json, report.html, video.mp4, ...)")
    p.add_argument("--humans", type=int, help="number of people (default: one per seat)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the start points")
    p.add_argument("--no-video", action="store_true", help="skip the video and its stills")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--cap-humans", action="store_true", help="more people than seats: cap to the seats")
    p.add_argument("--controller", default=None,
                   help="person controller: the name of a shipped meta policy (default meta, evaluate's full model, "
                        "the one that seats the most people in rooms; meta-planned, ...): the learned meta controller "
                        "with it over the trained subtask policies; scripted (rule-timed walk, turn, sit); hold-pose "
                        "(stands still)")
    p.add_argument("--duration", type=float, default=20.0,
                   help="simulated seconds each person has from setting off (default 20; people bound for "
                        "neighbouring seats take turns)")
    _add_policy_arg(p)
    _add_frame_args(p)
    p.add_argument("--json", action="store_true", help="print report.json")
    p.set_defaults(func=_cmd_populate_room)


def _cmd_populate_room(args: argparse.Namespace) -> int:
    import json

    from scenesit.errors import NoSeatsError
    from scenesit.pipeline import ROOM_CONTROLLER, populate_room

    def note(text: str) -> None:
        print(f"scenesit populate-room: note: {text}", file=sys.stderr)

    report = populate_room(args.room, args.out, humans=args.humans, seed=args.seed, video=not args.no_video,
                           force=args.force, cap_humans=args.cap_humans, controller=args.controller or ROOM_CONTROLLER,
                           duration_s=args.duration, up=args.up, units=args.units,
                           progress=sys.stderr.isatty() and not args.json, note=note,
                           policies=_parse_policies(args.policy))
    if not report.ok:
        raise NoSeatsError(f"no seats found in {args.room or 'the default room'}: nobody to seat "
                           f"(report at {report.out / 'report.json'})")
    if args.json:
        print(json.dumps(report.to_json()))
    else:
        print(f"{report.out}: {report.seated} of {len(report.people)} people seated ({report.seats_found} seats, "
              f"controller {report.controller}, {report.duration_s:.1f} s simulated); "
              f"{report.out / 'report.html'}")
    return 0


def _add_sit(sub) -> None:
    p = sub.add_parser("sit", help="one person walks to a seat of a built scene and sits down")
    p.add_argument("--scene", required=True, help="scene folder (build-scene) or a scan/mesh")
    p.add_argument("--seat", help="seat id, or a kind (chair, stool, sofa, bench): its first seat "
                                  "(default: the first reachable seat)")
    p.add_argument("--start", help="x,y,yaw start (world metres, radians); default: at the seat's front, ready to sit")
    p.add_argument("--out", required=True, help="run folder (scene.xml, trajectory.npz, result.json, report.json)")
    p.add_argument("--video", action="store_true", help="also render video.mp4")
    p.add_argument("--force", action="store_true", help="replace an existing run folder")
    p.add_argument("--controller", default="scripted", help="controller name (default: scripted walk -> turn -> sit)")
    p.add_argument("--duration", type=float, default=20.0, help="simulated seconds at most (default 20)")
    _add_policy_arg(p)
    p.add_argument("--json", action="store_true", help="print report.json")
    p.set_defaults(func=_cmd_sit)


def _cmd_sit(args: argparse.Namespace) -> int:
    import json

    from scenesit.pipeline import sit
    start = tuple(_parse_floats(args.start, 3, "--start")) if args.start else None
    seat = int(args.seat) if args.seat is not None and args.seat.lstrip("-").isdigit() else args.seat
    report = sit(args.scene, args.out, seat=seat, start=start, video=args.video, force=args.force,
                 controller=args.controller, duration_s=args.duration, progress=sys.stderr.isatty() and not args.json,
                 policies=_parse_policies(args.policy))
    if args.json:
        print(json.dumps(report.to_json()))
    else:
        p = report.people[0]
        outcome = f"seated after {p.time_to_sit:.1f} s" if p.success else f"not seated (min distance {p.min_dist:.2f} m)"
        print(f"{report.out}: seat {p.seat}, {outcome}; subtasks {' -> '.join(p.subtasks)}")
    return 0


_VERBS = (_add_make_room, _add_reconstruct, _add_detect_seats, _add_build_scene,
          _add_play_clip, _add_render, _add_train, _add_evaluate_subtask, _add_evaluate, _add_populate_room, _add_sit)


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


def _notes_to_stderr(verb: str) -> None:
    """Library warnings (a dropped outlier, a partial file) as 'scenesit VERB: note: ...' lines."""
    import logging

    log = logging.getLogger("scenesit")
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter(f"scenesit {verb}: note: %(message)s"))
        handler.setLevel(logging.WARNING)
        log.addHandler(handler)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``scenesit`` console script; returns the exit status."""
    import signal
    # Ctrl-C interrupts cleanly (no half-written output) even when started from a shell that
    # ignores SIGINT in background jobs: Python then installs no KeyboardInterrupt handler itself.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    args = build_parser().parse_args(argv)
    _notes_to_stderr(args.verb)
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
