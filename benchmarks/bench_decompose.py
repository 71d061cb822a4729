"""Convex decomposition speed and fidelity (tuned params vs CoACD's defaults), and build-scene
per-stage timings on the bundled default room.

Run: ``.venv/bin/python -m benchmarks.bench_decompose`` (writes benchmarks/results/decompose.md;
``python -m benchmarks.run decompose`` also rebuilds RESULTS.md).

Chairs: the armchair of the default room as the scanner sees it (its points from
scenes/default/scan.ply through ``detect`` and ``mesh_from_points``, at the default 2 cm
cells and at 1.25 cm cells: about 1.7k and 4k faces), and a procedural armchair mesh
(``make_chair``, repaired). Each is decomposed in this process
with a fresh cache, once with ``DecomposeParams()`` and once with ``COACD_DEFAULTS``; wall
and CPU seconds, hull count and volume IoU of the hulls against the repaired mesh.
"""
from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]
_SCAN = _ROOT / "scenes" / "default" / "scan.ply"
_COMMAND = ".venv/bin/python -m benchmarks.bench_decompose"


def _chairs() -> list[tuple[str, object]]:
    from scenesit.affordance.repair import mesh_from_points, repair_mesh
    from scenesit.affordance.seats import detect
    from scenesit.reconstruct import prepare
    from scenesit.synth import make_chair

    world = prepare(_SCAN)
    detection = detect(world)
    points = np.asarray(detection.world.points)
    chair = next(s for s in detection.segments if s.kind == "chair")
    scanned = repair_mesh(mesh_from_points(points[chair.point_indices]))
    fine = repair_mesh(mesh_from_points(points[chair.point_indices], voxel=0.0125, max_cells=96))
    procedural = repair_mesh(make_chair("armchair", np.random.default_rng(0)).mesh)
    name = f"default room's {chair.kind}, scanned ({len(chair.point_indices)} points)"
    return [(f"{name}, 2 cm cells (default)", scanned), (f"{name}, 1.25 cm cells", fine),
            ("procedural armchair (make_chair)", procedural)]


def _decompose_row(mesh, params) -> dict:
    from scenesit.affordance.decompose import decompose, volume_iou

    with tempfile.TemporaryDirectory() as cache:
        wall, cpu = time.perf_counter(), time.process_time()
        hulls = decompose(mesh, params, cache_dir=cache)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        start = time.perf_counter()
        decompose(mesh, params, cache_dir=cache)
        hit = time.perf_counter() - start
    return {"wall": wall, "cpu": cpu, "hulls": len(hulls), "iou": volume_iou(hulls, mesh), "hit": hit}


def _build_scene_timings() -> dict:
    from scenesit.pipeline import build_scene

    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "cache"
        start = time.perf_counter()
        out = build_scene(_SCAN, Path(tmp) / "scene", cache_dir=cache)
        total = time.perf_counter() - start
        manifest = json.loads((out / "manifest.json").read_text())
    manifest["total_s"] = total
    return manifest


def main() -> str:
    """Measure, and return the markdown section."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from scenesit.affordance.decompose import COACD_DEFAULTS, DecomposeParams

    lines = ["## Convex decomposition (CoACD) and build-scene", "",
             f"Command: `{_COMMAND}` ({os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
             "other jobs may share the machine: CPU seconds are the steadier figure).", "",
             "| chair | faces | params | wall s | CPU s | hulls | volume IoU | cache hit s |",
             "|---|---|---|---|---|---|---|---|"]
    for name, mesh in _chairs():
        rows = {}
        for label, params in (("tuned", DecomposeParams()), ("coacd defaults", COACD_DEFAULTS)):
            r = rows[label] = _decompose_row(mesh, params)
            lines.append(f"| {name} | {len(mesh.faces)} | {label} | {r['wall']:.2f} | {r['cpu']:.2f} | {r['hulls']} "
                         f"| {r['iou']:.3f} | {r['hit']:.3f} |")
        t, d = rows["tuned"], rows["coacd defaults"]
        lines.append(f"| {name} | | speed-up (defaults / tuned) | {d['wall'] / t['wall']:.1f}x "
                     f"| {d['cpu'] / t['cpu']:.1f}x | | IoU {t['iou'] - d['iou']:+.3f} | |")
    manifest = _build_scene_timings()
    stages = manifest["timings_s"]
    lines += ["", f"`build_scene(scenes/default/scan.ply)`, cold decomposition cache: {manifest['total_s']:.1f} s "
              f"wall in all; {len(manifest['objects'])} objects, "
              f"{sum(o['hulls'] for o in manifest['objects'])} hulls, {manifest['seats']} seats.", "",
              "| stage | " + " | ".join(stages) + " |", "|---" * (len(stages) + 1) + "|",
              "| seconds | " + " | ".join(f"{v:.2f}" for v in stages.values()) + " |"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("decompose", main())
