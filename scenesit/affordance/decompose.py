"""Convex decomposition of repaired furniture into collision hulls (CoACD), cached and parallel.

CoACD at its defaults takes tens of seconds for a chair; ``DecomposeParams()`` is tuned for
speed (coarser concavity threshold, a hull cap, lower preprocess and sampling resolution,
fewer MCTS iterations; benchmarks/bench_decompose.py measures the trade-off). Results are
cached by a hash of the mesh (in its canonical pose) and the parameters, in
``$SCENESIT_CACHE/coacd`` or ``~/.cache/scenesit/coacd``; several meshes decompose in up to
two worker processes.

Each mesh is decomposed in a canonical pose: centred on its centroid and turned about +Z
to its horizontal principal axes. Hulls therefore do not depend on where an object stands
or which way it faces (up to CoACD's own tolerance), a moved copy of a mesh hits the
cache, and +Z stays up, so CoACD's axis-aligned cuts still follow seat surfaces.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import trimesh

from scenesit.atomic import atomic_path
from scenesit.errors import InputError

_log = logging.getLogger(__name__)

_CONVEX_ENOUGH = 0.985
"""A mesh filling this fraction of its convex hull is taken as one hull, without CoACD."""
_MAX_PROCESSES = 2
"""Worker processes for several meshes (the target machine has 2 cores)."""


@dataclass(frozen=True)
class DecomposeParams:
    """CoACD settings (the names are ``coacd.run_coacd``'s keywords).

    Attributes:
        threshold: concavity threshold, dimensionless (fraction of the mesh's bounding-box
            diagonal); CoACD stops cutting a part whose concavity is below it.
        max_convex_hull: cap on the number of hulls (-1: none); parts merge down to it.
        preprocess_mode: "auto", "on" or "off": CoACD's manifold remeshing of the input.
        preprocess_resolution: voxels per axis of that remeshing.
        resolution: surface samples per part for the concavity metric.
        mcts_nodes: children per node of the cut-plane search tree.
        mcts_iterations: search iterations per cut.
        mcts_max_depth: search depth (cuts looked ahead).
        max_ch_vertex: vertex cap per hull.
        seed: CoACD's random seed.
    """

    threshold: float = 0.08
    max_convex_hull: int = 12
    # "off": our input is already a manifold (repair_mesh); CoACD's remeshing would cost time
    # and, at a coarse resolution, the thin parts (legs, slats).
    preprocess_mode: str = "off"
    preprocess_resolution: int = 30
    resolution: int = 1000
    mcts_nodes: int = 12
    mcts_iterations: int = 60
    mcts_max_depth: int = 2
    max_ch_vertex: int = 64
    seed: int = 0


COACD_DEFAULTS = DecomposeParams(threshold=0.05, max_convex_hull=-1, preprocess_mode="auto",
                                 preprocess_resolution=50, resolution=2000, mcts_nodes=20, mcts_iterations=150, mcts_max_depth=3,
                                 max_ch_vertex=256)
"""CoACD's own defaults (coacd 1.0.14), for comparison."""
COARSE_PARAMS = DecomposeParams(threshold=0.15, max_convex_hull=6, resolution=500, mcts_nodes=10, mcts_iterations=30)
"""For furniture nobody sits on (tables, shelves): it only has to block the way, so fewer,
looser hulls at a fraction of the time."""


def default_cache_dir() -> Path:
    """``$SCENESIT_CACHE/coacd`` if that variable is set, else ``~/.cache/scenesit/coacd``."""
    root = os.environ.get("SCENESIT_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "scenesit") / "coacd"


def decompose(mesh: trimesh.Trimesh, params: DecomposeParams = DecomposeParams(), *,
              cache_dir: str | os.PathLike | None = None) -> list[np.ndarray]:
    """Split a watertight mesh into convex hulls (in this process; cached).

    Args:
        mesh: watertight mesh (``repair_mesh`` output), world frame, metres.
        params: CoACD settings.
        cache_dir: where results are cached; None: ``default_cache_dir()``.

    Returns:
        One (k, 3) float64 array of hull vertices per hull, world frame, metres.

    Raises:
        InputError: the mesh is empty or encloses no volume.
    """
    return decompose_many([mesh], params, cache_dir=cache_dir, processes=0)[0]


def decompose_many(meshes: Sequence[trimesh.Trimesh],
                   params: DecomposeParams | Sequence[DecomposeParams] = DecomposeParams(), *,
                   cache_dir: str | os.PathLike | None = None, processes: int = _MAX_PROCESSES,
                   on_done: Callable[[int], None] | None = None) -> list[list[np.ndarray]]:
    """Decompose several meshes: cached ones at once, the rest in up to ``processes`` workers.

    Args:
        meshes: watertight meshes, world frame, metres.
        params: CoACD settings, one for all or one per mesh.
        cache_dir: cache folder; None: ``default_cache_dir()``.
        processes: worker processes for the uncached meshes (at most 2 are used); 0 runs
            CoACD in this process (no start-up cost, but a CoACD abort ends the process).
        on_done: called with a mesh's index when its hulls are ready (progress display).

    Returns:
        Per mesh, its hulls as (k, 3) float64 vertex arrays, world frame, metres.

    Raises:
        InputError: a mesh is not watertight, or CoACD failed on it.
    """
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    per_mesh = [params] * len(meshes) if isinstance(params, DecomposeParams) else list(params)
    if len(per_mesh) != len(meshes):
        raise ValueError(f"`params` should be one DecomposeParams or one per mesh ({len(meshes)}): got {len(per_mesh)}")
    poses = [_canonical_pose(m) for m in meshes]
    canon = [_transformed(m, np.linalg.inv(pose)) for m, pose in zip(meshes, poses)]
    keys = [_cache_key(m, p) for m, p in zip(canon, per_mesh)]
    local: dict[int, list[np.ndarray]] = {}
    missing: dict[str, list[int]] = {}  # one job per distinct key: identical objects run once
    for i, key in enumerate(keys):
        hit = _cache_read(cache / f"{key}.npz")
        if hit is None:
            missing.setdefault(key, []).append(i)
        else:
            local[i] = hit
            if on_done:
                on_done(i)
    jobs = [(key, idx[0]) for key, idx in missing.items()]

    def store(key: str, hulls: list[np.ndarray]) -> None:
        _cache_write(cache / f"{key}.npz", hulls)
        for i in missing[key]:
            local[i] = hulls
            if on_done:
                on_done(i)

    if processes <= 0:
        for key, i in jobs:
            store(key, _run_coacd(canon[i].vertices, canon[i].faces, per_mesh[i]))
    elif jobs:
        _run_workers([(key, canon[i], per_mesh[i]) for key, i in jobs], min(processes, _MAX_PROCESSES), store)
    return [[_apply(h, pose) for h in local[i]] for i, pose in enumerate(poses)]


def volume_iou(hulls: Sequence[np.ndarray], mesh: trimesh.Trimesh) -> float:
    """Volume intersection over union of the hulls' union against a watertight mesh.

    Args:
        hulls: (k, 3) vertex arrays, same frame as ``mesh``.
        mesh: watertight mesh.

    Returns:
        IoU in [0, 1], exact up to floating point (manifold3d booleans).
    """
    import manifold3d as m3

    from scenesit.affordance.repair import _to_manifold

    solid = _to_manifold(mesh)
    if solid is None:
        raise InputError("volume_iou needs a watertight mesh: repair it first (repair_mesh)")
    union = m3.Manifold.batch_boolean([m3.Manifold.hull_points(np.asarray(h, dtype=np.float32))
                                       for h in hulls], m3.OpType.Add)
    both = (union ^ solid).volume()
    either = (union + solid).volume()
    return float(both / either) if either > 0 else 0.0


def hull_volume(hulls: Sequence[np.ndarray]) -> float:
    """Volume of the union of convex hulls, cubic metres (overlaps counted once)."""
    import manifold3d as m3

    union = m3.Manifold.batch_boolean([m3.Manifold.hull_points(np.asarray(h, dtype=np.float32))
                                       for h in hulls], m3.OpType.Add)
    return float(union.volume())


def _run_workers(jobs: list[tuple[str, trimesh.Trimesh, DecomposeParams]], workers: int,
                 store: Callable[[str, list[np.ndarray]], None]) -> None:
    """Run CoACD jobs in up to ``workers`` child processes (``python -m`` this module).

    Plain subprocesses rather than multiprocessing: nothing of the caller's ``__main__`` is
    re-run, and a CoACD abort ends only its child, which is reported as an InputError.
    """
    import subprocess
    import sys
    import tempfile

    env = dict(os.environ, OMP_NUM_THREADS="1")
    with tempfile.TemporaryDirectory(prefix="scenesit-coacd-") as tmp:
        pending = list(jobs)
        running: list[tuple[str, trimesh.Trimesh, Path, subprocess.Popen]] = []
        while pending or running:
            while pending and len(running) < workers:
                key, mesh, params = pending.pop(0)
                job, out = Path(tmp) / f"{key}.in.npz", Path(tmp) / f"{key}.out.npz"
                np.savez(job, vertices=mesh.vertices, faces=mesh.faces,
                         params=json.dumps(dataclasses.asdict(params)))
                proc = subprocess.Popen([sys.executable, "-c", _WORKER, str(job), str(out)], env=env,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                running.append((key, mesh, out, proc))
            key, mesh, out, proc = running.pop(0)
            _, err = proc.communicate()
            hulls = _cache_read(out) if proc.returncode == 0 else None
            if hulls is None:
                for *_, other in running:
                    other.kill()
                detail = err.decode(errors="replace").strip().splitlines()[-1:] or ["no message"]
                raise InputError(f"convex decomposition (CoACD) failed on a mesh of {len(mesh.faces)} faces "
                                 f"(exit status {proc.returncode}: {detail[0]})")
            store(key, hulls)


def _worker_main(argv: list[str]) -> None:
    """Child process: ``python -m scenesit.affordance.decompose JOB.npz OUT.npz``."""
    with np.load(argv[0]) as z:
        params = DecomposeParams(**json.loads(str(z["params"])))
        hulls = _run_coacd(z["vertices"], z["faces"], params)
    with open(argv[1], "wb") as f:
        np.savez(f, count=np.int64(len(hulls)), **{f"hull_{k}": h for k, h in enumerate(hulls)})


def _run_coacd(vertices: np.ndarray, faces: np.ndarray, params: DecomposeParams) -> list[np.ndarray]:
    """CoACD on one mesh (canonical pose); runs in a worker process too, so module-level."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    hull = mesh.convex_hull
    if mesh.volume >= _CONVEX_ENOUGH * hull.volume:
        return [np.asarray(hull.vertices, dtype=np.float64)]
    import coacd

    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int32)),
                            **dataclasses.asdict(params))
    return [np.ascontiguousarray(v, dtype=np.float64) for v, _ in parts if len(v) >= 4]


def _canonical_pose(mesh: trimesh.Trimesh) -> np.ndarray:
    """(4, 4) pose of the canonical frame in the world: origin at the volume centroid, x/y
    along the horizontal principal axes (largest first), z up. Sign ambiguities are settled
    by the third moments, so a yawed or moved copy gets the same canonical mesh."""
    if len(mesh.faces) == 0 or not mesh.is_volume:
        raise InputError("decompose needs a watertight mesh with volume: repair it first (repair_mesh)")
    center = np.asarray(mesh.center_mass, dtype=np.float64)
    xy = np.asarray(mesh.vertices[:, :2], dtype=np.float64) - center[:2]
    inertia = mesh.moment_inertia[:2, :2]
    _, vecs = np.linalg.eigh(inertia)  # ascending inertia: axis of least inertia = longest extent
    axes = vecs.T.copy()
    for a in axes:
        if np.sum((xy @ a) ** 3) < 0:
            a *= -1.0
    rot = np.eye(3)
    rot[:2, 0], rot[:2, 1] = axes[0], axes[1]
    if np.linalg.det(rot) < 0:
        rot[:2, 1] *= -1.0
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, center
    return pose


def _transformed(mesh: trimesh.Trimesh, transform: np.ndarray) -> trimesh.Trimesh:
    return trimesh.Trimesh(_apply(mesh.vertices, transform), np.asarray(mesh.faces), process=False)


def _apply(points: np.ndarray, transform: np.ndarray) -> np.ndarray:
    return np.asarray(points, dtype=np.float64) @ transform[:3, :3].T + transform[:3, 3]


def _cache_key(mesh: trimesh.Trimesh, params: DecomposeParams) -> str:
    """Hash of the canonical mesh (vertices to 0.1 mm) and the parameters."""
    from importlib.metadata import version

    h = hashlib.sha256()
    h.update(np.round(np.asarray(mesh.vertices), 4).astype(np.float64).tobytes())
    h.update(np.asarray(mesh.faces, dtype=np.int64).tobytes())
    h.update(json.dumps(dataclasses.asdict(params), sort_keys=True).encode())
    h.update(version("coacd").encode())
    return h.hexdigest()[:32]


def _cache_read(path: Path) -> list[np.ndarray] | None:
    try:
        with np.load(path) as z:
            return [z[f"hull_{k}"] for k in range(int(z["count"]))]
    except (OSError, KeyError, ValueError):
        return None  # missing or unreadable entry: recompute


def _cache_write(path: Path, hulls: list[np.ndarray]) -> None:
    try:
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, count=np.int64(len(hulls)), **{f"hull_{k}": h for k, h in enumerate(hulls)})
    except OSError as exc:  # a read-only cache must not stop a build
        _log.warning("decompose: could not write cache entry %s: %s", path, exc)


# Not `python -m` this module: the package __init__ imports it first, which runpy warns about.
_WORKER = f"import sys; from {__name__} import _worker_main; _worker_main(sys.argv[1:])"
