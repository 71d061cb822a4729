"""Find the floor, the up axis and the units of a scan; map it to the world frame.

The floor is a large plane with (nearly) every other point on one side of it, its normal
within a few degrees of the input's likely up axis (+Z or +Y; -Y for a camera frame).
RANSAC runs on a random subset of the points whose local normal is near that axis, so a
floor that is only a few per cent of a real scan (under a table) is still found. Every draw
comes from one fixed seed and the RANSAC is our own single-threaded one (``ransac_plane``),
so a scan aligns the same way, bit for bit, whatever the thread count or machine load. The units come from the scene's
height above the floor (rooms are 2-3 m tall, furniture 0.4-2 m).
"""
from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass

import numpy as np

from scenesit.errors import InputError, NoFloorError
from scenesit.reconstruct.types import Scan, WorldScan

_log = logging.getLogger(__name__)

UNIT_SCALES = {"m": 1.0, "cm": 0.01, "mm": 0.001}
"""Metres per input unit, by unit name."""
_AXES = {"z": np.array([0.0, 0.0, 1.0]), "y": np.array([0.0, 1.0, 0.0]), "-y": np.array([0.0, -1.0, 0.0])}
_CAMERA_TILT_DEG = 50.0
"""Degrees: a camera frame's (``up_hint='-y'``) floor may be tilted this much (the camera's pitch)."""


@dataclass(frozen=True)
class GravityParams:
    """Floor search settings (lengths are fractions of the scene size: units are not known yet)."""

    sample_points: int = 30_000  # points the search looks at (a random subset)
    threshold_frac: float = 0.004  # RANSAC inlier distance, fraction of the robust bbox diagonal
    normal_cone_deg: float = 35.0  # points whose normal is within this of an axis feed its RANSAC
    max_tilt_deg: float = 25.0  # a floor's normal is within this of the up axis
    planes_per_axis: int = 6  # RANSAC planes tried per axis
    min_floor_fraction: float = 0.005  # floor inliers, fraction of the sampled points
    max_below_fraction: float = 0.02  # sampled points allowed below the floor (noise, reflections)
    min_floor_span_frac: float = 0.5  # floor inliers span this fraction of the scene's width
    typical_height: float = 2.2  # metres: height of a typical scene above its floor, for the units
    ransac_iterations: int = 400  # plane hypotheses per RANSAC plane


@dataclass
class _Floor:
    normal: np.ndarray  # (3,) unit, input frame, pointing to the side the scene is on
    offset: float  # plane: normal . p + offset = 0, input units
    inliers: int
    score: float


def to_world(scan: Scan, *, up: str | None = None, units: str | None = None,
             params: GravityParams = GravityParams()) -> WorldScan:
    """Align a scan to the world frame: metres, +Z up, the floor at z = 0.

    The rotation is the smallest one that takes the floor normal to +Z (a Y-up input turns
    about X: input +Y -> world +Z, input +Z -> world -Y); there is no horizontal shift.

    Args:
        scan: points in the input frame and units.
        up: the input's up axis: None or 'auto' (search +Z and +Y), 'z' or 'y'.
        units: the input's length unit: None or 'auto' (from the scene height), 'm', 'cm', 'mm'.
        params: search settings.

    Returns:
        The scan in the world frame, with ``input_to_world`` (4, 4) affine (scale included).

    Raises:
        InputError: ``up`` or ``units`` is not one of the accepted names.
        NoFloorError: no plane qualifies as a floor (a lone object, a random blob).
    """
    up = _choice(up, ("auto", "z", "y"), "up")
    units = _choice(units, ("auto", *UNIT_SCALES), "units")
    if units == "auto" and scan.units_hint in UNIT_SCALES:
        units = scan.units_hint
    axes = (up,) if up != "auto" else ("z", "y")
    if up == "auto" and scan.up_hint == "-y":  # a camera frame: up is -Y, pitched by the camera
        axes = ("-y",)
        params = dataclasses.replace(params, max_tilt_deg=max(params.max_tilt_deg, _CAMERA_TILT_DEG),
                                     normal_cone_deg=max(params.normal_cone_deg, _CAMERA_TILT_DEG + 10.0))
    rng = np.random.default_rng(0)  # fixed: the same scan always aligns the same way
    pts = _search_points(scan, params.sample_points, rng)
    if len(pts) < 50:
        raise NoFloorError(f"{scan.source}: {len(pts)} points are too few to find a floor")
    lo, hi = np.percentile(pts, [1, 99], axis=0)
    threshold = params.threshold_frac * float(np.linalg.norm(hi - lo))
    if threshold <= 0:
        raise NoFloorError(f"{scan.source}: the points are all at one place; no floor")
    floor = _find_floor(pts, threshold, axes, rng, params)
    if floor is None:
        raise NoFloorError(f"{scan.source}: no floor found (no large plane with the scene above it"
                           f"{'' if up == 'auto' else f' and normal near +{up.upper()}'}); try --up z or --up y")
    heights = pts @ floor.normal + floor.offset
    height = float(np.percentile(heights, 99.5))
    scale = UNIT_SCALES[units] if units != "auto" else _guess_scale(height, params.typical_height)
    if not _PLAUSIBLE_HEIGHT[0] <= height * scale <= _PLAUSIBLE_HEIGHT[1]:
        guess = _guess_scale(height, params.typical_height)
        name = next(k for k, v in UNIT_SCALES.items() if v == guess)
        raise InputError(f"{scan.source}: the scene would stand {height * scale:.4g} m above its floor in "
                         f"{units}: wrong units? (its height suggests --units {name})")
    rotation = _rotation_to_z(floor.normal)
    transform = np.eye(4)
    transform[:3, :3] = scale * rotation
    transform[2, 3] = scale * floor.offset  # z_world = scale * (normal . p + offset)
    _log.info("%s: up %s, %.4g m per unit, floor %.1f%% of points", scan.source,
              np.round(floor.normal, 3), scale, 100 * floor.inliers / len(pts))
    return WorldScan(
        points=scan.points @ transform[:3, :3].T + transform[:3, 3],
        colors=scan.colors,
        normals=None if scan.normals is None else scan.normals @ rotation.T,
        faces=scan.faces, input_to_world=transform, up_input=floor.normal.copy(), scale=scale,
        floor_inlier_fraction=floor.inliers / len(pts), source=scan.source)


def _search_points(scan: Scan, n: int, rng: np.random.Generator) -> np.ndarray:
    """(<= n, 3) points to search: a random subset, or area-uniform samples of a mesh.

    A mesh's vertices say little about its area (a floor may be two triangles), so planes
    are found on points sampled over its surface.
    """
    if scan.faces is not None and len(scan.faces):
        import trimesh

        mesh = trimesh.Trimesh(scan.points, scan.faces, process=False)
        if mesh.area > 0:
            return np.asarray(trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 30)))[0])
    if len(scan.points) > n:
        return scan.points[rng.choice(len(scan.points), n, replace=False)]
    return scan.points


def _choice(value: str | None, allowed: tuple[str, ...], name: str) -> str:
    value = "auto" if value is None else str(value).lower()
    if value not in allowed:
        raise InputError(f"--{name} should be one of {', '.join(allowed)}: got {value!r}")
    return value


def _find_floor(pts: np.ndarray, threshold: float, axes: tuple[str, ...], rng: np.random.Generator,
                params: GravityParams) -> _Floor | None:
    """Best floor over the candidate axes (+ then - sign), or None."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
    normals = np.asarray(pcd.normals)
    cos_tilt = np.cos(np.radians(params.max_tilt_deg))
    facing: dict[float, list[_Floor]] = {1.0: [], -1.0: []}
    for name in axes:
        axis = _AXES[name]
        near = np.abs(normals @ axis) > np.cos(np.radians(params.normal_cone_deg))
        for floor in _planes(pts, near, threshold, rng, params):
            for sign in facing:
                if floor.normal @ (sign * axis) > cos_tilt:
                    facing[sign].append(floor)
    # a Y-down (camera) or Z-down frame only when no floor faces +Y or +Z (auto only: a
    # user's --up means its + direction)
    floors = facing[1.0] or (facing[-1.0] if len(axes) > 1 else [])
    return max(floors, key=lambda f: f.score) if floors else None


def _planes(pts: np.ndarray, subset: np.ndarray, threshold: float, rng: np.random.Generator,
            params: GravityParams) -> list[_Floor]:
    """Sequential RANSAC planes in ``pts[subset]`` that pass the floor tests on all of ``pts``."""
    min_inliers = max(30, int(params.min_floor_fraction * len(pts)))
    remaining = np.flatnonzero(subset)
    found: list[_Floor] = []
    for _ in range(params.planes_per_axis):
        if len(remaining) < min_inliers:
            break
        model, idx = ransac_plane(pts[remaining], threshold, rng, iterations=params.ransac_iterations)
        if len(idx) < min_inliers:
            break
        remaining = np.delete(remaining, idx)
        floor = _floor_from_plane(pts, np.asarray(model, dtype=np.float64), threshold, params)
        if floor is not None and floor.inliers >= min_inliers:
            found.append(floor)
    return found


def ransac_plane(points: np.ndarray, threshold: float, rng: np.random.Generator, *,
                 iterations: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """The plane through three of ``points`` with the most inliers: seeded, single-threaded.

    Deterministic by construction (the same points and ``rng`` state give the same plane on
    any machine, thread count or load), unlike Open3D's ``segment_plane``, whose parallel
    hypotheses race for the best model. Ties go to the first hypothesis drawn.

    Args:
        points: (n, 3) float64, any frame and units.
        threshold: inlier distance, the units of ``points``.
        rng: draws the (iterations, 3) point triples.
        iterations: plane hypotheses.

    Returns:
        (4,) float64 plane ``a x + b y + c z + d = 0`` with unit (a, b, c), and the (k,) int64
        indices of its inliers; ((0, 0, 1, 0), empty) when no triple spans a plane.
    """
    n = len(points)
    if n < 3:
        return np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0, dtype=np.int64)
    tri = rng.integers(0, n, size=(iterations, 3))
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    normals = np.cross(b - a, c - a)
    length = np.linalg.norm(normals, axis=1)
    ok = length > 1e-12 * max(float(np.abs(points).max()), 1.0) ** 2
    if not ok.any():
        return np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0, dtype=np.int64)
    normals = normals[ok] / length[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, a[ok])
    counts = np.zeros(len(normals), dtype=np.int64)
    for start in range(0, n, 8192):  # bounded memory: (8192, iterations) distances at a time
        block = points[start:start + 8192]
        counts += (np.abs(block @ normals.T + offsets) < threshold).sum(axis=0)
    best = int(np.argmax(counts))
    model = np.append(normals[best], offsets[best])
    return model, np.flatnonzero(np.abs(points @ model[:3] + model[3]) < threshold)


def _floor_from_plane(pts: np.ndarray, model: np.ndarray, threshold: float,
                      params: GravityParams) -> _Floor | None:
    """Refit a RANSAC plane to its inliers, orient it toward the scene; None unless floor-like."""
    normal, offset = model[:3] / np.linalg.norm(model[:3]), model[3] / np.linalg.norm(model[:3])
    for band in (threshold, threshold / 3):  # least-squares refit: RANSAC's 3-point normal is a
        # degree or so off; the tighter second pass drops the feet of walls and furniture
        on = np.abs(pts @ normal + offset) < band
        if on.sum() < 3:
            return None
        centre = pts[on].mean(axis=0)
        fit = np.linalg.svd(pts[on] - centre, full_matrices=False)[2][2]
        normal = fit if fit @ normal > 0 else -fit
        offset = -float(normal @ centre)
    dist = pts @ normal + offset
    if (dist < -threshold).sum() > (dist > threshold).sum():  # face the side the scene is on
        normal, offset, dist = -normal, -offset, -dist
    if np.mean(dist < -3 * threshold) > params.max_below_fraction:
        return None
    on = np.abs(dist) < threshold
    # a floor spreads across the scene: the tangent cap of a lone ball or blob does not
    basis = np.linalg.svd(np.eye(3) - np.outer(normal, normal))[0][:, :2]
    span = np.ptp(pts[on] @ basis, axis=0).max()
    width = np.ptp(pts @ basis, axis=0).max()
    if span < params.min_floor_span_frac * width:
        return None
    height = float(np.percentile(dist, 99.5))
    # floors are wider than the scene is tall; a wall taken for a floor is not (the room's depth)
    score = on.mean() * width / max(height, 1e-12)
    return _Floor(normal=normal, offset=offset, inliers=int(on.sum()), score=score)


_PLAUSIBLE_HEIGHT = (0.2, 12.0)
"""Metres: a scene lower or taller than this above its floor is in the wrong units."""


def _guess_scale(height: float, typical: float) -> float:
    """Metres per unit that makes the scene's height closest (in ratio) to a typical one."""
    return min(UNIT_SCALES.values(), key=lambda s: abs(np.log(max(height * s, 1e-12) / typical)))


def _rotation_to_z(normal: np.ndarray) -> np.ndarray:
    """(3, 3) float64: the smallest rotation taking unit ``normal`` to +Z."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(normal, z)
    s, c = np.linalg.norm(axis), float(normal @ z)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * kx @ kx
