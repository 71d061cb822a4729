"""Load a scan (point cloud or mesh) from disk into a ``Scan``, in its own frame and units."""
from __future__ import annotations

import logging
import os
import warnings
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.reconstruct.pcd import read_pcd
from scenesit.reconstruct.ply import read_ply
from scenesit.reconstruct.rgbd import RGBDInput, load_rgbd
from scenesit.reconstruct.types import Scan

_log = logging.getLogger(__name__)

POINT_FORMATS = (".ply", ".pcd", ".xyz", ".txt", ".npz", ".npy")
MESH_FORMATS = (".ply", ".obj", ".glb")
KNOWN_SUFFIXES = tuple(dict.fromkeys(POINT_FORMATS + MESH_FORMATS))
"""Every file suffix ``load_scan`` reads."""

_MAX_BAD_FRACTION = 0.01
"""Up to this fraction of non-finite points are dropped with a note; more is an error."""


def load_scan(path: str | os.PathLike, *, allow_partial: bool = False, rgbd: RGBDInput | None = None) -> Scan:
    """Read a point cloud or a mesh.

    Formats: .ply (point cloud, or mesh when it has faces), .pcd, .xyz/.txt (columns x y z
    [r g b | nx ny nz]), .npz (``points`` [``colors`` ``normals`` ``faces``]), .npy ((n, 3) or
    (n, 6) with rgb), .obj and .glb (meshes).

    Damaged files: a file holding fewer points than it declares (PLY, PCD, NPY and NPZ
    headers, a GLB's length) is an error that says how many were read of how many declared;
    ``allow_partial`` turns it into a warning and the part that was read. Formats that
    declare no count (.xyz/.txt, .obj) are checked for a last line cut short. A few
    non-finite or absurdly distant points (corrupt values such as 1e30, stray returns far
    outside the scan) are dropped with a note; see ``drop_outliers``.

    Args:
        path: the file.
        allow_partial: accept a truncated file (with a warning) instead of failing.
        rgbd: when given, ``path`` is the colour image of an RGB-D frame and this says
            its depth image and camera (see ``rgbd.load_rgbd``); the scan is in the camera frame.

    Returns:
        The scan in the file's frame and units; ``faces`` set when it is a mesh.

    Raises:
        InputError: missing file, unknown suffix, no points, mostly non-finite points, a
            malformed or (without ``allow_partial``) truncated file, or an .obj/.glb without
            faces. The message is one line and names the file.
    """
    path = Path(path)
    if rgbd is not None:
        return _validated(load_rgbd(path, rgbd.depth, rgbd.intrinsics, depth_scale=rgbd.depth_scale,
                                    depth_trunc=rgbd.depth_trunc, format=rgbd.format), path)
    suffix = path.suffix.lower()
    if suffix not in KNOWN_SUFFIXES:
        raise InputError(f"{path}: unknown scan format {path.suffix or '(no suffix)'!r}; "
                         f"known: {' '.join(KNOWN_SUFFIXES)}")
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: the file is empty")
    reader = {".ply": read_ply, ".pcd": read_pcd, ".xyz": _read_text, ".txt": _read_text,
              ".npz": _read_npz, ".npy": _read_npy, ".obj": _read_obj, ".glb": _read_glb}[suffix]
    try:
        scan = reader(path, allow_partial=allow_partial)
    except InputError:
        raise
    except Exception as exc:  # a parser's own error on a malformed file: one line for the user
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: cannot read {suffix} file ({first[:200]}): corrupt or truncated?") from exc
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
    if n_bad > _MAX_BAD_FRACTION * len(points):
        raise InputError(f"{path}: {n_bad} of {len(points)} points have NaN/inf coordinates")
    far = ~good.copy()
    far[good] = _far_outliers(points[good])
    n_far = int(far.sum()) - n_bad
    if n_bad or n_far:
        good = ~far
        what = [f"{n_bad} with NaN/inf coordinates"] if n_bad else []
        what += [f"{n_far} far outside the rest (outliers, e.g. corrupt values)"] if n_far else []
        _log.warning("%s: dropped %d of %d points: %s", path, n_bad + n_far, len(points), ", ".join(what))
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
    return Scan(points=points, colors=colors, normals=normals, faces=faces, source=str(path),
                up_hint=scan.up_hint, units_hint=scan.units_hint)


_OUTLIER_QUANTILE = 0.5  # per cent: the bulk of a scan lies between this percentile and 100 minus it
_OUTLIER_REACH = 1.0  # points farther outside the bulk's box than this many times its size are outliers


def _far_outliers(points: np.ndarray) -> np.ndarray:
    """(n,) bool: points absurdly far from the scan's bulk (corrupt values, stray returns).

    The bulk is the box between the 0.5th and 99.5th percentiles of each coordinate; a point
    more than the box's largest side outside it is an outlier. At most 1 % of the points can
    be outside that box, so at most 1 % are ever dropped; a real scan's far wall or a
    window's view is well within reach.
    """
    if len(points) < 20:
        return np.zeros(len(points), dtype=bool)
    lo, hi = np.percentile(points, [_OUTLIER_QUANTILE, 100 - _OUTLIER_QUANTILE], axis=0)
    reach = _OUTLIER_REACH * max(float((hi - lo).max()), 1e-9)
    return ((points < lo - reach) | (points > hi + reach)).any(axis=1)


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


def _read_text(path: Path, *, allow_partial: bool = False) -> Scan:
    with open(path) as f:
        first = next((line for line in f if line.strip() and not line.lstrip().startswith("#")), "")
    delimiter = "," if "," in first else None
    width = len(first.replace(",", " ").split())
    lines = path.read_bytes().splitlines(keepends=True)
    last, cut = (lines[-1] if lines else b""), bool(lines) and not lines[-1].endswith(b"\n")
    if cut and len(last.replace(b",", b" ").split()) != width and not last.lstrip().startswith(b"#"):
        what = f"its last line has {len(last.replace(b',', b' ').split())} of {width} values"
        if not allow_partial:
            raise InputError(f"{path}: truncated text scan: {what}; --allow-partial reads the lines before it")
        _log.warning("%s: truncated text scan: %s; using the %d lines before it", path, what, len(lines) - 1)
        lines = lines[:-1]
    elif cut and last.strip() and not last.lstrip().startswith(b"#"):
        _log.warning("%s: the text scan has no end of line after its last point: truncated?", path)
    with warnings.catch_warnings():  # an empty file warns; it is reported as "no points"
        warnings.simplefilter("ignore", UserWarning)
        try:
            data = np.loadtxt(lines, delimiter=delimiter, comments="#", ndmin=2)
        except ValueError as exc:
            raise InputError(f"{path}: malformed text scan ({str(exc).splitlines()[0][:160]})") from None
    return _split_columns(data, path)


def _read_npy(path: Path, *, allow_partial: bool = False) -> Scan:
    with open(path, "rb") as f:
        return _split_columns(_npy_rows(f, path.stat().st_size, path, "points", allow_partial), path)


def _npy_rows(f, size: int, path: Path, name: str, allow_partial: bool) -> np.ndarray:
    """An .npy array from an open file of ``size`` bytes; a truncated one is an error that
    counts its complete rows (or, with ``allow_partial``, a warning and those rows)."""
    version = np.lib.format.read_magic(f)
    shape, fortran, dtype = _npy_header(f, version)
    if dtype.hasobject:
        raise InputError(f"{path}: the {name} array holds Python objects; expected numbers")
    row = int(np.prod(shape[1:])) * dtype.itemsize if len(shape) > 1 else dtype.itemsize
    declared = shape[0] if shape else 1
    body = f.read()
    have = min(declared, len(body) // max(row, 1)) if row else declared
    if have < declared:
        what = f"read {have} of {declared} {name} the header declares"
        if fortran or not allow_partial:
            hint = " (column-major: cannot be read in part)" if fortran else "; --allow-partial reads what is there"
            raise InputError(f"{path}: truncated .npy data: {what}{hint}")
        _log.warning("%s: truncated .npy data: %s; using what was read", path, what)
    order = "F" if fortran else "C"
    count = have * (row // dtype.itemsize if dtype.itemsize else 0) if shape else 1
    flat = np.frombuffer(body, dtype, count=count)
    return flat.reshape((have, *shape[1:]) if shape else (), order=order)


def _npy_header(f, version: tuple[int, int]):
    """(shape, fortran_order, dtype) of an .npy header after its magic."""
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(f)
    return np.lib.format.read_array_header_2_0(f)


def _read_npz(path: Path, *, allow_partial: bool = False) -> Scan:
    import zipfile

    try:
        archive = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise InputError(f"{path}: truncated or corrupt .npz archive (its zip directory is missing or damaged)"
                         f"{_npz_local_count(path)}") from None
    with archive:
        names = {n[:-4] if n.endswith(".npy") else n: n for n in archive.namelist()}
        key = next((k for k in ("points", "xyz", "vertices") if k in names), None)
        if key is None:
            raise InputError(f"{path}: no 'points' array (keys: {', '.join(names) or 'none'})")

        def get(name: str) -> np.ndarray | None:
            if name not in names:
                return None
            info = archive.getinfo(names[name])
            with archive.open(info) as f:
                return _npy_rows(f, info.file_size, path, name, allow_partial)

        colors = get("colors")
        if colors is not None and colors.size and (colors.dtype == np.uint8 or np.nanmax(colors) > 1.0):
            colors = colors / 255.0
        return Scan(points=get(key), colors=colors, normals=get("normals"), faces=get("faces"))


def _npz_local_count(path: Path) -> str:
    """'': or '; read N of M points' from the first entry's .npy header when it is stored
    uncompressed (``np.savez``) and its directory at the end of the file is cut off."""
    import struct

    with open(path, "rb") as f:
        head = f.read(30)
        if len(head) < 30 or head[:4] != b"PK\x03\x04" or struct.unpack("<H", head[8:10])[0] != 0:
            return ""
        name_len, extra_len = struct.unpack("<HH", head[26:30])
        name = f.read(name_len).decode("latin-1")
        f.read(extra_len)
        start = f.tell()
        try:
            version = np.lib.format.read_magic(f)
            shape, _, dtype = _npy_header(f, version)
        except Exception:  # noqa: BLE001 - a damaged header: nothing more to say
            return ""
        row = int(np.prod(shape[1:])) * dtype.itemsize if len(shape) > 1 else dtype.itemsize
        have = (path.stat().st_size - f.tell()) // max(row, 1)
        del start
    label = name[:-4] if name.endswith(".npy") else name
    return f"; its {label!r} array: at most {min(have, shape[0] if shape else 1)} of {shape[0] if shape else 1} rows there"


def _read_obj(path: Path, *, allow_partial: bool = False) -> Scan:
    """An .obj mesh, its v and f lines checked first: OBJ declares no counts, so a line cut
    short at the end is the sign of truncation, and a malformed line elsewhere of corruption
    (trimesh would skip it, and the mesh would silently lose a vertex or a face)."""
    data = path.read_bytes()
    lines = data.split(b"\n")
    bad = _bad_obj_line(lines)
    if bad is not None:
        number, line = bad
        text = line.strip()[:40].decode("latin-1")
        if number < len(lines) - 1 or data.endswith(b"\n"):
            raise InputError(f"{path}: malformed .obj line {number + 1} {text!r} (corrupt?)")
        scan = _read_trimesh_bytes(b"\n".join(lines[:-1]) + b"\n", path)  # the lines before the cut one
        what = f"its last line {text!r} is cut short; {len(scan.points)} vertices and {len(scan.faces)} faces before it"
        if not allow_partial:
            raise InputError(f"{path}: truncated .obj: {what}; --allow-partial uses them")
        _log.warning("%s: truncated .obj: %s", path, what)
        return scan
    if data.strip() and not data.endswith(b"\n"):
        _log.warning("%s: the .obj has no end of line after its last record: truncated?", path)
    return _read_trimesh(path)


def _bad_obj_line(lines: list[bytes]) -> tuple[int, bytes] | None:
    """(index, line) of the first malformed v/vn/vt/f line, or None."""
    vertices = 0
    for i, line in enumerate(lines):
        words = line.split()
        if not words or words[0] not in (b"v", b"vn", b"vt", b"f"):
            continue
        try:
            if words[0] == b"f":
                idx = [int(w.split(b"/")[0]) for w in words[1:]]
                if len(idx) < 3 or any(k == 0 or k > vertices or k < -vertices for k in idx):
                    return i, line
            else:
                values = [float(w) for w in words[1:]]
                if len(values) not in ((3, 4, 6, 7) if words[0] == b"v" else (1, 2, 3)):
                    return i, line
                vertices += words[0] == b"v"
        except ValueError:
            return i, line
    return None


def _read_trimesh_bytes(data: bytes, path: Path) -> Scan:
    import io

    import trimesh

    mesh = trimesh.load(io.BytesIO(data), file_type=path.suffix.lstrip(".").lower(), force="mesh", process=False)
    faces = np.asarray(getattr(mesh, "faces", np.empty((0, 3)))).reshape(-1, 3)
    return Scan(points=np.asarray(mesh.vertices), faces=faces)


def _read_glb(path: Path, *, allow_partial: bool = False) -> Scan:
    """A .glb mesh; its 12-byte header declares the file's length, so truncation is caught."""
    del allow_partial  # a cut binary glTF cannot be read in part
    head = path.read_bytes()[:12]
    if len(head) < 12 or head[:4] != b"glTF":
        raise InputError(f"{path}: not a binary glTF file (no 'glTF' magic)")
    length, size = int(np.frombuffer(head, "<u4", count=1, offset=8)[0]), path.stat().st_size
    if size < length:
        raise InputError(f"{path}: truncated .glb: {size} of the {length} bytes its header declares "
                         f"(no vertices can be read; a cut .glb cannot be read in part)")
    return _read_trimesh(path)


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
    return Scan(points=np.asarray(mesh.vertices), colors=colors, faces=faces.reshape(-1, 3))
