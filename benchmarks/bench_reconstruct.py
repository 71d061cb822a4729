"""Reconstruct speed and accuracy: a 1M-point room scan meshed end to end; prepare() on 200k.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python -m benchmarks.bench_reconstruct`` (writes
benchmarks/results/reconstruct.md; ``python -m benchmarks.run`` rebuilds RESULTS.md).
"""
from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

_COMMAND = "OMP_NUM_THREADS=1 .venv/bin/python -m benchmarks.bench_reconstruct"
_SEED = 3


def _scan_file(folder: Path, n_points: int, rng: np.random.Generator):
    """A synthetic room scanned, in a Y-up millimetre tilted sensor frame, as a binary PLY."""
    from scenesit.synth import generate_room, perturb_frame, scan_room, write_scan_ply

    room = generate_room(_SEED)
    scan = scan_room(room, rng, n_points=n_points)
    points_input, truth = perturb_frame(scan.points, rng, up="y", units="mm", tilt_deg=8.0, yaw_deg=None)
    path = folder / f"scan_{n_points}.ply"
    write_scan_ply(path, points_input, scan.colors)
    return path, room, truth, scan.viewpoints


def _truth_distance(room, vertices_world: np.ndarray, input_to_world: np.ndarray,
                    truth_input_to_world: np.ndarray) -> tuple[float, float]:
    """(mean, 95th percentile) distance of mesh vertices to the room's true surface, metres.

    The recovered world frame equals the truth's up to a turn about Z; both transforms from
    the input frame are known, so vertices map exactly into the truth's frame.
    """
    import open3d as o3d
    import trimesh

    from scenesit.conventions import apply_transform

    truth = trimesh.util.concatenate([room.structure] + [p.mesh for p in room.pieces])
    in_truth = apply_transform(vertices_world, truth_input_to_world @ np.linalg.inv(input_to_world))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(truth.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(truth.faces, np.uint32)))
    d = scene.compute_distance(o3d.core.Tensor(in_truth.astype(np.float32))).numpy()
    return float(d.mean()), float(np.percentile(d, 95))


def _facing_scanner(world, truth_input_to_world: np.ndarray, views_truth: np.ndarray) -> float:
    """Fraction of a prepared scan's normals that point toward the nearest scanner position."""
    from scipy.spatial import cKDTree

    from scenesit.conventions import apply_transform

    views = apply_transform(views_truth, world.input_to_world @ np.linalg.inv(truth_input_to_world))
    nearest = views[cKDTree(views).query(world.points)[1]]
    return float(np.mean(np.einsum("ij,ij->i", world.normals, nearest - world.points) > 0))


def _time_pipeline(path: Path):
    """Run the stage step by step on a file: ([(step, seconds)], scan, world, mesh)."""
    from scenesit.reconstruct import CleanParams, MeshParams, clean_scan, load_scan, mesh_scan, to_world, write_mesh

    params = MeshParams()

    def now() -> tuple[float, float]:
        return time.perf_counter(), time.process_time()

    marks: list[tuple[str, tuple[float, float]]] = [("load", now())]
    scan = load_scan(path)
    marks.append(("align (floor, up, units)", now()))
    world = to_world(scan)
    marks.append(("clean (voxel, outliers, normals)", now()))
    world = clean_scan(world, CleanParams(voxel=params.voxel))
    marks.append(("poisson + trim", now()))
    mesh = mesh_scan(world, params=params,
                     progress=lambda s: marks.append(("pymeshlab cleanup + decimate", now()))
                     if s.startswith("cleaning") else None)
    marks.append(("write .ply", now()))
    write_mesh(mesh, path.with_name("mesh.ply"))
    marks.append(("end", now()))
    # (step, wall seconds, CPU seconds of this process): on a shared machine they differ
    steps = [(name, marks[i + 1][1][0] - t[0], marks[i + 1][1][1] - t[1]) for i, (name, t) in enumerate(marks[:-1])]
    return steps, scan, world, mesh


def main() -> str:
    """Measure; return the markdown section."""
    from scenesit.reconstruct import prepare

    rng = np.random.default_rng(_SEED)
    with tempfile.TemporaryDirectory() as tmp:
        big, room, truth, _ = _scan_file(Path(tmp), 1_000_000, rng)
        small, _, small_truth, views = _scan_file(Path(tmp), 200_000, rng)
        steps, scan, world, mesh = _time_pipeline(big)
        prepare(small)  # warm the imports
        t, c = time.perf_counter(), time.process_time()
        prepared = prepare(small)
        prepare_s, prepare_cpu = time.perf_counter() - t, time.process_time() - c
        load = os.getloadavg()[0]
    facing = _facing_scanner(prepared, small_truth, views)
    total, total_cpu = sum(s[1] for s in steps), sum(s[2] for s in steps)
    mean_d, p95_d = _truth_distance(room, mesh.vertices, world.input_to_world, truth)
    rows = "\n".join(f"| {name} | {sec:.2f} | {cpu:.2f} |" for name, sec, cpu in steps)
    return f"""## Reconstruct

`{_COMMAND}` (synthetic room seed {_SEED}, scanned by `scenesit.synth.scan_room`, delivered Y-up,
in millimetres, tilted 8 degrees; {os.cpu_count()} cores, OMP_NUM_THREADS=1)

1M-point scan, end to end (load, align, clean, screened Poisson, pymeshlab cleanup, write):
**{total:.1f} s** wall, {total_cpu:.1f} s CPU (target < 60 s; load average {load:.1f} on the
shared machine while it ran). {len(scan.points):,} input points -> {len(world.points):,} after
cleaning -> {len(mesh.faces):,} faces. Recovered scale {world.scale} m/unit, floor
{100 * world.floor_inlier_fraction:.0f} % of sampled points. Mesh vertices to the true surface:
mean {100 * mean_d:.2f} cm, 95th percentile {100 * p95_d:.2f} cm.

| step | wall s | CPU s |
|---|---|---|
{rows}

`prepare()` on a 200k-point scan of the same room (load + align + clean, what seat detection
calls): **{prepare_s:.2f} s** wall, {prepare_cpu:.2f} s CPU, {len(prepared.points):,} points out;
{100 * facing:.1f} % of their normals face the nearest scanner position (the side that was seen).
"""


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("reconstruct", main())
