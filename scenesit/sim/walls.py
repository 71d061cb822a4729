"""The room's boundary as four thin static wall boxes, fitted to floor and wall scan points.

The boundary is the smallest-area rectangle (any yaw) around the wall points (the floor
points where a scan saw no walls), taken between robust percentiles so that stray points
do not push it out. Walls stand just outside that rectangle, so the free floor inside is
the scanned one, and run from the floor to the scanned wall height.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenesit.conventions import yaw_rotation

_MIN_POINTS = 50
"""Fewer boundary points than this give no walls."""
_PERCENTILE = 0.5
"""Percent of boundary points ignored on each side as outliers."""


@dataclass(frozen=True)
class WallParams:
    """Wall fitting settings.

    Attributes:
        thickness: wall box thickness, metres.
        min_height: lowest wall height, metres (low scans still get walls a person cannot step over).
        default_height: wall height when the scan has no wall points, metres.
        yaw_step_deg: resolution of the boundary rectangle's yaw search, degrees.
    """

    thickness: float = 0.1
    min_height: float = 2.0
    default_height: float = 2.5
    yaw_step_deg: float = 0.5


@dataclass(frozen=True)
class Wall:
    """One static wall box.

    Attributes:
        center: (3,) float64, world frame, metres.
        half_size: (3,) float64, metres: half extents along the box's own x (along the wall),
            y (thickness) and z (height).
        yaw: rotation of the box about +Z, radians.
    """

    center: np.ndarray
    half_size: np.ndarray
    yaw: float


@dataclass(frozen=True)
class Boundary:
    """The room's floor rectangle.

    Attributes:
        center: (2,) float64, world frame, metres.
        half_size: (2,) float64, metres, along the rectangle's own axes.
        yaw: rotation of the rectangle about +Z, radians.
        height: wall height, metres.
    """

    center: np.ndarray
    half_size: np.ndarray
    yaw: float
    height: float


def fit_boundary(floor_points: np.ndarray, wall_points: np.ndarray,
                 params: WallParams = WallParams()) -> Boundary | None:
    """Fit the room's floor rectangle.

    Args:
        floor_points: (n, 3) float, world frame, metres.
        wall_points: (m, 3) float, world frame, metres (may be empty).
        params: fitting settings.

    Returns:
        The rectangle, or None if there are too few points to bound the room.
    """
    floor_points = np.asarray(floor_points, dtype=np.float64).reshape(-1, 3)
    wall_points = np.asarray(wall_points, dtype=np.float64).reshape(-1, 3)
    ring = wall_points if len(wall_points) >= _MIN_POINTS else floor_points
    if len(ring) < _MIN_POINTS:
        return None
    xy = ring[:: max(1, len(ring) // 20000), :2]  # a subsample bounds the room as well
    best = None
    for yaw in np.deg2rad(np.arange(0.0, 90.0, params.yaw_step_deg)):
        local = xy @ yaw_rotation(yaw)[:2, :2]  # rows: points in the rectangle's frame
        lo, hi = np.percentile(local, [_PERCENTILE, 100 - _PERCENTILE], axis=0)
        area = float(np.prod(hi - lo))
        if best is None or area < best[0]:
            best = (area, yaw, lo, hi)
    _, yaw, lo, hi = best
    center = yaw_rotation(yaw)[:2, :2] @ ((lo + hi) / 2)
    if len(wall_points) >= _MIN_POINTS:
        height = max(params.min_height, float(np.percentile(wall_points[:, 2], 100 - _PERCENTILE)))
    else:
        height = params.default_height
    return Boundary(center=center, half_size=(hi - lo) / 2, yaw=float(yaw), height=height)


def walls_from_boundary(boundary: Boundary, params: WallParams = WallParams()) -> list[Wall]:
    """Four wall boxes just outside a floor rectangle, overlapping at the corners.

    Args:
        boundary: the floor rectangle.
        params: wall thickness.

    Returns:
        Walls at +x, +y, -x, -y of the rectangle's frame, in that order.
    """
    t = params.thickness
    hx, hy = boundary.half_size
    h = boundary.height / 2
    rot = yaw_rotation(boundary.yaw)[:2, :2]
    walls = []
    for offset, half, turn in (((hx + t / 2, 0.0), (hy + t, t / 2, h), np.pi / 2),
                               ((0.0, hy + t / 2), (hx + t, t / 2, h), 0.0),
                               ((-hx - t / 2, 0.0), (hy + t, t / 2, h), np.pi / 2),
                               ((0.0, -hy - t / 2), (hx + t, t / 2, h), 0.0)):
        xy = boundary.center + rot @ np.asarray(offset)
        walls.append(Wall(center=np.array([xy[0], xy[1], h]), half_size=np.asarray(half, dtype=np.float64),
                          yaw=float(boundary.yaw + turn)))
    return walls
