"""Clean a scan: voxel downsample, drop statistical outliers, estimate and orient normals.

Orientation (PCA normals have arbitrary signs), on a coarse grid of the points:
1. smooth regions: neighbours whose normals are near-parallel join a region, and signs
   propagate inside it along a minimum spanning tree (unambiguous: no creases inside);
2. a region with a fair share of horizontal surface (floor, seat, table top) faces up;
3. every other region takes the sign its boundary edges vote for, strongest vote first.
   The vote ``n_i . reflect(n_j)`` (reflection through the plane normal to the edge) reads
   +1 for consistent normals across a 90-degree crease as well as on a flat patch, so a box
   top's "up" carries "outward" down its sides and a floor's carries "into the room" up the walls.
Each point then follows the sign of its grid cell's node.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from scenesit.reconstruct.types import Scan, WorldScan

_S = TypeVar("_S", Scan, WorldScan)


@dataclass(frozen=True)
class CleanParams:
    """Cleaning settings; lengths in metres (converted with the scan's scale)."""

    voxel: float = 0.01  # metres: voxel downsampling cell (0 keeps every point)
    outlier_neighbours: int = 12  # statistical outlier removal: neighbours per point
    outlier_std: float = 3.0  # ... and the distance threshold, in standard deviations
    normal_radius: float = 0.05  # metres: PCA normal neighbourhood radius
    normal_neighbours: int = 12  # ... at most this many neighbours
    orient_voxel: float = 0.04  # metres: coarse grid the orientation propagates on
    orient_neighbours: int = 8  # neighbours per node of the orientation graph
    low_horizontal: float = 1.6  # metres: level surfaces up to this height face up (higher: a ceiling)
    max_mesh_samples: int = 300_000  # points sampled from a mesh input's surface, at most


def clean_scan(scan: _S, params: CleanParams = CleanParams(), *, scale: float | None = None) -> _S:
    """Downsample, remove outliers and (re)estimate oriented normals.

    A mesh input (``faces`` set) is first sampled uniformly over its surface at about the
    voxel spacing (normals from the faces' winding); the result is a point cloud
    (``faces`` None). "Up" is +Z: the world's for a ``WorldScan``, the input's for a ``Scan``.

    Args:
        scan: a ``Scan`` (input frame) or ``WorldScan`` (world frame, metres).
        params: cleaning settings, lengths in metres.
        scale: metres per unit of ``scan.points``; default 1 for a ``Scan`` and the metre
            world frame (always 1) for a ``WorldScan``.

    Returns:
        A copy of the same type with fewer points, oriented unit normals and no faces.
    """
    import open3d as o3d

    unit = 1.0 / (scale or 1.0) if isinstance(scan, Scan) else 1.0  # input units per metre
    points, colors, normals = scan.points, scan.colors, None
    if scan.faces is not None and len(scan.faces):
        points, colors, normals = _sample_surface(scan, params.voxel * unit, params.max_mesh_samples)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(colors)
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(normals)
    if params.voxel > 0:
        pcd = pcd.voxel_down_sample(params.voxel * unit)
    points = np.asarray(pcd.points)
    # spatial order (10 cm columns): neighbour queries and gathers then hit the cache
    cell = np.floor((points[:, :2] - points[:, :2].min(axis=0)) / (0.1 * unit))
    order = np.lexsort((points[:, 2], cell[:, 1], cell[:, 0]))
    points = points[order]
    colors = np.asarray(pcd.colors)[order] if pcd.has_colors() else None
    if normals is None:
        keep, normals = _outliers_and_normals(points, params, unit)
        points, normals = points[keep], normals[keep]
        colors = None if colors is None else colors[keep]
        normals = orient_normals(points, normals, coarse=params.orient_voxel * unit,
                                 neighbours=params.orient_neighbours, low=params.low_horizontal * unit)
    else:  # samples of a mesh: no outliers, and the faces' normals are better than PCA's
        normals = np.asarray(pcd.normals)[order]
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)  # voxel means shrink them
    _floor_up(points, normals, 3 * params.voxel * unit if params.voxel > 0 else 0.03 * unit)
    return dataclasses.replace(scan, points=points, normals=normals, faces=None, colors=colors)


def _outliers_and_normals(points: np.ndarray, params: CleanParams, unit: float) -> tuple[np.ndarray, np.ndarray]:
    """One k-nearest-neighbour pass for both jobs: (n,) bool inliers, (n, 3) PCA unit normals (any sign).

    Statistical outliers: mean distance to the ``outlier_neighbours`` nearest beyond
    ``outlier_std`` standard deviations of the mean. Normals: the covariance's least
    eigenvector over the neighbours within ``normal_radius``.
    """
    from scipy.spatial import cKDTree

    k = min(max(params.outlier_neighbours, params.normal_neighbours) + 1, len(points))
    dist, nbr = cKDTree(points).query(points, k=k)
    keep = np.ones(len(points), dtype=bool)
    if params.outlier_neighbours > 0 and k > params.outlier_neighbours:
        mean = dist[:, 1:params.outlier_neighbours + 1].mean(axis=1)
        keep = mean <= mean.mean() + params.outlier_std * mean.std()
    near = dist[:, :params.normal_neighbours + 1] <= params.normal_radius * unit
    near[:, :4] = True  # at least the 3 nearest, however far: a plane needs them
    weight = near[..., None].astype(np.float64)
    hood = points[nbr[:, :near.shape[1]]]
    hood *= weight
    hood -= hood.sum(axis=1, keepdims=True) / weight.sum(axis=1, keepdims=True)
    hood *= weight  # points beyond the radius count for nothing
    return keep, _least_eigenvector(np.matmul(hood.transpose(0, 2, 1), hood))


def _least_eigenvector(cov: np.ndarray) -> np.ndarray:
    """(n, 3) unit eigenvectors of the smallest eigenvalue of (n, 3, 3) symmetric matrices.

    Closed form (the trigonometric solution of the characteristic cubic, then the widest
    cross product of two rows of ``cov - lambda I``): ~3x faster than batched ``eigh``.
    Isotropic or degenerate neighbourhoods get +Z.
    """
    a, b, c = cov[:, 0, 0], cov[:, 1, 1], cov[:, 2, 2]
    d, e, f = cov[:, 0, 1], cov[:, 0, 2], cov[:, 1, 2]
    q = (a + b + c) / 3.0
    p = np.sqrt(((a - q) ** 2 + (b - q) ** 2 + (c - q) ** 2 + 2.0 * (d * d + e * e + f * f)) / 6.0)
    ps = np.where(p > 0, p, 1.0)
    ba, bb, bc = (a - q) / ps, (b - q) / ps, (c - q) / ps
    det = ba * (bb * bc - (f / ps) ** 2) - (d / ps) * ((d / ps) * bc - (f / ps) * (e / ps)) \
        + (e / ps) * ((d / ps) * (f / ps) - bb * (e / ps))
    lam = q + 2.0 * p * np.cos(np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0 + 2.0 * np.pi / 3.0)
    r0 = np.stack([a - lam, d, e], axis=1)
    r1 = np.stack([d, b - lam, f], axis=1)
    r2 = np.stack([e, f, c - lam], axis=1)
    cands = np.stack([np.cross(r0, r1), np.cross(r0, r2), np.cross(r1, r2)], axis=1)
    norms = np.linalg.norm(cands, axis=2)
    best = np.argmax(norms, axis=1)
    rows = np.arange(len(cov))
    vec, norm = cands[rows, best], norms[rows, best]
    ok = norm > 1e-300
    out = np.tile([0.0, 0.0, 1.0], (len(cov), 1))
    out[ok] = vec[ok] / norm[ok, None]
    return out


def orient_normals(points: np.ndarray, normals: np.ndarray, *, coarse: float, neighbours: int = 8,
                   low: float | None = None) -> np.ndarray:
    """Consistently orient unit normals, horizontal surfaces facing +Z.

    On a coarse grid: smooth regions (joined by edges whose normals agree confidently) are
    made consistent inside; regions with a fair share of low horizontal surface face it up;
    every other region (walls, a ceiling) takes the sign its edges to already-oriented
    regions vote for, strongest vote first.

    Args:
        points: (n, 3) float64, +Z up.
        normals: (n, 3) float64 unit normals, any signs.
        coarse: grid cell (same units as ``points``) of the graph the signs propagate on.
        low: horizontal surfaces up to this height above the lowest points (floors, seats,
            tables) face up; higher ones (a ceiling) follow their neighbours. Default 40 cells.
        neighbours: neighbours per graph node.

    Returns:
        (n, 3) float64 normals, each ``normals[i]`` or ``-normals[i]``.
    """
    from scipy.spatial import cKDTree

    if len(points) < 3:
        return normals.copy()
    keys = np.floor((points - points.min(axis=0)) / coarse).astype(np.int64)
    keys = (keys[:, 0] * 1_000_003 + keys[:, 1]) * 1_000_033 + keys[:, 2]
    _, node_of, cell_of = np.unique(keys, return_index=True, return_inverse=True)
    cp, cn = points[node_of], normals[node_of].copy()
    k = min(neighbours + 1, len(cp))
    nbr = cKDTree(cp).query(cp, k=k)[1]
    rows, cols = np.repeat(np.arange(len(cp)), k - 1), nbr[:, 1:].ravel()
    region = _orient_regions(cp, cn, rows, cols)
    z = cp[:, 2] - np.percentile(cp[:, 2], 1)
    cn *= _region_signs(cp, cn, rows, cols, region, z < (40 * coarse if low is None else low))[region][:, None]
    same = np.einsum("ij,ij->i", normals, cn[cell_of]) >= 0  # each point follows its cell's node
    return np.where(same[:, None], normals, -normals)


def _orient_regions(points: np.ndarray, normals: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                    confident: float = 0.9, tangential: float = 0.4) -> np.ndarray:
    """In place: make normals consistent inside smooth regions; returns (m,) region labels."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree

    m = len(points)
    # only near-parallel neighbours side by side join a region: their sign agreement is
    # unambiguous. Across a crease it rests on where the points sit, which noise blurs, and
    # across a thin plate (a table top's two faces) parallel normals should disagree: both
    # are left to the region vote.
    c = np.einsum("ij,ij->i", normals[rows], normals[cols])
    d = points[cols] - points[rows]
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    across = np.maximum(np.abs(np.einsum("ij,ij->i", d, normals[rows])), np.abs(np.einsum("ij,ij->i", d, normals[cols])))
    keep = (np.abs(c) > confident) & (across < tangential)
    r, q, w = rows[keep], cols[keep], 1.0 + 1e-6 - np.abs(c[keep])
    n_regions, region = connected_components(coo_matrix((w, (r, q)), shape=(m, m)), directed=False)
    # one extra node joined to one point of every region, so one traversal reaches them all
    roots = np.unique(region, return_index=True)[1]
    r, q = np.concatenate([r, np.full(n_regions, m)]), np.concatenate([q, roots])
    w = np.concatenate([w, np.full(n_regions, 1e-9)])
    tree = minimum_spanning_tree(coo_matrix((w, (r, q)), shape=(m + 1, m + 1)).tocsr())
    order, pred = breadth_first_order(tree, m, directed=False, return_predecessors=True)
    child, parent = order[1:], pred[order[1:]]
    agree = np.ones(m + 1)
    inner = parent != m
    agree[child[inner]] = np.sign(np.einsum("ij,ij->i", normals[child[inner]], normals[parent[inner]]) + 1e-12)
    flip = np.ones(m + 1)
    for node, par in zip(child.tolist(), parent.tolist()):  # sequential: a sign depends on the path
        flip[node] = flip[par] * agree[node]
    normals *= flip[:m, None]
    return region


def _region_signs(points: np.ndarray, normals: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                  region: np.ndarray, low: np.ndarray) -> np.ndarray:
    """(n_regions,) +-1: regions with low horizontal parts face up; the rest follow their neighbours."""
    import heapq

    n = int(region.max()) + 1
    size = np.bincount(region, minlength=n).astype(float)
    nz = normals[:, 2]
    level = (np.abs(nz) > 0.8) & low  # a ceiling (high) faces down: it gets no say here
    horizontal = np.bincount(region, weights=level.astype(float), minlength=n)
    up_vote = np.bincount(region, weights=np.where(level, nz, 0.0), minlength=n)
    a, b = region[rows], region[cols]
    cross = a != b
    vote: dict[int, dict[int, float]] = {}
    for i, j, v in zip(a[cross].tolist(), b[cross].tolist(),
                       _consistency(points, normals, rows[cross], cols[cross]).tolist()):
        vote.setdefault(i, {}).setdefault(j, 0.0)
        vote[i][j] += v
        vote.setdefault(j, {}).setdefault(i, 0.0)
        vote[j][i] += v
    sign = np.zeros(n)
    # a region with a fair share of low horizontal surface (floor, a seat, a table top) faces it up
    anchors = (horizontal >= 0.2 * size) & (horizontal >= 3)
    sign[anchors] = np.where(up_vote[anchors] < 0, -1.0, 1.0)
    if not anchors.any():
        sign[int(np.argmax(size))] = 1.0
    pull = np.zeros(n)  # sum of consistency votes times the neighbour's sign, over oriented neighbours
    heap: list[tuple[float, int]] = []

    def push_from(i: int) -> None:
        for j, v in vote.get(i, {}).items():
            if sign[j] == 0:
                pull[j] += v * sign[i]
                heapq.heappush(heap, (-abs(pull[j]), j))

    for i in np.flatnonzero(sign).tolist():
        push_from(i)
    while heap:
        _, j = heapq.heappop(heap)
        if sign[j] != 0:
            continue
        sign[j] = -1.0 if pull[j] < 0 else 1.0
        push_from(j)
    sign[sign == 0] = 1.0  # parts never linked to an oriented region keep their signs
    return sign


def _consistency(points: np.ndarray, normals: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(e,) in [-1, 1]: > 0 where normals i and j face the same side of the surface between them.

    ``n_i . reflect(n_j)`` through the plane normal to ``p_j - p_i``: on a flat patch it is
    ``n_i . n_j``; across a 90-degree crease (where that dot is ~0) it still reads +-1, since
    consistent normals there have ``(d . n_i)(d . n_j) < 0`` for the edge direction ``d``.
    """
    d = points[j] - points[i]
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    ni, nj = normals[i], normals[j]
    return np.einsum("ij,ij->i", ni, nj) - 2.0 * np.einsum("ij,ij->i", d, ni) * np.einsum("ij,ij->i", d, nj)


def _floor_up(points: np.ndarray, normals: np.ndarray, band: float) -> None:
    """In place: near-vertical normals of points within ``band`` of z = 0 point up."""
    down = (np.abs(points[:, 2]) < band) & (normals[:, 2] < -0.7)
    normals[down] *= -1.0


def _sample_surface(scan: Scan | WorldScan, spacing: float, max_samples: int):
    """Area-uniform points on a mesh: (points, colors or None, face normals), about ``spacing`` apart."""
    import trimesh

    mesh = trimesh.Trimesh(scan.points, scan.faces, process=False)
    count = int(np.clip(mesh.area / max(spacing, 1e-12) ** 2, 1000, max_samples))
    samples, face = trimesh.sample.sample_surface(mesh, count, seed=0)
    normals = mesh.face_normals[face]
    colors = None
    if scan.colors is not None:
        corners = mesh.vertices[mesh.faces[face]]
        bary = trimesh.triangles.points_to_barycentric(corners, samples)
        colors = np.einsum("ij,ijk->ik", np.clip(bary, 0, 1), scan.colors[mesh.faces[face]])
    return np.asarray(samples), colors, normals
