"""Multi-stage jobs, chained from the stages' public functions (the CLI's verbs call these).

``build_scene``: scan or mesh -> ``DIR/scene.xml`` (+ ``meshes/``, ``seats.json``,
``manifest.json``): prepare -> detect seats and objects -> a watertight solid per object
from its points -> convex hulls (cached, two processes) -> walls -> visual room mesh
(Poisson) -> MjSpec -> written atomically.

``populate_room``: a room (scan, mesh or scene folder) -> ``DIR/`` with people who walk to
the seats and sit: build-scene -> plan (free-space grid, start points, seat assignment, paths)
-> simulate (one controller per person, all in one MuJoCo scene) -> run files and BVH ->
video -> plot, report.html, report.json; the folder appears whole or not at all.
"""
from __future__ import annotations

import contextlib
import os
import platform
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterator, Mapping

import numpy as np

from scenesit.errors import InputError

if TYPE_CHECKING:
    from scenesit.populate.report import PopulateReport
    from scenesit.reconstruct import RGBDInput

_Stage = Callable[[str, int | None], Callable[[], None]]


def build_scene(input_path: str | os.PathLike, out_dir: str | os.PathLike, *, dynamic_furniture: bool = False,
                up: str | None = None, units: str | None = None, voxel: float = 0.02,
                progress: bool = False, cache_dir: str | os.PathLike | None = None,
                note: Callable[[str], None] | None = None, allow_partial: bool = False,
                rgbd: RGBDInput | None = None) -> Path:
    """Build a MuJoCo scene folder from a room scan or mesh.

    Args:
        input_path: scan or mesh file (any format ``reconstruct.prepare`` reads).
        out_dir: scene folder to write (replaced whole if it exists).
        dynamic_furniture: seating objects become free bodies (mass from volume).
        up: input up axis (None: detect).
        units: input length unit (None: detect).
        voxel: smallest cell edge of the objects' solids, metres.
        progress: show a rich progress display on stderr.
        cache_dir: convex decomposition cache (None: ``decompose.default_cache_dir()``).
        note: called with remarks for the user (no seats found, an object left out).
        allow_partial: read what a truncated file holds (with a warning) instead of failing.
        rgbd: ``reconstruct.RGBDInput``: ``input_path`` is the colour image of an RGB-D frame.

    Returns:
        The scene folder.

    Raises:
        InputError: unreadable input or bad output path. NoFloorError: no floor in the scan.
    """
    from scenesit.affordance.decompose import COARSE_PARAMS, DecomposeParams, decompose_many
    from scenesit.affordance.repair import mesh_from_points, repair_mesh, with_seat_blocks
    from scenesit.affordance.seats import detect, seats_document
    from scenesit.reconstruct import MeshParams, mesh_scan, prepare
    from scenesit.sim.scene import SceneBody, build_scene_spec, furniture_mass
    from scenesit.sim.scene_io import write_scene
    from scenesit.sim.walls import fit_boundary, walls_from_boundary

    input_path, out_dir = Path(input_path), Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir} is an existing file, not a folder")
    say = note or (lambda text: None)
    timings: dict[str, float] = {}
    with _stages(progress, timings) as stage:
        done = stage("prepare", None)
        world = prepare(input_path, up=up, units=units, allow_partial=allow_partial, rgbd=rgbd)
        done()
        done = stage("detect", None)
        detection = detect(world)
        done()
        points = np.asarray(detection.world.points, dtype=np.float64)
        done = stage("solids", len(detection.segments))
        segments, solids = [], []
        for seg in detection.segments:
            try:
                solid = repair_mesh(mesh_from_points(points[seg.point_indices], voxel=voxel))
                # a seat guessed behind a table top has no scanned solid under its hidden front
                solids.append(with_seat_blocks(solid, [s for s in detection.seats if s.object_id == seg.id]))
                segments.append(seg)
            except InputError as exc:  # one odd cluster must not stop the scene
                say(f"object {seg.id} ({seg.kind}) left out of the scene: {exc}")
            done(advance=True)
        done()
        done = stage("decompose", len(solids))
        seating = {seat.object_id for seat in detection.seats}
        params = [DecomposeParams() if seg.id in seating else COARSE_PARAMS for seg in segments]
        hulls = decompose_many(solids, params, cache_dir=cache_dir, on_done=lambda i: done(advance=True))
        done()
        done = stage("walls", None)
        boundary = fit_boundary(points[detection.floor_idx], points[detection.wall_idx])
        walls = walls_from_boundary(boundary) if boundary is not None else []
        done()
        done = stage("visual mesh", None)
        # The room mesh is only drawn: coarser than reconstruct's defaults, and much faster.
        room = mesh_scan(world, method="poisson", params=MeshParams(voxel=0.04, max_depth=8, target_faces=30_000))
        done()
        done = stage("assemble", None)
        bodies = [SceneBody(name=f"object_{seg.id}", kind=seg.kind, hulls=h, mass=furniture_mass(seg.kind, s.volume),
                            seating=seg.id in seating) for seg, s, h in zip(segments, solids, hulls)]
        with tempfile.TemporaryDirectory() as tmp:
            room_ply = Path(tmp) / "room_visual.ply"
            room.to_trimesh().export(room_ply)
            spec = build_scene_spec(bodies, room_visual=room_ply, walls=walls, dynamic_furniture=dynamic_furniture,
                                    floor_rgb=_floor_colour(world, detection.floor_idx))
        done()
        manifest = _manifest(input_path, world, detection, segments, solids, bodies, len(walls), room, timings,
                             dynamic_furniture)
        write_scene(spec, out_dir, seats_document(detection, input_path.name), manifest)
    if not detection.seats:
        say("no seats found: the scene was built without any (seats.json lists none)")
    return out_dir


def _manifest(input_path: Path, world, detection, segments, solids, bodies, n_walls: int, room, timings: dict,
              dynamic_furniture: bool) -> dict:
    """``manifest.json``: input, frame, objects with their hulls and files, timings, versions."""
    import mujoco
    import trimesh

    from scenesit import __version__
    from scenesit.affordance.decompose import COARSE_PARAMS, DecomposeParams

    objects = []
    for seg, solid, body in zip(segments, solids, bodies):
        n = len(body.hulls)
        objects.append({"id": int(seg.id), "kind": seg.kind, "body": body.name, "points": int(len(seg.point_indices)),
                        "seating": body.seating, "static": not (dynamic_furniture and body.seating),
                        "volume_m3": round(float(solid.volume), 6), "mass_kg": round(float(body.mass), 3),
                        "solid_faces": int(len(solid.faces)), "hulls": n,
                        "hull_files": [f"meshes/{body.name}_hull_{k}.stl" for k in range(n)]})
    return {
        "input": str(input_path),
        "input_to_world": np.asarray(world.input_to_world).round(8).tolist(),
        "dynamic_furniture": bool(dynamic_furniture),
        "objects": objects,
        "seats": len(detection.seats),
        "walls": n_walls,
        "room_visual": {"faces": int(len(room.faces)), "files": ["meshes/room_visual.obj", "meshes/room_visual.ply"]},
        "decompose_params": {"seating": asdict(DecomposeParams()), "other": asdict(COARSE_PARAMS)},
        "timings_s": dict(timings),
        "versions": _versions(__version__, mujoco.__version__, trimesh.__version__),
    }


@contextlib.contextmanager
def _stages(show: bool, timings: dict[str, float], verb: str = "build-scene") -> Iterator[_Stage]:
    """``stage(name, total)`` starts a stage and returns ``done``: ``done(advance=True)`` counts
    one item, ``done()`` ends the stage and records its wall time (seconds) in ``timings``.
    ``verb`` labels the progress bar."""
    bar = task = None
    if show:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        bar = Progress(SpinnerColumn(), TextColumn(f"{verb}: {{task.description}}"), BarColumn(),
                       MofNCompleteColumn(), TimeElapsedColumn(), console=Console(stderr=True), transient=True)
        bar.start()

    def stage(name: str, total: int | None):
        nonlocal task
        start = time.perf_counter()
        if bar is not None:
            if task is not None:
                bar.remove_task(task)
            task = bar.add_task(name, total=total)

        def done(advance: bool = False) -> None:
            if advance:
                if bar is not None:
                    bar.advance(task)
                return
            timings[name] = round(time.perf_counter() - start, 3)

        return done

    try:
        yield stage
    finally:
        if bar is not None:
            bar.stop()


def _versions(scenesit_version: str, mujoco_version: str, trimesh_version: str) -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"scenesit": scenesit_version, "mujoco": mujoco_version, "trimesh": trimesh_version,
           "python": platform.python_version()}
    for name in ("coacd", "manifold3d", "open3d-cpu", "numpy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "missing"
    return out


def _floor_colour(world, floor_idx: np.ndarray) -> np.ndarray | None:
    """(3,) median colour in [0, 1] of the scan's floor points (None without colours): the
    floor plane shows it wherever the room mesh has a hole."""
    if world.colors is None or len(floor_idx) == 0:
        return None
    return np.median(world.colors[floor_idx], axis=0)


DEFAULT_ROOM = Path(__file__).resolve().parents[1] / "scenes" / "default" / "scan.ply"
"""The bundled default room (``populate-room`` without ROOM)."""
ROOM_CONTROLLER = "meta"
"""``populate-room``'s default controller: the learned hierarchy with the full model of ``evaluate`` (the ``meta``
meta policy over its stand-in turns and sit). Over the 20 easy and 20 hard rooms with 3-6 seats of
``benchmarks.bench_populate`` it seated 42 of 93 and 29 of 76 people against ``meta-planned``'s 36 and 20 (71 of
169 against 56, the same code); before seats got blocks under their hidden parts (``with_seat_blocks``) and
backrests snapped to their furniture's frame, the two stood even (63 against 64 of 169) and ``meta-planned`` was
the default. Since ``meta`` became ``meta-clear`` (a penalty for touching the seating object outside the sit) it
seated 42 of 93 and 21 of 76 there (``meta-goal``, the full model before, 16 of 76 hard with the same code); as
``meta-clear2`` (four times the penalty) 40 of 93 and 25 of 76, and 47 of 93 and 28 of 76 once the hierarchy let
the step backs and turns it starts play out (``HierarchicalController(finish_clips=True)``)."""
SEATING_NOTE = ("controller 'hold-pose' is the scripted baseline: it holds the standing pose, so people stay "
                "where they spawn and nobody sits; seating comes with the learned controller (scenesit.control)")


def populate_room(room: str | os.PathLike | None = None, out: str | os.PathLike = "runs/populate", *,
                  humans: int | None = None, seed: int = 0, video: bool = True, force: bool = False,
                  cap_humans: bool = False, controller: str = ROOM_CONTROLLER, duration_s: float = 20.0,
                  size: tuple[int, int] = (640, 480), fps: float = 30.0, up: str | None = None,
                  units: str | None = None, progress: bool = False, cache_dir: str | os.PathLike | None = None,
                  note: Callable[[str], None] | None = None,
                  policies: Mapping[str, str | os.PathLike] | None = None) -> PopulateReport:
    """Fill a room with people who walk to its seats and sit down; write ``out/``.

    Args:
        room: a scan or mesh (anything ``build_scene`` reads) or a scene folder from
            ``build-scene``; None: the bundled default room (``DEFAULT_ROOM``).
        out: the output folder (DESIGN.md "Output folders"); written whole or not at all.
        humans: number of people (None: one per seat).
        seed: random seed of the start points.
        video: render ``video.mp4`` and its stills.
        force: replace an existing ``out``.
        cap_humans: more people than seats are capped to the seats instead of refused.
        controller: controller name (``populate.controller.controller_names()``; default ``ROOM_CONTROLLER``,
            the learned hierarchy with the full model ``meta`` over its subtask policies,
            ``control.hierarchy.LearnedHierarchy``; its figures: ``ROOM_CONTROLLER``).
        duration_s: simulated seconds each person has from setting off (people bound for neighbouring seats
            take turns: ``populate.turns``); the run ends once everybody is seated,
            fallen or out of time.
        size: video (width, height), pixels. fps: video frames per second.
        up, units: the input's frame (None: detect).
        progress: rich progress bars on stderr, one per stage.
        cache_dir: convex decomposition cache.
        note: called with remarks for the user.
        policies: subtask name -> weights file run instead of the shipped policy (a training run's
            ``best.pt``; ``control.policy.load_policy_file``), for the hierarchies' controllers.

    Returns:
        ``populate.PopulateReport``; ``status`` says "no seats" when the room has none (then
        ``out`` holds only ``scene/`` and ``report.json``).

    Raises:
        InputError: bad room, existing ``out`` without ``force``, bad numbers, a policy file that does not
            load or is not its subtask's.
        ScenesitError: more people than seats without ``cap_humans``; no room to stand.
    """
    from scenesit.atomic import atomic_dir
    from scenesit.populate.controller import make_controller

    room = Path(room) if room is not None else DEFAULT_ROOM
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is an existing file, not a folder")
    if out.exists() and not force:
        raise InputError(f"{out} exists: pass --force to replace it")
    if humans is not None and humans < 1:
        raise InputError(f"--humans should be at least 1: got {humans}")
    if not duration_s > 0:
        raise InputError(f"duration should be positive seconds: got {duration_s}")
    given = _load_policies(policies)
    make_controller(controller, given)  # an unknown name fails before any work
    say = note or (lambda text: None)
    timings: dict[str, float] = {}
    with atomic_dir(out) as tmp:
        start = time.perf_counter()
        _room_scene(room, tmp / "scene", up=up, units=units, progress=progress, cache_dir=cache_dir, note=say)
        timings["build-scene"] = round(time.perf_counter() - start, 3)
        report = _populate(room, tmp, out, humans=humans, seed=seed, video=video, cap_humans=cap_humans,
                           controller=controller, duration_s=duration_s, size=size, fps=fps,
                           progress=progress, timings=timings, say=say, policies=given)
    return report


def sit(scene: str | os.PathLike, out: str | os.PathLike, *, seat: int | str | None = None,
        start: tuple[float, float, float] | None = None, video: bool = False, force: bool = False,
        controller: str = "scripted", duration_s: float = 20.0, size: tuple[int, int] = (640, 480),
        fps: float = 30.0, progress: bool = False,
        policies: Mapping[str, str | os.PathLike] | None = None) -> PopulateReport:
    """One person sits on one seat of a built scene (``scenesit sit``); the run folder as ``populate_room``'s.

    Args:
        scene: a scene folder (``build-scene``) or anything ``build_scene`` reads.
        out: the run folder (written whole or not at all; ``scenesit render`` replays it).
        seat: the seat's id, or a kind ("chair": its first chair); None: the first reachable seat.
        start: (x, y, yaw) world metres and radians; None: standing at the seat's front, facing its forward.
        video: render ``video.mp4`` and its stills.
        force: replace an existing ``out``.
        controller: controller name (default the rule-timed hierarchy over the shipped subtask policies).
        duration_s: simulated seconds at most (20 s, the DESIGN.md trial limit).
        size, fps: video settings. progress: progress bars on stderr.
        policies: subtask name -> weights file run instead of the shipped policy (as ``populate_room``).

    Raises:
        InputError: bad scene, existing ``out`` without ``force``. ScenesitError: unknown seat, a start
            inside furniture or cut off from the seat, no trained policy shipped.
    """
    from scenesit.atomic import atomic_dir
    from scenesit.populate.controller import make_controller

    scene, out = Path(scene), Path(out)
    if out.exists() and not force:
        raise InputError(f"{out} exists: pass --force to replace it")
    if not duration_s > 0:
        raise InputError(f"duration should be positive seconds: got {duration_s}")
    given = _load_policies(policies)
    make_controller(controller, given)  # an unknown name (or no shipped policy) fails before any work
    timings: dict[str, float] = {}
    with atomic_dir(out) as tmp:
        t0 = time.perf_counter()
        _room_scene(scene, tmp / "scene", progress=progress)
        timings["build-scene"] = round(time.perf_counter() - t0, 3)
        return _populate(scene, tmp, out, humans=1, seed=0, video=video, cap_humans=False, controller=controller,
                         duration_s=duration_s, size=size, fps=fps, progress=progress, timings=timings,
                         say=lambda text: None, one=(seat, start), policies=given)


def _load_policies(files: Mapping[str, str | os.PathLike] | None) -> dict:
    """Subtask name -> ``Policy`` loaded from each weights file (``control.policy.load_policy_file``)."""
    from scenesit.control.policy import load_policy_file

    return {subtask: load_policy_file(subtask, path) for subtask, path in (files or {}).items()}


def _room_scene(room: Path, scene_dir: Path, **build) -> None:
    """The room's scene folder at ``scene_dir``: copied when ``room`` is one, else built."""
    import shutil

    if room.is_dir():
        if not (room / "scene.xml").is_file() or not (room / "seats.json").is_file():
            raise InputError(f"{room} is a folder but not a scene folder (scene.xml, seats.json): "
                             f"build one with `scenesit build-scene SCAN --out {room}`, or give a scan")
        shutil.copytree(room, scene_dir)
        return
    if not room.exists():
        raise InputError(f"room not found: {room}")
    build_scene(room, scene_dir, **build)


def _populate(room: Path, tmp: Path, out: Path, *, humans, seed, video, cap_humans, controller, duration_s,
              size, fps, progress, timings, say, one=None, policies=None) -> PopulateReport:
    """Everything after the scene is built, into ``tmp``; returns the report (``out`` as its folder)."""
    from scenesit.errors import ScenesitError
    from scenesit.populate.report import STATUS_NO_SEATS, PopulateReport
    from scenesit.sim.scene_io import load_scene

    spec, seats = load_scene(tmp / "scene")
    base = dict(out=out, input=str(room), seed=int(seed), controller=controller, seats_found=len(seats.seats))
    if not seats.seats:
        report = PopulateReport(status=STATUS_NO_SEATS, timings_s=timings, files={"scene_folder": "scene/"},
                                notes=[f"no seats found in {room.name}: nobody to seat"], **base)
        report.save(tmp / "report.json")
        return report
    n = None if humans is None else int(humans)  # None: one per reachable seat
    notes = [SEATING_NOTE] if controller == "hold-pose" else []
    if n is not None and n > len(seats.seats):
        if not cap_humans:
            raise ScenesitError(f"--humans {n} but the room has {len(seats.seats)} seats: ask for at most "
                                f"{len(seats.seats)}, or pass --cap-humans")
        notes.append(f"--humans {n} capped to the {len(seats.seats)} seats")
        say(notes[-1])
        n = len(seats.seats)
    with _stages(progress, timings, "populate-room") as stage:
        plan, model, data, people = _plan_stage(stage, spec, seats.seats, n, seed, controller, cap_humans, one,
                                                policies)
        if plan.unreachable:
            notes.append(f"seats {', '.join(map(str, plan.unreachable))} left out: no free floor leads to them")
            say(notes[-1])
        reachable = len(seats.seats) - len(plan.unreachable)
        wanted = reachable if n is None else min(n, reachable)
        if one is None and len(plan.starts) < wanted:
            notes.append(f"room for {len(plan.starts)} people to stand apart on the free floor: "
                         f"{len(plan.starts)} people, not {wanted}")
            say(notes[-1])
        result = _simulate_stage(stage, model, data, people, plan, duration_s)
        files, reports = _write_stage(stage, tmp, spec, seats, plan, people, result, controller)
        if video:
            files.update(_render_stage(stage, tmp, plan, result, size, fps, whole_room=one is None))
        done = stage("report", None)
        report = _finish(tmp, base, plan, reports, result, timings, files, notes, done)
    return report


def _plan_stage(stage, spec, seats, n, seed, controller, cap, one=None, policies=None):
    """Plan (``plan_room``, or ``plan_person`` when ``one`` = (seat id, start) is given) and pose the people."""
    from scenesit.conventions import SIM_DT
    from scenesit.populate.controller import make_controller
    from scenesit.populate.room import plan_person, plan_room, populate_model

    done = stage("plan", None)
    spec.option.timestep = SIM_DT  # exact 240 Hz (scene.xml stores it rounded)
    if one is not None:
        plan = plan_person(spec.compile(), seats, *one)
    else:
        plan = plan_room(spec.compile(), seats, n, np.random.default_rng(seed), cap=cap)
    model, data, people = populate_model(spec, plan, lambda k: make_controller(controller, policies))
    done()
    return plan, model, data, people


def _simulate_stage(stage, model, data, people, plan, duration_s):
    from scenesit.populate.simulate import SimParams, max_steps, simulate

    params = SimParams(duration_s=duration_s)
    done = stage("simulate", max_steps(people, params))
    result = simulate(model, data, people, params, space=plan.space,
                      on_progress=lambda t: done(advance=True))
    done()
    return result


def _write_stage(stage, tmp, spec, seats, plan, people, result, controller):
    from scenesit.motion.export import export_run_bvh
    from scenesit.populate.outputs import person_reports, write_run

    done = stage("write", None)
    reports = person_reports(plan, people, result)
    files = write_run(tmp, spec, seats, people, result, reports, controller)
    done()
    done = stage("bvh", None)
    for path in export_run_bvh(tmp, tmp / "bvh"):
        files[f"bvh_{path.stem}"] = f"bvh/{path.name}"
    done()
    return files, reports


def _render_stage(stage, tmp, plan, result, size, fps, *, whole_room: bool = True) -> dict[str, str]:
    """The video and its stills: a fixed camera on the whole room, or (one person) the renderer's
    ``auto`` camera on that person's path and seat."""
    from scenesit.render import render_run

    done = stage("render", None)
    view = dict(camera="fixed", eye=None, target=None)
    if whole_room:
        view["eye"], view["target"] = _room_camera(tmp, plan, result, size)
    else:
        view["camera"] = "auto"
    render_run(tmp, tmp / "video.mp4", size=size, fps=fps, thumbnail=tmp / "thumbnail.png",
               sheet=tmp / "contact_sheet.png", progress=False, **view)
    done()
    return {"video": "video.mp4", "thumbnail": "thumbnail.png", "contact_sheet": "contact_sheet.png"}


def _room_camera(run: Path, plan, result, size) -> tuple[tuple, tuple]:
    """(eye, target), world metres: a fixed view that frames the whole room (its free-space
    grid's corners up to head height), the seats and every pelvis track, from the side where
    furniture hides the fewest of them."""
    import mujoco

    from scenesit.render.camera import ActionExtent, frame_action
    from scenesit.render.occlusion import furniture_occlusion

    model = mujoco.MjModel.from_xml_path(str(run / "scene.xml"))
    lo, hi = plan.space.extent()
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0.0, 1.8)])
    seats = np.array([s.center for s in plan.seats])
    tracks = result.pelvis[:: max(1, len(result.pelvis) // 20)].reshape(-1, 3)
    forward = np.mean([s.forward for s in plan.seats], axis=0)
    extent = ActionExtent(pelvis=np.zeros((0, 3)), points=np.vstack([corners, seats, tracks]), seat_forward=forward)
    cam = frame_action(extent, size[0] / size[1], occlusion=furniture_occlusion(model))
    return cam.eye, cam.target


def _finish(tmp, base, plan, reports, result, timings, files, notes, done):
    """Plot, report.html and, last, report.json (whose presence marks a finished run)."""
    from scenesit.populate.html import write_html
    from scenesit.populate.plot import PlotPerson, plot_room
    from scenesit.populate.report import STATUS_OK, PopulateReport

    people = [PlotPerson(label=r.label, start=np.array(r.start), waypoints=np.array(plan.routes[r.id].waypoints),
                         track=result.pelvis[:, r.id, :2], seat=int(plan.assignment.seat_of[r.id]), success=r.success)
              for r in reports]
    plot_room(plan.space, plan.approached, people, tmp / "plot.png")
    files["plot"] = "plot.png"
    sim = {"physics_steps": int(result.physics_steps), "steps_per_s": round(result.physics_steps / max(result.wall_s, 1e-9), 1),
           "max_penetration_people_m": round(result.max_penetration_people, 4),
           "max_penetration_furniture_m": round(result.max_penetration_furniture, 4),
           "final_penetration_people_m": round(result.final_penetration_people, 4),
           "final_penetration_furniture_m": round(result.final_penetration_furniture, 4)}
    files["html"] = "report.html"
    files["report"] = "report.json"
    report = PopulateReport(status=STATUS_OK, people=reports, duration_s=float(result.time[-1]), timings_s=timings,
                            sim=sim, files=files, notes=notes, **base)
    stills = [files[k] for k in ("thumbnail", "contact_sheet") if k in files]
    write_html(report, tmp, video=files.get("video"), plot="plot.png", thumbnails=stills)
    done()
    report.save(tmp / "report.json")
    return report
