"""The full model on chairs never used in training: reconstructed from generated scans, and real ones.

``python -m benchmarks.bench_unseen_chairs [TRIALS]`` (default 128 Easy trials per chair, seed 2000; writes
``benchmarks/results/unseen_chairs.md``). Each chair becomes a mesh the way ``build-scene`` makes a seating
object's solid (``affordance.repair.mesh_from_points`` on its scanned points, then ``repair_mesh``), is
written to a PLY, and is evaluated as a user's chair mesh (``scenesit evaluate --chair MESH``: the mesh is
stood on a floor, its seat detected again, repaired and convex-decomposed):

- generated scans: the chair and stool objects ``detect`` finds in easy synth rooms (seeds 1000..; the
  detection's own points, so the scan's holes and noise are in the mesh);
- real scans: the four labelled chairs of ScanNet scene0451_01 in ``../shared/realdata/`` (their
  labelled points, floor at z = 0; skipped when absent). No real chair mesh is stored in the repository.

The training chairs' figure to compare with is the same command on the procedural training styles (the
DESIGN.md protocol: 12 chairs of the seed's draw), run in the same process.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

_SCANNET = Path(__file__).resolve().parents[2] / "shared" / "realdata" / "scannet_scene0451_01"
_REAL_CHAIRS = (30, 43, 45, 46)  # ScanNet instance ids of scene0451_01's chairs
_N_SCANNED = 6  # chairs taken from generated scans
_COMMAND = "python -m benchmarks.bench_unseen_chairs"


def _write_solid(points: np.ndarray, path: Path) -> Path:
    """The solid ``build-scene`` would make of one object's points ((n, 3), world frame), written to ``path``."""
    from scenesit.affordance.repair import mesh_from_points, repair_mesh

    repair_mesh(mesh_from_points(points)).export(path)
    return path


def _scanned_chairs(folder: Path) -> list[tuple[str, Path]]:
    """(label, mesh path) of the first ``_N_SCANNED`` chairs and stools detected in easy synth rooms."""
    from benchmarks.bench_seats import _world
    from scenesit.affordance import detect
    from scenesit.synth import generate_room, scan_room

    out, seed = [], 1000
    while len(out) < _N_SCANNED:
        room = generate_room(seed)
        scan = scan_room(room, np.random.default_rng([seed, 1]), n_points=200_000)
        detection = detect(_world(scan.points))
        objects = {s.id: s for s in detection.segments}
        for seat in detection.seats:
            if seat.kind in ("chair", "stool") and len(out) < _N_SCANNED:
                points = np.asarray(detection.world.points)[objects[seat.object_id].point_indices]
                label = f"room {seed}, object {seat.object_id} ({seat.kind})"
                out.append((label, _write_solid(points, folder / f"scan_{seed}_{seat.object_id}.ply")))
        seed += 1
    return out


def _real_chairs(folder: Path) -> list[tuple[str, Path]]:
    """(label, mesh path) of scene0451_01's labelled chairs, floor at z = 0 (empty when the data is absent)."""
    from scenesit.reconstruct import prepare

    npy = _SCANNET / "scene0451_01_labelled.npy"
    if not npy.exists():
        return []
    world = prepare(_SCANNET / "scene0451_01.ply", up="z", units="m")
    to_world = np.asarray(world.input_to_world, dtype=np.float64)
    labelled = np.load(npy)
    xyz, inst = labelled[:, :3].astype(np.float64), labelled[:, 7].astype(np.int64)
    out = []
    for c in _REAL_CHAIRS:
        points = xyz[inst == c] @ to_world[:3, :3].T + to_world[:3, 3]
        out.append((f"ScanNet scene0451_01 chair {c}", _write_solid(points, folder / f"scannet_chair_{c}.ply")))
    return out


def main(trials: int = 128) -> str:
    """Evaluate the full model on each unseen chair and on the training chairs; return the markdown section."""
    from scenesit.control.evaluate import evaluate
    from scenesit.errors import InputError

    rows, rates = [], {"generated scans": [], "real scans": []}
    t0 = time.perf_counter()
    train = evaluate("easy", "meta", trials=trials, seed=2000)
    with tempfile.TemporaryDirectory() as tmp:
        chairs = [("generated scans", *c) for c in _scanned_chairs(Path(tmp))]
        chairs += [("real scans", *c) for c in _real_chairs(Path(tmp))]
        for source, label, path in chairs:
            try:
                r = evaluate("easy", "meta", trials=trials, seed=2000, chair_mesh=str(path))
            except InputError as exc:  # no seat found on the mesh: a failure of the pipeline, reported
                rows.append(f"| {source} | {label} | no seat found on its mesh ({exc}) | - | - |")
                rates[source].append(0.0)
                continue
            rates[source].append(r.success_rate)
            rows.append(f"| {source} | {label} | {100 * r.success_rate:.1f} % | {r.min_dist_mean:.3f} m | "
                        f"{r.falls} |")
    lines = [f"## The full model on chairs never used in training (`{_COMMAND} {trials}`)", "",
             f"{trials} Easy trials per chair (seed 2000, the full model `meta`, one worker); each chair a mesh made "
             "as `build-scene` makes a seating object's solid, evaluated as `scenesit evaluate --chair MESH` "
             "(see the module docstring). Training chairs: the same command on the procedural training styles: "
             f"**{100 * train.success_rate:.1f} %** (min dist {train.min_dist_mean:.3f} m).", "",
             "| source | chair | success | min dist mean | falls |", "|---|---|---|---|---|", *rows, ""]
    for source, values in rates.items():
        if values:
            mean = 100 * float(np.mean(values))
            lines.append(f"- {source}: mean success {mean:.1f} % over {len(values)} chairs "
                         f"({mean - 100 * train.success_rate:+.1f} points against the training chairs).")
    lines.append(f"\nWall time {time.perf_counter() - t0:.0f} s.")
    return "\n".join(lines)


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("unseen_chairs", main(int(sys.argv[1]) if len(sys.argv) > 1 else 128))
