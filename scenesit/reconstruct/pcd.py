"""A strict PCD reader (ascii and binary; binary_compressed through Open3D): the points the
header declares are counted, so a truncated file is reported, not read in part.

Open3D fills the missing rows of a truncated ascii PCD with zeros and rejects a truncated
binary one without saying how much was there; this reader parses the header and the data
itself (fields x y z, rgb/rgba packed in 4 bytes, normal_x normal_y normal_z).
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.reconstruct.types import Scan

_log = logging.getLogger(__name__)

_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
_TYPE = {"F": "f", "I": "i", "U": "u"}


def read_pcd(path: Path, *, allow_partial: bool = False) -> Scan:
    """Read a PCD point cloud (x y z, colours from rgb/rgba, normals from normal_x/y/z).

    Args:
        path: the file.
        allow_partial: a truncated file gives a warning and the points that were read.

    Returns:
        The scan in the file's frame and units.

    Raises:
        InputError: a malformed header, no x y z fields, non-numeric data, or (without
            ``allow_partial``) fewer or more points than the header declares.
    """
    data = path.read_bytes()
    head, offset = _header(path, data)
    fields, sizes, types = head["FIELDS"], [int(v) for v in head["SIZE"]], head["TYPE"]
    counts = [int(v) for v in head.get("COUNT", ["1"] * len(fields))]
    declared = int(head["POINTS"][0]) if "POINTS" in head else int(head["WIDTH"][0]) * int(head.get("HEIGHT", ["1"])[0])
    if not (len(fields) == len(sizes) == len(types) == len(counts)) or not {"x", "y", "z"} <= set(fields):
        raise InputError(f"{path}: the PCD header's FIELDS/SIZE/TYPE/COUNT disagree or lack x y z")
    kind = head["DATA"][0].lower()
    if kind == "binary_compressed":
        return _compressed(path, data, offset, declared)
    try:
        dtype = np.dtype([(f, f"<{_TYPE[t]}{s}", (c,)) for f, s, t, c in zip(fields, sizes, types, counts)])
    except (KeyError, TypeError) as exc:
        raise InputError(f"{path}: unknown PCD field type or size ({exc})") from None
    if kind == "binary":
        body = data[offset:]
        n = min(declared, len(body) // dtype.itemsize)
        rec = np.frombuffer(body, dtype, count=n)
        extra = len(body) - declared * dtype.itemsize
    elif kind == "ascii":
        rec, n, extra = _ascii(path, data[offset:], dtype, declared)
    else:
        raise InputError(f"{path}: unknown PCD DATA kind {kind!r} (ascii, binary, binary_compressed)")
    if n < declared or extra > 64:
        what = f"read {n} of {declared} points the header declares" if n < declared \
            else f"{extra} bytes follow the {declared} points the header declares (a wrong count?)"
        if not allow_partial:
            raise InputError(f"{path}: truncated or miscounted PCD: {what}; --allow-partial reads what is there")
        _log.warning("%s: truncated or miscounted PCD: %s; using what was read", path, what)
    return _to_scan(rec, fields)


def _header(path: Path, data: bytes) -> tuple[dict[str, list[str]], int]:
    head: dict[str, list[str]] = {}
    pos = 0
    for _ in range(100):
        eol = data.find(b"\n", pos)
        if eol < 0:
            break
        words = data[pos:eol].decode("latin-1").split()
        pos = eol + 1
        if not words or words[0].startswith("#"):
            continue
        if words[0] not in _KEYS:
            raise InputError(f"{path}: PCD header line {words[0][:30]!r} is not a PCD keyword")
        head[words[0]] = words[1:]
        if words[0] == "DATA":
            break
    if "DATA" not in head or "FIELDS" not in head or not head["DATA"]:
        raise InputError(f"{path}: not a PCD file (no FIELDS and DATA header lines)")
    try:
        for key in ("POINTS", "WIDTH", "HEIGHT"):
            if key in head and not 0 <= int(head[key][0]) <= 10**10:
                raise ValueError(key)
    except (ValueError, IndexError):
        raise InputError(f"{path}: the PCD header's POINTS/WIDTH/HEIGHT are not counts") from None
    return head, pos


def _ascii(path: Path, body: bytes, dtype: np.dtype, declared: int):
    lines = [line.split() for line in body.split(b"\n") if line.strip()]
    width = sum(int(np.prod(dtype[name].shape)) for name in dtype.names)
    rows = lines[:declared]
    n = next((i for i, r in enumerate(rows) if len(r) != width), len(rows))
    cut = not body.rstrip(b" \t\r").endswith(b"\n")
    if n < len(rows) and not (n == len(lines) - 1 and cut):
        raise InputError(f"{path}: PCD data line {n + 1} has {len(rows[n])} values, expected {width}")
    try:
        table = np.array([v for r in rows[:n] for v in r], dtype=np.float64).reshape(n, width)
    except ValueError as exc:
        raise InputError(f"{path}: PCD data is not numeric ({exc})") from None
    rec = np.zeros(n, dtype)
    col = 0
    for name in dtype.names:
        k = int(np.prod(dtype[name].shape))
        rec[name] = table[:, col:col + k].astype(dtype[name].base).reshape(rec[name].shape)
        col += k
    extra = sum(len(r) for r in lines[declared:])
    return rec, n, extra


def _compressed(path: Path, data: bytes, offset: int, declared: int) -> Scan:
    import open3d as o3d

    if len(data) < offset + 8:
        raise InputError(f"{path}: truncated PCD: read 0 of {declared} points (no compressed block)")
    size = int(np.frombuffer(data, "<u4", count=1, offset=offset)[0])
    if len(data) < offset + 8 + size:
        raise InputError(f"{path}: truncated PCD: the compressed block holds {len(data) - offset - 8} of its "
                         f"{size} bytes; 0 of {declared} points can be read")
    pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False)
    if len(pcd.points) != declared:
        raise InputError(f"{path}: corrupt PCD: read {len(pcd.points)} of {declared} points the header declares")
    return Scan(points=np.asarray(pcd.points), colors=np.asarray(pcd.colors) if pcd.has_colors() else None,
                normals=np.asarray(pcd.normals) if pcd.has_normals() else None)


def _to_scan(rec: np.ndarray, fields: list[str]) -> Scan:
    def col(name: str) -> np.ndarray:
        return rec[name][:, 0].astype(np.float64)

    points = np.stack([col(k) for k in "xyz"], axis=1)
    colors = None
    key = next((k for k in ("rgb", "rgba") if k in fields), None)
    if key is not None:
        packed = np.ascontiguousarray(rec[key][:, 0]).view(np.uint32) if rec[key].dtype.itemsize == 4 else None
        if packed is not None:
            colors = np.stack([(packed >> s) & 255 for s in (16, 8, 0)], axis=1) / 255.0
    normals = np.stack([col(f"normal_{a}") for a in "xyz"], axis=1) \
        if {"normal_x", "normal_y", "normal_z"} <= set(fields) else None
    return Scan(points=points, colors=colors, normals=normals)
