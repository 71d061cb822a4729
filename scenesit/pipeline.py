"""Multi-stage jobs, chained from the stages' public functions (the CLI's verbs call these).

``build_scene``: scan or mesh -> ``DIR/scene.xml`` (+ ``meshes/``, ``seats.json``,
``manifest.json``): prepare -> detect seats and objects -> a watertight solid per object
from its points -> convex hulls (cached, two processes) -> walls -> visual room mesh
(Poisson) -> MjSpec -> written atomically.
"""
from __future__ import annotations

import contextlib
import os
import platform
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from scenesit.errors import InputError

_Stage = Callable[[str, int | None], Callable[[], None]]


def build_scene(input_path: str | os.PathLike, out_dir: str | os.PathLike, *, dynamic_furniture: bool = False,
                up: str | None = None, units: str | None = None, voxel: float = 0.02,
                progress: bool = False, cache_dir: str | os.PathLike | None = None,
                note: Callable[[str], None] | None = None) -> Path:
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

    Returns:
        The scene folder.

    Raises:
        InputError: unreadable input or bad output path. NoFloorError: no floor in the scan.
    """
    from scenesit.affordance.decompose import COARSE_PARAMS, DecomposeParams, decompose_many
    from scenesit.affordance.repair import mesh_from_points, repair_mesh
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
        world = prepare(input_path, up=up, units=units)
        done()
        done = stage("detect", None)
        detection = detect(world)
        done()
        points = np.asarray(detection.world.points, dtype=np.float64)
        done = stage("solids", len(detection.segments))
        segments, solids = [], []
        for seg in detection.segments:
            try:
                solids.append(repair_mesh(mesh_from_points(points[seg.point_indices], voxel=voxel)))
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
def _stages(show: bool, timings: dict[str, float]) -> Iterator[_Stage]:
    """``stage(name, total)`` starts a stage and returns ``done``: ``done(advance=True)`` counts
    one item, ``done()`` ends the stage and records its wall time (seconds) in ``timings``."""
    bar = task = None
    if show:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        bar = Progress(SpinnerColumn(), TextColumn("build-scene: {task.description}"), BarColumn(),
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
