"""Single RGB-D frames (a colour image, a depth image and pinhole intrinsics) as scans.

The frame a RealSense, Kinect or Structure sensor gives: depth back-projected with
Open3D's RGBD readers (``create_from_color_and_depth``, ``create_from_tum_format``,
``create_from_nyu_format``). The points are in the **camera frame** (+X right, +Y down,
+Z forward, metres), so the scan carries ``up_hint='-y'`` and ``units_hint='m'`` for the
gravity finder (``gravity.to_world``), which then looks for a floor facing -Y, tilted by
up to the camera's pitch.

Depth images: 16-bit PNG (``depth_scale`` units per metre: 1000 for millimetres, as
RealSense and Kinect v2 write; 5000 for TUM RGB-D) or the NYU Depth v2 raw Kinect PGM
(``format='nyu'``, chosen automatically for .pgm: Open3D's disparity-to-metres conversion).
Colour images: PNG/JPEG, or PPM (NYU).
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.reconstruct.types import Scan

RGBD_FORMATS = ("auto", "plain", "tum", "nyu")
"""Depth encodings ``load_rgbd`` reads: plain (``depth_scale``), TUM (5000 per metre), NYU raw."""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera intrinsics of the depth (registered colour) image, in pixels."""

    fx: float  # pixels: focal length along image x
    fy: float  # pixels: focal length along image y
    cx: float  # pixels: principal point, column
    cy: float  # pixels: principal point, row

    @classmethod
    def parse(cls, text: str) -> Intrinsics:
        """'fx,fy,cx,cy' (pixels) -> Intrinsics; raises InputError naming ``--intrinsics``."""
        try:
            values = [float(v) for v in str(text).split(",")]
        except ValueError:
            values = []
        if len(values) != 4 or not np.isfinite(values).all():
            raise InputError(f"--intrinsics should be fx,fy,cx,cy in pixels, e.g. 525,525,319.5,239.5: got {text!r}")
        return cls(*values)


@dataclass(frozen=True)
class RGBDInput:
    """What turns a colour image into a scan: its depth image and camera.

    Attributes:
        depth: the depth image file (16-bit PNG, or NYU raw .pgm).
        intrinsics: the camera's pinhole intrinsics, pixels.
        depth_scale: depth image units per metre (1000: millimetres; TUM 5000). Ignored for NYU.
        depth_trunc: metres; depth beyond this is dropped (sensor noise grows with range).
        format: 'auto' (.pgm -> 'nyu', else 'plain'), 'plain', 'tum' or 'nyu'.
    """

    depth: str | os.PathLike
    intrinsics: Intrinsics
    depth_scale: float = 1000.0  # depth units per metre
    depth_trunc: float = 8.0  # metres
    format: str = "auto"


def load_rgbd(color: str | os.PathLike, depth: str | os.PathLike, intrinsics: Intrinsics | str, *,
              depth_scale: float = 1000.0, depth_trunc: float = 8.0, format: str = "auto") -> Scan:
    """Back-project one RGB-D frame into a coloured point cloud in the camera frame.

    Args:
        color: colour image file (PNG/JPEG/PPM), the same size as the depth image.
        depth: depth image file (16-bit PNG, or NYU raw PGM).
        intrinsics: ``Intrinsics`` or 'fx,fy,cx,cy', pixels.
        depth_scale: depth units per metre (1000 for millimetres, 5000 for TUM).
        depth_trunc: metres; farther depth is dropped.
        format: 'auto', 'plain', 'tum' or 'nyu' (see the module docstring).

    Returns:
        A ``Scan``: (n, 3) float64 points in the camera frame (+X right, +Y down, +Z
        forward), metres; (n, 3) colours in [0, 1]; ``up_hint='-y'``, ``units_hint='m'``.

    Raises:
        InputError: a missing or unreadable image, sizes that differ, bad intrinsics or
            depth scale, or no valid depth pixel. One line, naming the file or flag.
    """
    import open3d as o3d

    color, depth = Path(color), Path(depth)
    cam = Intrinsics.parse(intrinsics) if isinstance(intrinsics, str) else intrinsics
    fmt = str(format).lower()
    if fmt not in RGBD_FORMATS:
        raise InputError(f"RGB-D format should be one of {', '.join(RGBD_FORMATS)}: got {format!r}")
    if fmt == "auto":
        fmt = "nyu" if depth.suffix.lower() == ".pgm" else "plain"
    if not (np.isfinite(depth_scale) and depth_scale > 0):
        raise InputError(f"--depth-scale should be a positive number of depth units per metre: got {depth_scale}")
    if not (np.isfinite(depth_trunc) and depth_trunc > 0):
        raise InputError(f"--depth-trunc should be a positive distance in metres: got {depth_trunc}")
    rgb = _read_color(color)
    raw = _read_depth(depth, fmt)
    (h, w), (dh, dw) = rgb.shape[:2], raw.shape[:2]
    if (h, w) != (dh, dw):
        raise InputError(f"{color}: the colour image is {w}x{h} pixels but the depth image {depth.name} is {dw}x{dh}")
    if not (cam.fx > 0 and cam.fy > 0 and 0 <= cam.cx <= w and 0 <= cam.cy <= h):
        raise InputError(f"--intrinsics {cam.fx:g},{cam.fy:g},{cam.cx:g},{cam.cy:g} do not fit a {w}x{h} image "
                         f"(fx, fy > 0; cx in 0-{w}; cy in 0-{h})")
    if not (raw > 0).any():
        raise InputError(f"{depth}: the depth image has no valid (non-zero) pixel")
    o3d_color, o3d_depth = o3d.geometry.Image(np.ascontiguousarray(rgb)), o3d.geometry.Image(np.ascontiguousarray(raw))
    if fmt == "nyu":
        image = o3d.geometry.RGBDImage.create_from_nyu_format(o3d_color, o3d_depth, convert_rgb_to_intensity=False)
    elif fmt == "tum":
        image = o3d.geometry.RGBDImage.create_from_tum_format(o3d_color, o3d_depth, convert_rgb_to_intensity=False)
    else:
        image = o3d.geometry.RGBDImage.create_from_color_and_depth(
            o3d_color, o3d_depth, depth_scale=float(depth_scale), depth_trunc=float(depth_trunc),
            convert_rgb_to_intensity=False)
    camera = o3d.camera.PinholeCameraIntrinsic(w, h, cam.fx, cam.fy, cam.cx, cam.cy)
    pcd = o3d.geometry.PointCloud.create_from_rgbd_image(image, camera)
    points = np.asarray(pcd.points, dtype=np.float64)
    keep = np.isfinite(points).all(axis=1) & (points[:, 2] > 0) & (points[:, 2] <= depth_trunc)
    if not keep.any():
        raise InputError(f"{depth}: no depth pixel within 0-{depth_trunc:g} m (wrong --depth-scale?)")
    colors = np.asarray(pcd.colors, dtype=np.float64)[keep] if pcd.has_colors() else None
    return Scan(points=points[keep], colors=colors, source=str(color), up_hint="-y", units_hint="m")


def _read_color(path: Path) -> np.ndarray:
    """(h, w, 3) uint8 colour image."""
    image = _read_image(path, "colour")
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], 3, axis=2)
    if image.ndim != 3 or image.shape[2] < 3:
        raise InputError(f"{path}: expected a colour image, got an array of shape {image.shape}")
    image = image[:, :, :3]
    if image.dtype != np.uint8:
        image = (image.astype(np.float64) * 255.0 / max(float(np.iinfo(image.dtype).max), 1.0)).astype(np.uint8) \
            if image.dtype.kind in "iu" else np.clip(image * 255.0, 0, 255).astype(np.uint8)
    return image


def _read_depth(path: Path, fmt: str) -> np.ndarray:
    """(h, w) uint16 depth image (raw units)."""
    image = _read_image(path, "depth")
    if image.ndim != 2:
        raise InputError(f"{path}: expected a one-channel depth image, got an array of shape {image.shape}")
    if image.dtype != np.uint16:
        if fmt == "nyu" or image.dtype.kind not in "iu":
            raise InputError(f"{path}: expected a 16-bit depth image, got {image.dtype}")
        image = image.astype(np.uint16)
    return image


def _read_image(path: Path, what: str) -> np.ndarray:
    import open3d as o3d

    if not path.is_file():
        raise InputError(f"{path}: no such {what} image")
    if path.suffix.lower() in (".ppm", ".pgm", ".pnm"):
        return _read_netpbm(path)
    if path.suffix.lower() not in (".png", ".jpg", ".jpeg"):
        raise InputError(f"{path}: unknown {what} image format {path.suffix!r} (.png .jpg .ppm .pgm)")
    image = np.asarray(o3d.io.read_image(str(path)))
    if image.size == 0:
        raise InputError(f"{path}: cannot read the {what} image (corrupt or not an image)")
    return image


def _read_netpbm(path: Path) -> np.ndarray:
    """Binary PGM (P5) / PPM (P6), 8 or 16 bits (big-endian, as the format says)."""
    data = path.read_bytes()
    match = re.match(rb"(P[56])\s+(?:#.*\s+)*(\d+)\s+(?:#.*\s+)*(\d+)\s+(?:#.*\s+)*(\d+)\s", data)
    if match is None:
        raise InputError(f"{path}: not a binary PGM/PPM image (P5/P6 header)")
    magic, w, h, maxval = match.group(1), int(match.group(2)), int(match.group(3)), int(match.group(4))
    channels, dtype = (1 if magic == b"P5" else 3), np.dtype(">u2" if maxval > 255 else "u1")
    need = w * h * channels
    body = data[match.end():]
    if len(body) < need * dtype.itemsize:
        raise InputError(f"{path}: truncated image: {len(body) // (dtype.itemsize * channels * max(w, 1))} "
                         f"of {h} rows")
    image = np.frombuffer(body, dtype, count=need).reshape((h, w, channels) if channels > 1 else (h, w))
    return image.astype(np.uint16 if maxval > 255 else np.uint8)
