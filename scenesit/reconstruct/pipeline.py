"""The reconstruct stage end to end: ``prepare`` (load, align, clean) and ``reconstruct`` (+ mesh, write)."""
from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Iterator

from scenesit.atomic import atomic_path
from scenesit.errors import InputError
from scenesit.reconstruct.cleanup import CleanParams, clean_scan
from scenesit.reconstruct.gravity import to_world
from scenesit.reconstruct.load import load_scan
from scenesit.reconstruct.mesh import MeshParams, Progress, mesh_scan
from scenesit.reconstruct.rgbd import RGBDInput
from scenesit.reconstruct.types import RoomMesh, WorldScan


def prepare(path: str | os.PathLike, *, up: str | None = None, units: str | None = None,
            params: CleanParams = CleanParams(), allow_partial: bool = False,
            rgbd: RGBDInput | None = None) -> WorldScan:
    """Load a scan, align it to the world frame and clean it: what later stages start from.

    Args:
        path: scan or mesh file (see ``load_scan``).
        up: input up axis: None/'auto', 'z' or 'y'.
        units: input units: None/'auto', 'm', 'cm' or 'mm'.
        params: cleaning settings (metres).
        allow_partial: read what a truncated file holds (with a warning) instead of failing.
        rgbd: ``path`` is the colour image of an RGB-D frame with this depth and camera.

    Returns:
        World-frame points (metres, +Z up, floor z = 0) with oriented normals; a mesh input
        comes back as points sampled on its surface (``faces`` None).

    Raises:
        InputError: a bad file (see ``load_scan``). NoFloorError: no floor in it.
    """
    return clean_scan(to_world(load_scan(path, allow_partial=allow_partial, rgbd=rgbd), up=up, units=units), params)


def reconstruct(path: str | os.PathLike, out: str | os.PathLike, *, method: str = "poisson",
                up: str | None = None, units: str | None = None, params: MeshParams = MeshParams(),
                progress: bool = False, allow_partial: bool = False, rgbd: RGBDInput | None = None) -> RoomMesh:
    """Load, align, clean and mesh a scan; write the mesh as .ply (vertex colours when known).

    A mesh input is aligned and cleaned up, not re-meshed. The file is written whole or not
    at all.

    Args:
        path: scan or mesh file.
        out: output path, ending in .ply.
        method: 'poisson' or 'bpa'.
        up: input up axis: None/'auto', 'z' or 'y'.
        units: input units: None/'auto', 'm', 'cm' or 'mm'.
        params: meshing settings (metres); the points are cleaned at ``params.voxel``.
        progress: show the steps as a rich progress display on stderr.
        allow_partial: read what a truncated file holds (with a warning) instead of failing.
        rgbd: ``path`` is the colour image of an RGB-D frame with this depth and camera.

    Returns:
        The mesh that was written, world frame, metres.

    Raises:
        InputError: bad input or output path. NoFloorError: no floor in the scan.
    """
    out = Path(out)
    if out.suffix.lower() != ".ply":
        raise InputError(f"{out}: the output mesh should be a .ply file")
    with _steps(progress) as step:
        step("loading")
        scan = load_scan(path, allow_partial=allow_partial, rgbd=rgbd)
        step("aligning to gravity")
        world = to_world(scan, up=up, units=units)
        if world.faces is None:
            step("cleaning the points")
            world = clean_scan(world, CleanParams(voxel=params.voxel))
        mesh = mesh_scan(world, method=method, params=params, progress=step)
        step("writing")
        write_mesh(mesh, out)
    return mesh


def write_mesh(mesh: RoomMesh, out: str | os.PathLike) -> None:
    """Write a mesh as binary .ply (vertex colours when known), whole or not at all.

    Raises:
        InputError: the file could not be written.
    """
    import open3d as o3d

    o3d_mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(mesh.vertices),
                                         o3d.utility.Vector3iVector(mesh.faces))
    if mesh.vertex_colors is not None:
        o3d_mesh.vertex_colors = o3d.utility.Vector3dVector(mesh.vertex_colors)
    with atomic_path(out) as tmp:
        if not o3d.io.write_triangle_mesh(str(tmp), o3d_mesh, write_ascii=False):
            raise InputError(f"{out}: could not write the mesh")


@contextlib.contextmanager
def _steps(show: bool) -> Iterator[Progress]:
    """A step callback: a rich spinner with the current step and elapsed time, or a no-op.

    Only on a terminal: redirected stderr stays clean (errors there are exactly one line).
    """
    from rich.console import Console

    console = Console(stderr=True)
    if not (show and console.is_terminal):
        yield lambda name: None
        return
    from rich.progress import Progress as RichProgress, SpinnerColumn, TextColumn, TimeElapsedColumn

    start = time.perf_counter()
    with RichProgress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                      console=console, transient=True) as bar:
        task = bar.add_task("reconstruct", total=None)
        yield lambda name: bar.update(task, description=f"reconstruct: {name} [{time.perf_counter() - start:.1f} s]")
