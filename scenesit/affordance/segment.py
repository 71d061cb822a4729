"""Split a world-frame scan into floor, structure (walls, ceiling) and furniture instances.

Floor: points below a thin band above z = 0 (the band grows with the floor's noise).
Walls and ceiling: large vertical planes found by RANSAC on a voxel-downsampled cloud (and
a dense wide layer above head height); only points within a few centimetres of such a plane, inside its
extent, are removed, so a sofa standing against a wall keeps its front and seat. An interior wall is
seen from both sides: each of its faces is a plane of its own.
Furniture: 3-D connected components of a voxel occupancy grid of what is left (furniture
stands on the floor and is separated from its neighbours by air); small fragments (leg
tips, sparse edges) are attached to the nearest instance, and so are parts that do not
reach the floor (a backrest on thin posts, cut off by occlusion). What is left is a piece seen
so sparsely (far from the scan path) that it fell apart on the grid: its points join an
instance within a coarse voxel of them, or are clustered again on the coarse grid (and such an
instance is split on it too). Each instance is then split into the touching objects it is made
of (``split.py``).

Such a coarse-grid instance must reach the floor and be at least ``sparse_min_depth`` deep: a
wall's remnant (a thin slab along a wall that the structure removal missed) is not furniture.

Failure cases: a piece seen by fewer than ``min_points`` points (a bar stool the scan path
never faces) is dropped as noise; a sparsely seen piece that does not reach the floor (a wall
shelf) or is thinner than ``sparse_min_depth`` is dropped too; two sparsely seen pieces closer than the coarse voxel
(8-10 cm) become one instance until the split parts them.

Everything is in the world frame (metres, +Z up, floor z = 0).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from scenesit.affordance.split import SplitParams, split_instance
from scenesit.affordance.surfaces import ObjectAnalysis, Occupancy, SurfaceParams, analyze_object

_MAX_GRID_VOXELS = 40_000_000  # a larger clustering grid means stray far-away points: coarsen


@dataclass(frozen=True)
class SegmentParams:
    """Segmentation thresholds (lengths in metres)."""

    floor_band: float = 0.02  # points below this height are floor (at least)
    floor_band_max: float = 0.05  # the band never grows beyond this, whatever the noise
    plane_voxel: float = 0.05  # downsampling voxel for plane finding
    plane_dist: float = 0.03  # RANSAC inlier distance, and the widest structure band around a wall
    min_band: float = 0.012  # the narrowest one (the band is 3 sigma of the wall's noise)
    max_planes: int = 12  # planes tried (walls and furniture faces alike)
    min_plane_voxels: int = 150  # a plane with fewer downsampled inliers ends the search
    wall_min_length: float = 1.0  # a wall is at least this long ...
    wall_min_height: float = 1.2  # ... and this tall
    wall_min_coverage: float = 0.3  # fraction of its (length x height) extent holding points
    wall_max_behind: float = 0.03  # fraction of the other points allowed on its far side
    ceiling_min_z: float = 1.8  # a ceiling is a horizontal plane above this
    structure_z: float = 2.1  # everything above this is structure (ceilings, upper walls, tall cabinets)
    patch_voxel: float = 0.05  # downsampling voxel of the local wall-patch search
    patch_normal_deg: float = 20.0  # points of a wall patch have normals this close to its plane's ...
    patch_offset: float = 0.03  # ... and lie this close to the plane
    patch_min_height: float = 1.2  # a local wall patch spans at least this much height ...
    patch_top: float = 2.05  # ... and reaches this high (higher than seats and shelves) ...
    patch_min_length: float = 0.4  # ... and is this long;
    patch_long: float = 1.3  # or it is this long (longer than a shelf), ...
    patch_long_height: float = 0.9  # ... spans this much height ...
    patch_long_top: float = 1.5  # ... and reaches this high (higher than a sofa's back)
    max_patch_planes: int = 80  # planes voted for in the local wall-patch search
    voxel: float = 0.04  # clustering voxel (smallest)
    max_voxel: float = 0.05  # largest one, for sparse scans (pieces stand 10 cm apart)
    voxel_per_spacing: float = 2.0  # voxel = this x the median point spacing, within limits
    attach_voxels: int = 3  # fragments within this many voxels join the nearest instance
    min_points: int = 80  # smaller instances (after attaching) are dropped as noise ...
    sparse_voxel_factor: float = 2.0  # ... unless they make one on a grid this much coarser (sparsely seen pieces)
    sparse_min_depth: float = 0.1  # ... that reaches the floor and is this deep (not a wall's remnant)
    floating_z: float = 0.15  # an instance whose lowest point is higher than this floats ...
    floating_top: float = 1.35  # ... (unless it reaches above this, as wall remnants do) ...
    float_gap: float = 0.07  # ... and joins an instance with points this close ...
    stack_gap: float = 0.35  # ... or one below it, this close under it, ...
    stack_overlap: float = 0.5  # ... whose footprint and its own overlap by this much of the smaller
    stack_overlap_z: float = 0.05  # ... and whose top reaches at most this far into it
    normal_knn: int = 20  # neighbours for normal estimation when the scan has none ...
    normal_voxel: float = 0.015  # ... on one point per voxel of this edge (metres)
    surface: SurfaceParams = field(default_factory=SurfaceParams)


@dataclass
class ObjectSegment:
    """One furniture instance of a scan.

    Attributes:
        id: object id (also the seats' ``object_id``).
        kind: chair, stool, sofa, bench, table, shelf or other.
        point_indices: (k,) int64, indices into the points of the scan that was segmented
            (``Detection.world.points``).
        bbox_min, bbox_max: (3,) float64, world frame, metres: axis-aligned bounds.
    """

    id: int
    kind: str
    point_indices: np.ndarray
    bbox_min: np.ndarray
    bbox_max: np.ndarray

    @classmethod
    def of_points(cls, object_id: int, kind: str, idx: np.ndarray, points: np.ndarray) -> ObjectSegment:
        """The object made of the points ``idx`` (k,) of ``points`` (n, 3), with its bounds."""
        own = points[idx]
        return cls(id=object_id, kind=kind, point_indices=np.asarray(idx, dtype=np.int64),
                   bbox_min=own.min(axis=0), bbox_max=own.max(axis=0))


@dataclass
class _Segmentation:
    segments: list[ObjectSegment]
    analyses: list[ObjectAnalysis]
    floor_idx: np.ndarray
    wall_idx: np.ndarray


def segment_objects(world, params: SegmentParams = SegmentParams()
                    ) -> tuple[list[ObjectSegment], np.ndarray, np.ndarray]:
    """Segment the furniture standing on the floor into instances.

    Args:
        world: a ``WorldScan`` (``points`` (n, 3) float64 world frame, metres; ``normals``
            (n, 3) or None). Meshes should be surface-sampled first (``detect`` does it).
        params: thresholds.

    Returns:
        (segments, floor_idx, wall_idx): the instances, with their kinds; (k,) int64 indices
        of the floor points; (k,) int64 indices of walls, ceiling and other structure.
    """
    seg = segment_and_analyze(world, params)
    return seg.segments, seg.floor_idx, seg.wall_idx


def segment_and_analyze(world, params: SegmentParams = SegmentParams()) -> _Segmentation:
    """``segment_objects`` plus each instance's surface analysis (used by ``detect``)."""
    points = np.ascontiguousarray(world.points, dtype=np.float64).reshape(-1, 3)
    floor = points[:, 2] < _floor_band(points, params)
    normals = _normals(world, points, np.flatnonzero(~floor), params)
    wall = np.zeros(len(points), dtype=bool)
    wall[~floor] = _structure_mask(points[~floor], params) | _wall_patches(points[~floor], normals[~floor], params)
    wall |= ~floor & (points[:, 2] > params.structure_z)
    rest = np.flatnonzero(~floor & ~wall)
    labels, occupancy, sparse = _cluster(points[rest], params)
    labels = _merge_floating(points[rest], labels, params)
    labels = _split_touching(points[rest], normals[rest], labels, occupancy.voxel, sparse, params)
    segments, analyses = [], []
    order = _instance_order(points[rest], labels)
    for new_id, lab in enumerate(order):
        idx = rest[labels == lab]
        analysis = analyze_object(points[idx], normals[idx], occupancy, params.surface)
        segments.append(ObjectSegment.of_points(new_id, analysis.kind, idx, points))
        analyses.append(analysis)
    return _Segmentation(segments, analyses, np.flatnonzero(floor).astype(np.int64),
                         np.flatnonzero(wall).astype(np.int64))


def _floor_band(points: np.ndarray, p: SegmentParams) -> float:
    """Height below which points are floor: 3 sigma of the floor's noise, within limits."""
    near = points[np.abs(points[:, 2]) < p.floor_band_max, 2]
    if len(near) < 100:
        return p.floor_band
    sigma = 1.4826 * float(np.median(np.abs(near - np.median(near))))
    return float(np.clip(3.0 * sigma, p.floor_band, p.floor_band_max))


def _structure_mask(points: np.ndarray, p: SegmentParams) -> np.ndarray:
    """(n,) bool: points on walls (large vertical planes) or the ceiling."""
    mask = np.zeros(len(points), dtype=bool)
    if len(points) < p.min_plane_voxels:
        return mask
    pool = points[_first_per_voxel(points, p.plane_voxel)]
    rng = np.random.default_rng(0)  # RANSAC draws: fixed, so a scan always segments the same way
    for _ in range(p.max_planes):
        if len(pool) < p.min_plane_voxels:
            break
        normal, offset, inliers = _vertical_plane(pool, rng, p)
        if len(inliers) < p.min_plane_voxels:
            break
        if _is_wall(pool, inliers, normal, offset, p):
            mask |= _plane_band(points, pool[inliers], normal, offset, p)
        pool = np.delete(pool, inliers, axis=0)
    return mask | _ceiling_mask(points, p)


def _wall_patches(points: np.ndarray, normals: np.ndarray, p: SegmentParams) -> np.ndarray:
    """(n,) bool: points on local wall patches (pieces of wall between doorways, in alcoves).

    Sequential Hough voting on a downsampled cloud of the points with horizontal normals:
    the most voted vertical plane (normal azimuth, offset) is refitted to its inliers
    (normals within ``patch_normal_deg``, within ``patch_offset`` of it), its inliers are
    split into patches connected on the plane, and the inliers leave the pool; repeated
    while a plane has enough votes. A patch tall enough and reaching above any seat or
    shelf is structure; the points within its noise band, inside its extent, are removed.
    Unlike the room-bounding planes of ``_structure_mask``, a patch may have the room on
    both sides (a multi-room scan), and there may be any number of them.
    """
    mask = np.zeros(len(points), dtype=bool)
    norm = np.linalg.norm(normals, axis=1)
    vertical = np.flatnonzero((np.abs(normals[:, 2]) < 0.3 * np.maximum(norm, 1e-9)) & (norm > 0.5))
    if len(vertical) < p.min_plane_voxels:
        return mask
    pool_idx = vertical[np.sort(_first_per_voxel(points[vertical], p.patch_voxel))]
    pool = points[pool_idx]
    n2 = normals[pool_idx, :2] / np.linalg.norm(normals[pool_idx, :2], axis=1, keepdims=True)
    theta = np.mod(np.arctan2(n2[:, 1], n2[:, 0]), np.pi)  # a plane's normal azimuth, sign free
    tol = np.radians(p.patch_normal_deg)
    for _ in range(p.max_patch_planes):
        if len(pool) < 40:
            break
        normal, offset = _hough_plane(pool[:, :2], theta, p)
        normal, offset, inl = _refit_face(pool[:, :2], theta, normal, offset, tol, p)
        if len(inl) < 40:
            break
        for member in _plane_patches(pool[inl], normal, p):
            mask |= _near_plane(points, member, normal, offset, p)
        keep = np.ones(len(pool), dtype=bool)
        keep[inl] = False
        pool, theta = pool[keep], theta[keep]
    return mask


def _refit_face(xy: np.ndarray, theta: np.ndarray, normal: np.ndarray, offset: float, tol: float,
                p: SegmentParams) -> tuple[np.ndarray, float, np.ndarray]:
    """Refit a voted vertical plane to one face of a wall, narrowing its band.

    Each round takes the points whose normal azimuths (``theta`` (k,), radians, sign free) lie
    within ``tol`` of the plane's and whose xy ((k, 2), metres) lie within the band of it; the
    plane's azimuth becomes their normals' mean and its offset the densest 2 cm of their
    distances. An interior wall is seen from both sides, its two faces a wall's thickness
    apart: a line fitted through the points of both (a least-squares fit) runs slanted across
    the wall when the faces were seen over different stretches, and so would remove neither
    whole; the normals and the densest offset keep to one face.

    Returns:
        normal (3,) unit horizontal, offset (the plane is ``x . normal + offset = 0``), and (m,)
        int64 indices of the inliers within the last band (``patch_offset``).
    """
    inl = np.zeros(0, dtype=np.int64)
    for band in (3.0 * p.patch_offset, 1.5 * p.patch_offset, p.patch_offset):
        az = np.arctan2(normal[1], normal[0])
        dang = np.mod(theta - az + np.pi / 2, np.pi) - np.pi / 2  # signed, in [-pi/2, pi/2)
        inl = np.flatnonzero((np.abs(dang) < tol) & (np.abs(xy @ normal[:2] + offset) < band))
        if len(inl) < 40:
            break
        az += float(np.mean(dang[inl]))
        normal = np.array([np.cos(az), np.sin(az), 0.0])
        d = xy[inl] @ normal[:2]
        d_sorted = np.sort(d)
        ends = np.searchsorted(d_sorted, d_sorted + 0.02)  # per point: how many lie within 2 cm beyond it
        i = int(np.argmax(ends - np.arange(len(d_sorted))))
        offset = -float(np.median(d_sorted[i:ends[i]]))
    return normal, offset, inl


def _first_per_voxel(points: np.ndarray, voxel: float) -> np.ndarray:
    """(k,) int64 indices of the first point of each occupied voxel, in voxel order (x, y, z).

    The same order as ``np.unique(keys, axis=0)`` gives, on a linear voxel index (much faster).
    """
    keys = np.floor(points / voxel).astype(np.int64)
    keys -= keys.min(axis=0)
    _, first = np.unique(np.ravel_multi_index(keys.T, keys.max(axis=0) + 1), return_index=True)
    return first


def _hough_plane(xy: np.ndarray, theta: np.ndarray, p: SegmentParams) -> tuple[np.ndarray, float]:
    """The most voted vertical plane of points with normal azimuths ``theta`` (radians, [0, pi)).

    Returns:
        normal (3,) unit horizontal and offset (the plane is ``x . normal + offset = 0``).
    """
    n_theta = int(round(180.0 / 2.0))
    t_bin = np.minimum((theta / np.pi * n_theta).astype(np.int64), n_theta - 1)
    centers = (np.arange(n_theta) + 0.5) * np.pi / n_theta
    d = xy[:, 0] * np.cos(centers[t_bin]) + xy[:, 1] * np.sin(centers[t_bin])
    d_lo = float(d.min())
    d_bin = ((d - d_lo) / (2.0 * p.patch_offset)).astype(np.int64)
    hist = np.zeros((n_theta, int(d_bin.max()) + 1))
    np.add.at(hist, (t_bin, d_bin), 1.0)
    # Neighbouring azimuth bins wrap around (0 and 180 degrees are the same plane, offset negated:
    # close enough to ignore for a vote).
    smooth = ndimage.uniform_filter(hist, size=(3, 3), mode=("wrap", "constant"))
    ti, di = np.unravel_index(int(np.argmax(smooth)), hist.shape)
    normal = np.array([np.cos(centers[ti]), np.sin(centers[ti]), 0.0])
    return normal, float(-(d_lo + (di + 0.5) * 2.0 * p.patch_offset))


def _plane_patches(member: np.ndarray, normal: np.ndarray, p: SegmentParams) -> list[np.ndarray]:
    """The wall patches among a plane's inliers: parts connected on the plane, tall, high and long enough."""
    loc = member @ _plane_axes(normal).T
    lo = loc.min(axis=0)
    ij = np.floor((loc - lo) / p.patch_voxel).astype(np.int64)
    img = np.zeros(ij.max(axis=0) + 1, dtype=bool)
    img[ij[:, 0], ij[:, 1]] = True
    closed = ndimage.binary_closing(np.pad(img, 2), structure=np.ones((3, 3)), iterations=2)[2:-2, 2:-2] | img
    labels, n = ndimage.label(closed, structure=np.ones((3, 3)))
    point_label = labels[ij[:, 0], ij[:, 1]]
    out = []
    for k in range(1, n + 1):
        part = point_label == k
        if np.count_nonzero(part) < 20:
            continue
        (l_lo, z_lo), (l_hi, z_hi) = np.percentile(loc[part], [1, 99], axis=0)
        length = l_hi - l_lo
        tall = z_hi - z_lo >= p.patch_min_height and z_hi >= p.patch_top and length >= p.patch_min_length
        long = length >= p.patch_long and z_hi - z_lo >= p.patch_long_height and z_hi >= p.patch_long_top
        if tall or long:
            out.append(member[part])
    return out


def _near_plane(points: np.ndarray, inliers: np.ndarray, normal: np.ndarray, offset: float,
                p: SegmentParams) -> np.ndarray:
    """(n,) bool: points within the plane's noise band (3 sigma of its inliers), inside their extent."""
    resid = inliers @ normal + offset
    sigma = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
    band = float(np.clip(3.0 * sigma, p.min_band, p.plane_dist))
    near = np.flatnonzero(np.abs(points @ normal + offset) < band)
    axes = _plane_axes(normal)
    loc_in = inliers @ axes.T
    lo, hi = loc_in.min(axis=0) - p.patch_voxel, loc_in.max(axis=0) + p.patch_voxel
    loc = points[near] @ axes.T
    out = np.zeros(len(points), dtype=bool)
    out[near[np.all((loc >= lo) & (loc <= hi), axis=1)]] = True
    return out


def _split_touching(points: np.ndarray, normals: np.ndarray, labels: np.ndarray, voxel: float,
                    sparse: set[int], p: SegmentParams) -> np.ndarray:
    """Split each instance made of touching objects (``split.split_instance``); new labels (n,).

    An instance found on the coarse clustering grid (``sparse``: seen sparsely) is split on a
    grid as coarse, so that its seat, seen as scattered points, still makes one seed.
    """
    out = labels.copy()
    next_label = int(labels.max()) + 1 if len(labels) else 0
    fine = max(voxel, SplitParams().voxel)
    for lab in [int(v) for v in np.unique(labels) if v >= 0]:
        idx = np.flatnonzero(labels == lab)
        params = SplitParams(voxel=p.sparse_voxel_factor * fine if lab in sparse else fine)
        sub = split_instance(points[idx], normals[idx], params)
        for k in range(1, int(sub.max()) + 1 if len(sub) else 0):
            out[idx[sub == k]] = next_label
            next_label += 1
    return out


def _vertical_plane(pool: np.ndarray, rng: np.random.Generator, p: SegmentParams,
                    n_hypotheses: int = 400) -> tuple[np.ndarray, float, np.ndarray]:
    """Best vertical plane through the pool (RANSAC on xy lines, then a least-squares refit).

    Returns:
        normal (3,) unit horizontal, offset (the plane is ``x . normal + offset = 0``), and
        (k,) int64 inlier indices into ``pool``.
    """
    xy = pool[:, :2]
    pairs = rng.integers(0, len(xy), size=(n_hypotheses, 2))
    d = xy[pairs[:, 1]] - xy[pairs[:, 0]]
    length = np.linalg.norm(d, axis=1)
    ok = length > 0.3  # short baselines give poorly defined lines
    if not np.any(ok):
        return np.array([1.0, 0.0, 0.0]), 0.0, np.zeros(0, dtype=np.int64)
    n2 = np.column_stack([-d[ok, 1], d[ok, 0]]) / length[ok, None]
    off = -np.sum(n2 * xy[pairs[ok, 0]], axis=1)
    best, best_count = 0, -1
    for start in range(0, len(n2), 64):  # chunks keep the distance matrix small
        counts = np.count_nonzero(np.abs(xy @ n2[start:start + 64].T + off[start:start + 64]) < p.plane_dist,
                                  axis=0)
        i = int(np.argmax(counts))
        if counts[i] > best_count:
            best, best_count = start + i, int(counts[i])
    inliers = np.flatnonzero(np.abs(xy @ n2[best] + off[best]) < p.plane_dist)
    # Refit: the line through the inliers' centroid along their main direction.
    mean = xy[inliers].mean(axis=0)
    _, _, vt = np.linalg.svd(xy[inliers] - mean, full_matrices=False)
    n_fit = np.array([-vt[0, 1], vt[0, 0]])
    inliers = np.flatnonzero(np.abs((xy - mean) @ n_fit) < p.plane_dist)
    return np.array([n_fit[0], n_fit[1], 0.0]), float(-n_fit @ mean), inliers


def _plane_axes(normal: np.ndarray) -> np.ndarray:
    """(2, 3): horizontal and vertical unit axes spanning a vertical plane."""
    along = np.cross([0.0, 0.0, 1.0], normal)
    along /= np.linalg.norm(along)
    return np.array([along, [0.0, 0.0, 1.0]])


def _is_wall(pool: np.ndarray, inliers: np.ndarray, normal: np.ndarray, offset: float,
             p: SegmentParams) -> bool:
    """Whether a vertical plane is a wall: long, tall, densely covered, and a boundary.

    A plane through several pieces of furniture can be long and tall too; but its inliers
    cover little of its extent, and it has points on both sides. A wall has the room on one
    side only.
    """
    loc = pool[inliers] @ _plane_axes(normal).T
    lo, hi = np.percentile(loc, [1, 99], axis=0)
    ext = hi - lo
    if ext[0] < p.wall_min_length or ext[1] < p.wall_min_height:
        return False
    cells = np.unique(np.floor((loc - lo) / p.plane_voxel).astype(np.int64), axis=0)
    coverage = len(cells) / max(1.0, np.prod(np.ceil(ext / p.plane_voxel) + 1))
    side = pool @ normal + offset
    far = np.abs(side) > p.plane_dist + p.plane_voxel
    minority = min(np.count_nonzero(far & (side > 0)), np.count_nonzero(far & (side < 0)))
    return bool(coverage >= p.wall_min_coverage and minority <= p.wall_max_behind * np.count_nonzero(far))


def _plane_band(points: np.ndarray, inliers: np.ndarray, normal: np.ndarray, offset: float,
                p: SegmentParams) -> np.ndarray:
    """(n,) bool: points near the plane or behind it, within the inliers' extent on it."""
    # The band follows the wall's own noise (3 sigma), so furniture a few cm in front stays.
    resid = inliers @ normal + offset
    sigma = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
    band = float(np.clip(3.0 * sigma, p.min_band, p.plane_dist))
    signed = points @ normal + offset
    # Everything beyond the band on the wall's far side (the outside: few points) goes too:
    # noise behind a wall would otherwise bridge furniture standing close to it.
    if np.count_nonzero(signed > band) < np.count_nonzero(signed < -band):
        near = signed > -band
    else:
        near = signed < band
    axes = _plane_axes(normal)
    loc_in = inliers @ axes.T
    lo, hi = loc_in.min(axis=0) - p.plane_voxel, loc_in.max(axis=0) + p.plane_voxel
    loc = points[near] @ axes.T
    inside = np.all((loc >= lo) & (loc <= hi), axis=1)
    out = np.zeros(len(points), dtype=bool)
    out[np.flatnonzero(near)[inside]] = True
    return out


def _ceiling_mask(points: np.ndarray, p: SegmentParams) -> np.ndarray:
    """(n,) bool: points on (or above) a wide horizontal layer above ``ceiling_min_z``."""
    high = points[:, 2] > p.ceiling_min_z
    if np.count_nonzero(high) < p.min_plane_voxels:
        return np.zeros(len(points), dtype=bool)
    z = points[high, 2]
    edges = np.arange(p.ceiling_min_z, z.max() + 2 * p.plane_dist, p.plane_dist)
    counts = np.histogram(z, edges)[0]
    for i in np.argsort(-counts):  # densest layer first
        layer = points[high][(z >= edges[i] - p.plane_dist) & (z < edges[i + 1] + p.plane_dist)]
        ext = np.percentile(layer[:, :2], 99, axis=0) - np.percentile(layer[:, :2], 1, axis=0)
        if len(layer) >= p.min_plane_voxels and ext.min() >= p.wall_min_length:
            return points[:, 2] > edges[i] - p.plane_dist
        break
    return np.zeros(len(points), dtype=bool)


def _cluster(points: np.ndarray, p: SegmentParams) -> tuple[np.ndarray, Occupancy, set[int]]:
    """Instance label per point ((n,) int64, -1 for noise), the occupancy grid, and the labels
    of the instances found on the coarse grid (below).

    Components of the occupancy grid (26-connected) of at least ``min_points`` points are
    instances. A piece far from the scan path is seen so sparsely that its points fall into
    many small components, each dropped as noise. Left-over points within the coarse voxel
    (``sparse_voxel_factor`` times the grid's) of an instance join it (the sparsely seen parts
    of a piece seen densely elsewhere); the rest are clustered again on that coarse grid, and
    its components of at least ``min_points`` points are instances too (pieces seen densely
    are already taken, so the coarse grid does not merge them).
    """
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64), Occupancy(np.zeros(3), p.voxel, np.zeros((1, 1, 1), bool)), set()
    lo, hi = np.percentile(points, [0.01, 99.99], axis=0)
    voxel = _cluster_voxel(points, p)
    while np.prod(np.ceil((hi - lo) / voxel) + 1) > _MAX_GRID_VOXELS:
        voxel *= 1.5
    labels, grid, origin = _components(points, lo, hi, voxel, p)
    rest = np.flatnonzero(labels < 0)
    sparse: set[int] = set()
    coarse_voxel = p.sparse_voxel_factor * voxel
    taken = np.flatnonzero(labels >= 0)
    if len(rest) and len(taken):
        # Left-over points beside an instance (its sparsely seen parts) are more of it.
        from scipy.spatial import cKDTree

        dist, near = cKDTree(points[taken]).query(points[rest], k=1, distance_upper_bound=coarse_voxel)
        close = np.isfinite(dist)
        labels[rest[close]] = labels[taken[near[close]]]
        rest = rest[~close]
    if len(rest) >= p.min_points:
        coarse, _, _ = _components(points[rest], lo, hi, coarse_voxel, p)
        for k in np.unique(coarse[coarse >= 0]):
            if not _like_furniture(points[rest[coarse == k]], p):
                coarse[coarse == k] = -1
        found = coarse >= 0
        labels[rest[found]] = coarse[found] + labels.max() + 1
        sparse = {int(v) for v in np.unique(labels[rest[found]])}
    return labels, Occupancy(origin=origin, voxel=voxel, grid=grid), sparse


def _like_furniture(points: np.ndarray, p: SegmentParams) -> bool:
    """Whether a sparsely seen cluster (k, 3) can be a piece of furniture: it reaches down to the
    floor and is at least ``sparse_min_depth`` deep across its narrower horizontal axis. A wall's
    remnant left by the structure removal (a 4 cm slab along a wall, starting 15 cm up) is neither;
    kept, it walled off a corridor in populate-room's free-space grid."""
    if points[:, 2].min() >= p.floating_z:
        return False
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    minor = np.linalg.eigh(xy.T @ xy)[1][:, 0]
    along = xy @ minor
    return float(np.percentile(along, 95) - np.percentile(along, 5)) >= p.sparse_min_depth


def _components(points: np.ndarray, lo: np.ndarray, hi: np.ndarray, voxel: float, p: SegmentParams
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(labels (n,) int64, -1 for noise; occupancy grid; its origin (3,)) of one voxel size.

    Components with fewer than ``min_points`` points join the nearest big one within
    ``attach_voxels``, else are noise; points outside ``lo``..``hi`` are noise.
    """
    origin = lo - voxel
    ijk = np.floor((points - origin) / voxel).astype(np.int64)
    shape = np.ceil((hi - origin) / voxel).astype(np.int64) + 2
    inside = np.all((ijk >= 0) & (ijk < shape), axis=1)
    grid = np.zeros(shape, dtype=bool)
    ii = ijk[inside]
    grid[ii[:, 0], ii[:, 1], ii[:, 2]] = True
    comp, n = ndimage.label(grid, structure=np.ones((3, 3, 3)))
    point_comp = np.full(len(points), 0, dtype=np.int64)
    point_comp[inside] = comp[ii[:, 0], ii[:, 1], ii[:, 2]]
    counts = np.bincount(point_comp, minlength=n + 1)
    big = counts >= p.min_points
    big[0] = False
    comp = _attach_fragments(comp, big, p.attach_voxels)
    point_comp[inside] = comp[ii[:, 0], ii[:, 1], ii[:, 2]]
    counts = np.bincount(point_comp, minlength=n + 1)
    keep = counts >= p.min_points
    keep[0] = False
    return np.where(keep[point_comp], point_comp, -1), grid, origin


def _cluster_voxel(points: np.ndarray, p: SegmentParams) -> float:
    """Clustering voxel: ``voxel``, grown for sparse scans (a few point spacings) so that
    a sparsely seen piece stays in one piece."""
    from scipy.spatial import cKDTree

    if len(points) < 100:
        return p.voxel
    sample = points[:: max(1, len(points) // 5000)]
    dist, _ = cKDTree(points).query(sample, k=2)
    return float(np.clip(p.voxel_per_spacing * np.median(dist[:, 1]), p.voxel, p.max_voxel))


def _attach_fragments(comp: np.ndarray, big: np.ndarray, max_voxels: int) -> np.ndarray:
    """Relabel voxels of small components with the nearest big component within reach."""
    small_vox = (comp > 0) & ~big[comp]
    if not np.any(small_vox) or not np.any(big):
        return comp
    big_vox = big[comp]
    dist, idx = ndimage.distance_transform_edt(~big_vox, return_indices=True)
    reach = small_vox & (dist <= max_voxels)
    out = comp.copy()
    nearest = tuple(ix[reach] for ix in idx)
    out[reach] = comp[nearest]
    return out


def _merge_floating(points: np.ndarray, labels: np.ndarray, p: SegmentParams) -> np.ndarray:
    """Join each instance that does not reach the floor to the instance it belongs to.

    Furniture stands on the floor: a part that floats is a piece cut off by occlusion or
    sparse sampling. A backrest on thin posts joins the instance whose points come within
    ``float_gap`` of its own; a stool seat above its half-hidden pedestal joins the
    instance below it whose footprint lies mostly under it (within ``stack_gap``); so does a
    high floating part (the upper boards of a shelf), which otherwise stays apart as a wall's remnant.
    """
    from scipy.spatial import cKDTree

    out = labels.copy()
    labs = [int(v) for v in np.unique(labels) if v >= 0]
    low = {lab: float(points[labels == lab, 2].min()) for lab in labs}
    high = {lab: float(points[labels == lab, 2].max()) for lab in labs}
    for lab in sorted(labs, key=lambda v: -low[v]):  # highest first, so chains settle
        if low[lab] <= p.floating_z:
            continue  # on the floor
        mine, others = out == lab, (out >= 0) & (out != lab)
        if not np.any(others):
            break
        if high[lab] > p.floating_top:
            # Reaching higher than any seat's back: a wall's remnant, unless it stands right on
            # an instance it covers (the upper boards of a shelf whose side panels went unseen).
            target = _stacked_under(points, out, lab, p)
            if target is not None:
                out[mine] = target
            continue
        dist, idx = cKDTree(points[others]).query(points[mine], k=1, distance_upper_bound=p.float_gap)
        if np.isfinite(dist).any():
            near = out[others][idx[np.isfinite(dist)]]
            out[mine] = np.bincount(near).argmax()
            continue
        target = _stacked_under(points, out, lab, p)
        if target is not None:
            out[mine] = target
    return out


def _stacked_under(points: np.ndarray, labels: np.ndarray, lab: int, p: SegmentParams) -> int | None:
    """The instance just below ``lab`` whose footprint and ``lab``'s overlap the most, by at least
    ``stack_overlap`` of the smaller of the two (a counter's top over its cabinets with the bar
    stools in front of them; a stool's seat over its pedestal), or None."""
    up = points[labels == lab]
    up_lo, up_hi = up.min(axis=0), up.max(axis=0)
    up_area = np.prod(np.maximum(up_hi[:2] - up_lo[:2], 1e-3))
    best, best_inter = None, 0.0
    for other in np.unique(labels[(labels >= 0) & (labels != lab)]):
        pts = points[labels == other]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if hi[2] > up_lo[2] + p.stack_overlap_z or up_lo[2] - hi[2] > p.stack_gap:
            continue
        inter = np.prod(np.clip(np.minimum(hi[:2], up_hi[:2]) - np.maximum(lo[:2], up_lo[:2]), 0, None))
        if inter >= p.stack_overlap * min(up_area, np.prod(np.maximum(hi[:2] - lo[:2], 1e-3))) and inter > best_inter:
            best, best_inter = int(other), float(inter)
    return best


def _instance_order(points: np.ndarray, labels: np.ndarray) -> list[int]:
    """Instance labels in a stable order (by centroid x, then y), so ids are reproducible."""
    labs = [int(v) for v in np.unique(labels) if v >= 0]
    cents = {lab: points[labels == lab].mean(axis=0) for lab in labs}
    return sorted(labs, key=lambda lab: (round(cents[lab][0], 2), round(cents[lab][1], 2)))


def _normals(world, points: np.ndarray, idx: np.ndarray, p: SegmentParams) -> np.ndarray:
    """(n, 3) normals: the scan's own, else estimated on ``idx`` only.

    Estimated by k nearest neighbours (Open3D) on one representative point per
    ``normal_voxel`` voxel (the first in scan order), each point taking its voxel's normal:
    on a dense scan (a million points) this is several times faster than a search per point,
    and a sparse one (a voxel per point) gets the plain per-point estimate.
    """
    given = getattr(world, "normals", None)
    if given is not None and len(given) == len(points):
        return np.asarray(given, dtype=np.float64)
    import open3d as o3d

    normals = np.zeros_like(points)
    if len(idx) < 3:
        return normals
    sub = points[idx]
    keys = np.floor((sub - sub.min(axis=0)) / p.normal_voxel).astype(np.int64)
    lin = np.ravel_multi_index(keys.T, keys.max(axis=0) + 1)
    _, first, inverse = np.unique(lin, return_index=True, return_inverse=True)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sub[first]))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=min(p.normal_knn, len(first))))
    normals[idx] = np.asarray(cloud.normals)[inverse]
    return normals
