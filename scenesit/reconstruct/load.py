"""Load a scan (point cloud or mesh) from disk into a ``Scan``, in its own frame and units."""
from __future__ import annotations

import logging
import os
import warnings
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.reconstruct.types import Scan

_log = logging.getLogger(__name__)

POINT_FORMATS = (".ply", ".pcd", ".xyz", ".txt", ".npz", ".npy")
MESH_FORMATS = (".ply", ".obj", ".glb")
KNOWN_SUFFIXES = tuple(dict.fromkeys(POINT_FORMATS + MESH_FORMATS))
"""Every file suffix ``load_scan`` reads."""

_MAX_BAD_FRACTION = 0.01
"""Up to this fraction of non-finite points are dropped with a note; more is an error."""


def load_scan(path: str | os.PathLike) -> Scan:
    """Read a point cloud or a mesh.

    Formats: .ply (point cloud, or mesh when it has faces), .pcd, .xyz/.txt (columns x y z
    [r g b | nx ny nz]), .npz (``points`` [``colors`` ``normals`` ``faces``]), .npy ((n, 3) or
    (n, 6) with rgb), .obj and .glb (meshes).

    Args:
        path: the file.

    Returns:
        The scan in the file's frame and units; ``faces`` set when it is a mesh.

    Raises:
        InputError: missing file, unknown suffix, no points, mostly non-finite points, or an
            .obj/.glb without faces. The message is one line and names the file.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in KNOWN_SUFFIXES:
        raise InputError(f"{path}: unknown scan format {path.suffix or '(no suffix)'!r}; "
                         f"known: {' '.join(KNOWN_SUFFIXES)}")
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: the file is empty")
    reader = {".ply": _read_ply, ".pcd": _read_o3d_points, ".xyz": _read_text, ".txt": _read_text,
              ".npz": _read_npz, ".npy": _read_npy, ".obj": _read_trimesh, ".glb": _read_trimesh}[suffix]
    try:
        scan = reader(path)
    except InputError:
        raise
    except Exception as exc:  # a parser's own error on a malformed file: one line for the user
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: cannot read {suffix} file ({first})") from exc
    return _validated(scan, path)


def _validated(scan: Scan, path: Path) -> Scan:
    """Coerce arrays to float64/int64, drop a few non-finite points, reject empty scans."""
    points = np.ascontiguousarray(scan.points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        raise InputError(f"{path}: the scan has no points")
    colors = None if scan.colors is None else np.ascontiguousarray(scan.colors, dtype=np.float64).reshape(-1, 3)
    normals = None if scan.normals is None else np.ascontiguousarray(scan.normals, dtype=np.float64).reshape(-1, 3)
    faces = None if scan.faces is None else np.ascontiguousarray(scan.faces, dtype=np.int64).reshape(-1, 3)
    for name, arr in (("colors", colors), ("normals", normals)):
        if arr is not None and len(arr) != len(points):
            raise InputError(f"{path}: {len(arr)} {name} for {len(points)} points")
    if faces is not None and len(faces) and (faces.min() < 0 or faces.max() >= len(points)):
        raise InputError(f"{path}: face indices outside the {len(points)} vertices")
    good = np.isfinite(points).all(axis=1)
    n_bad = int(len(points) - good.sum())
    if n_bad:
        if n_bad > _MAX_BAD_FRACTION * len(points):
            raise InputError(f"{path}: {n_bad} of {len(points)} points have NaN/inf coordinates")
        _log.warning("%s: dropped %d of %d points with NaN/inf coordinates", path, n_bad, len(points))
        remap = np.cumsum(good) - 1
        if faces is not None:
            faces = remap[faces[good[faces].all(axis=1)]]
        points = points[good]
        colors = None if colors is None else colors[good]
        normals = None if normals is None else normals[good]
    if colors is not None:
        colors = np.clip(np.nan_to_num(colors), 0.0, 1.0)
    if normals is not None and not np.isfinite(normals).all():
        normals = None  # partial normals are useless downstream; they get re-estimated
    return Scan(points=points, colors=colors, normals=normals, faces=faces, source=str(path))


def _ply_face_count(path: Path) -> int:
    """Number of faces a PLY header declares (0 for a point cloud)."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"ply":
            raise InputError(f"{path}: not a PLY file (no 'ply' magic line)")
        for _ in range(1000):
            line = f.readline()
            if not line or line.strip() == b"end_header":
                break
            words = line.split()
            if len(words) == 3 and words[0] == b"element" and words[1] == b"face":
                return int(words[2])
    return 0


def _read_ply(path: Path) -> Scan:
    if _ply_face_count(path) > 0:
        return _read_o3d_mesh(path)
    return _read_o3d_points(path)


def _read_o3d_points(path: Path) -> Scan:
    import open3d as o3d

    pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False)
    return Scan(points=np.asarray(pcd.points),
                colors=np.asarray(pcd.colors) if pcd.has_colors() else None,
                normals=np.asarray(pcd.normals) if pcd.has_normals() else None)


def _read_o3d_mesh(path: Path) -> Scan:
    import open3d as o3d

    mesh = o3d.io.read_triangle_mesh(str(path))
    return Scan(points=np.asarray(mesh.vertices),
                colors=np.asarray(mesh.vertex_colors) if mesh.has_vertex_colors() else None,
                normals=np.asarray(mesh.vertex_normals) if mesh.has_vertex_normals() else None,
                faces=np.asarray(mesh.triangles))


def _split_columns(data: np.ndarray, path: Path) -> Scan:
    """(n, 3|6+) array -> Scan; columns 3:6 are rgb (0-1 or 0-255) or, when signed, normals."""
    data = np.asarray(data, dtype=np.float64)
    if data.ndim == 1 and data.size == 3:
        data = data.reshape(1, 3)
    if data.size == 0:
        return Scan(points=np.empty((0, 3)))
    if data.ndim != 2 or data.shape[1] < 3:
        raise InputError(f"{path}: expected an (n, 3) or (n, 6) array of x y z [r g b], got shape {data.shape}")
    points, extra = data[:, :3], data[:, 3:6] if data.shape[1] >= 6 else None
    if extra is None:
        return Scan(points=points)
    finite = extra[np.isfinite(extra).all(axis=1)]
    if len(finite) and finite.min() < 0.0:
        return Scan(points=points, normals=extra)
    return Scan(points=points, colors=extra / 255.0 if len(finite) and finite.max() > 1.0 else extra)


def _read_text(path: Path) -> Scan:
    with open(path) as f:
        first = next((line for line in f if line.strip() and not line.lstrip().startswith("#")), "")
    delimiter = "," if "," in first else None
    with warnings.catch_warnings():  # an empty file warns; it is reported as "no points"
        warnings.simplefilter("ignore", UserWarning)
        data = np.loadtxt(path, delimiter=delimiter, comments="#", ndmin=2)
    return _split_columns(data, path)


def _read_npy(path: Path) -> Scan:
    return _split_columns(np.load(path, allow_pickle=False), path)


def _read_npz(path: Path) -> Scan:
    with np.load(path, allow_pickle=False) as data:
        key = next((k for k in ("points", "xyz", "vertices") if k in data), None)
        if key is None:
            raise InputError(f"{path}: no 'points' array (keys: {', '.join(data.files) or 'none'})")
        colors = data["colors"] if "colors" in data else None
        if colors is not None and colors.size and (colors.dtype == np.uint8 or np.nanmax(colors) > 1.0):
            colors = colors / 255.0
        return Scan(points=data[key], colors=colors,
                    normals=data["normals"] if "normals" in data else None,
                    faces=data["faces"] if "faces" in data else None)


def _read_trimesh(path: Path) -> Scan:
    import trimesh

    mesh = trimesh.load(str(path), force="mesh", process=False)
    faces = np.asarray(getattr(mesh, "faces", np.empty((0, 3))))
    if len(faces) == 0:
        raise InputError(f"{path}: the mesh has no faces")
    colors = None
    visual = mesh.visual
    if visual is not None and visual.kind is not None:
        if visual.kind != "vertex":
            visual = visual.to_color()  # textures and face colours -> per-vertex colours
        vc = np.asarray(visual.vertex_colors)
        if len(vc) == len(mesh.vertices):
            colors = vc[:, :3] / 255.0
    return Scan(points=np.asarray(mesh.vertices), colors=colors, faces=faces)
