"""A virtual scanner for procedural rooms, and sensor-frame perturbation.

``scan_room`` ray-casts the room (open3d ``RaycastingScene``) from 3-6 panoramic viewpoints
at 1.2-1.7 m height in free floor space, chosen as a person scanning a room walks: one in
front of each seating object (about 1.0-1.6 m before its seats, so their tops are in view),
the rest spread over the free space: occlusion is real (first hit), range noise is
Gaussian along the ray with sigma = ``noise_m + noise_per_m * range``, a random fraction
``dropout`` of returns is lost and grazing returns (incidence cosine below
``ScannerParams.grazing_cos``) fade out, and colour is the piece's base colour, shaded
by incidence, plus small noise. ``perturb_frame`` maps world points into a frame as a sensor
may deliver it (Y-up or Z-up, m / cm / mm, tilted, translated).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenesit.synth.rooms import Room

_UNIT_SCALE = {"m": 1.0, "cm": 100.0, "mm": 1000.0}


@dataclass(frozen=True)
class ScannerParams:
    """Scanner geometry."""

    height_range: tuple[float, float] = (1.2, 1.7)  # viewpoint heights, metres
    views_range: tuple[int, int] = (3, 6)  # number of viewpoints when not given
    wall_margin_m: float = 0.4  # viewpoint to wall, metres
    furniture_margin_m: float = 0.3  # viewpoint to furniture footprints, metres
    front_range_m: tuple[float, float] = (1.0, 1.6)  # seating object to its front viewpoint, metres
    grazing_cos: float = 0.1  # returns fade out below this incidence cosine
    color_noise: float = 5.0  # colour noise std, 0-255 units


@dataclass
class ScanPoints:
    """A simulated scan.

    Attributes:
        points: (n, 3) float64, world frame, metres.
        colors: (n, 3) uint8 RGB, or None for a scan without colour.
        labels: (n,) int64: piece id of the surface each point came from, -1 for structure.
        viewpoints: (v, 3) float64, world frame, metres: the scanner positions.
        view_yaws: (v,) float64, radians about +Z: where the sensor looked from each
            viewpoint (``mode="walk"``); None for panoramic viewpoints.
    """

    points: np.ndarray
    colors: np.ndarray | None
    labels: np.ndarray
    viewpoints: np.ndarray
    view_yaws: np.ndarray | None = None


def scan_room(room: Room, rng: np.random.Generator, *, n_points: int = 300_000, noise_m: float = 0.005,
              noise_per_m: float = 0.002, dropout: float = 0.05, colour: bool = True, n_views: int | None = None,
              params: ScannerParams = ScannerParams(), mode: str | None = None) -> ScanPoints:
    """Ray-cast a simulated scan of a room.

    Two ways to scan: ``panorama`` (the easy rooms' scanner: 3-6 viewpoints, rays in every
    direction, one viewpoint in front of each seating object) and ``walk``
    (``scenesit.synth.walk``: one walking path through the rooms, a viewpoint every 0.3 m
    at 1.2-1.7 m, each looking where the sensor points within an 87-degree field of view;
    seats are seen from wherever the path passes, some only from the side or behind).

    Args:
        room: the room to scan.
        rng: the random source (viewpoints, rays, noise, dropout, colour).
        n_points: exact number of points returned, 1,000-5,000,000.
        noise_m: range noise std at zero range, metres.
        noise_per_m: range noise std growth, metres per metre of range.
        dropout: fraction of returns randomly lost, in [0, 1).
        colour: whether to colour the points.
        n_views: number of panoramic viewpoints (default drawn from ``params.views_range``).
        params: panoramic scanner geometry.
        mode: "panorama" or "walk"; default "walk" for a hard room (one with a floor
            plan), "panorama" otherwise.

    Returns:
        The scan; points come grouped by viewpoint.

    Raises:
        ValueError: an argument out of range.
    """
    import open3d as o3d

    if not 1_000 <= int(n_points) <= 5_000_000:
        raise ValueError(f"`n_points` should be 1,000-5,000,000: got {n_points!r}")
    if not 0.0 <= dropout < 1.0 or noise_m < 0 or noise_per_m < 0:
        raise ValueError(f"`dropout` should be in [0, 1) and noise >= 0: got dropout={dropout}, "
                         f"noise_m={noise_m}, noise_per_m={noise_per_m}")
    mode = ("walk" if room.plan is not None else "panorama") if mode is None else mode
    if mode not in ("panorama", "walk"):
        raise ValueError(f"`mode` should be 'panorama' or 'walk': got {mode!r}")
    if mode == "walk" and room.plan is None:
        raise ValueError("`mode` 'walk' needs a hard room (one with a floor plan)")
    scene = o3d.t.geometry.RaycastingScene()
    meshes = [room.structure] + [p.mesh for p in room.pieces]
    label_of = np.array([-1] + [p.id for p in room.pieces], dtype=np.int64)
    base_colors = np.array([room.wall_color] + [p.color for p in room.pieces], dtype=np.float64)
    gids = [scene.add_triangles(o3d.core.Tensor(np.asarray(m.vertices, np.float32)),
                                o3d.core.Tensor(np.asarray(m.faces, np.uint32))) for m in meshes]
    index_of = np.zeros(max(gids) + 2, dtype=np.int64)  # open3d geometry id -> mesh index
    index_of[gids] = np.arange(len(gids))
    yaws = None
    if mode == "walk":
        from scenesit.synth.walk import WalkParams, frustum_directions, walk_viewpoints

        views, yaws = walk_viewpoints(room, rng)
        max_range = WalkParams().max_range_m
    else:
        max_range = np.inf
        views = _viewpoints(room, rng, n_views, params)

    chunks, have, yield_rate = [], 0, 0.5
    while have < n_points:
        n_rays = int((n_points - have) / max(yield_rate, 0.05) * 1.1) + 1000
        which = np.arange(n_rays) % len(views)
        dirs = None if yaws is None else frustum_directions(yaws[which], rng)
        chunk = _cast(scene, views[which], rng, noise_m, noise_per_m, dropout, params, dirs=dirs, max_range=max_range)
        chunk[1][:] = index_of[chunk[1]]
        chunks.append(chunk)
        have += len(chunk[0])
        yield_rate = max(len(chunk[0]), 1) / n_rays  # returns per ray in this room, for the next round
    points, mesh_index, cos, floor = (np.concatenate(c) for c in zip(*chunks))
    pick = np.sort(rng.choice(len(points), int(n_points), replace=False))
    points, mesh_index, cos, floor = points[pick], mesh_index[pick], cos[pick], floor[pick]
    colors = None
    if colour:
        base = base_colors[mesh_index]
        base[floor & (mesh_index == 0)] = room.floor_color
        shade = (0.7 + 0.3 * cos)[:, None]  # a little darker where surfaces turn away
        noisy = base * shade + rng.normal(0.0, params.color_noise, (len(points), 3))
        colors = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
    return ScanPoints(points=np.ascontiguousarray(points), colors=colors, labels=label_of[mesh_index],
                      viewpoints=views, view_yaws=yaws)


def _cast(scene, origins: np.ndarray, rng: np.random.Generator, noise_m: float, noise_per_m: float,
          dropout: float, params: ScannerParams, dirs: np.ndarray | None = None, max_range: float = np.inf):
    """One round of rays from ``origins`` (m, 3): in uniform random directions, or along ``dirs`` (m, 3) unit.

    Returns:
        points (k, 3) float64 of the kept returns, their open3d geometry ids (k,) int64,
        incidence cosines (k,) and whether each hit an upward face (k,) bool.
    """
    import open3d as o3d

    if dirs is None:
        dirs = rng.normal(size=origins.shape)
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    ans = scene.cast_rays(o3d.core.Tensor(np.hstack([origins, dirs]).astype(np.float32)))
    t = ans["t_hit"].numpy().astype(np.float64)
    normals = ans["primitive_normals"].numpy()
    cos = np.abs(np.sum(normals * dirs, axis=1))
    keep_p = (1.0 - dropout) * np.clip(cos / params.grazing_cos, 0.0, 1.0)  # grazing returns fade out
    keep = np.isfinite(t) & (t <= max_range) & (rng.random(len(t)) < keep_p)
    r = t[keep] + rng.normal(size=int(keep.sum())) * (noise_m + noise_per_m * t[keep])
    return (origins[keep] + dirs[keep] * r[:, None], ans["geometry_ids"].numpy()[keep].astype(np.int64),
            cos[keep], normals[keep, 2] > 0.9)


def _viewpoints(room: Room, rng: np.random.Generator, n_views: int | None, params: ScannerParams) -> np.ndarray:
    """(v, 3) viewpoints in free space: one in front of each seating object, then spread out.

    Without ``n_views`` the count is drawn from ``params.views_range`` and raised to one more
    than the number of seating objects (within the range), so a scan sees every seat from
    its front as a person scanning the room would; the first viewpoints are the free spots
    nearest to a point ``params.front_range_m`` before each seating object (in the order of
    ``room.pieces``), the others come by farthest-point selection over the free space.
    """
    lo_n, hi_n = params.views_range
    seating = [p for p in room.pieces if p.seats]
    if n_views is None:
        n = int(rng.integers(lo_n, hi_n + 1))
        n = min(max(n, len(seating) + 1), hi_n)
    else:
        n = int(n_views)
    if n < 1:
        raise ValueError(f"`n_views` should be >= 1: got {n_views!r}")
    half = room.size / 2 - params.wall_margin_m
    cand = rng.uniform(-half, half, (2000, 2))
    free = np.ones(len(cand), dtype=bool) if room.plan is None else room.plan.free(cand, params.wall_margin_m)
    for p in room.pieces:
        lo, hi = p.footprint - np.array([[params.furniture_margin_m], [-params.furniture_margin_m]])
        free &= ~np.all((cand >= lo) & (cand <= hi), axis=1)
    cand = cand[free] if free.any() else cand
    chosen: list[int] = []
    for piece in seating[:n]:
        center = np.mean([s.center[:2] for s in piece.seats], axis=0)
        forward = np.mean([s.forward[:2] for s in piece.seats], axis=0)
        forward /= max(float(np.linalg.norm(forward)), 1e-9)
        target = center + forward * rng.uniform(*params.front_range_m)
        chosen.append(int(np.argmin(np.linalg.norm(cand - target, axis=1))))
    if not chosen:
        chosen.append(int(rng.integers(len(cand))))
    dist = np.min(np.linalg.norm(cand[:, None, :] - cand[chosen][None, :, :], axis=2), axis=1)
    while len(chosen) < n:
        chosen.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(cand - cand[chosen[-1]], axis=1))
    heights = rng.uniform(*params.height_range, n)
    return np.column_stack([cand[chosen], heights])


def perturb_frame(points: np.ndarray, rng: np.random.Generator, *, up: str = "z", units: str = "m",
                  tilt_deg: float = 0.0, yaw_deg: float | None = 0.0,
                  offset_m: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Map world points into an "input frame" as a sensor might deliver them.

    The input frame is the world turned by ``yaw_deg`` about up, tilted by ``tilt_deg``
    about a random horizontal axis, shifted by a random offset, with its up axis on
    +Y (``up="y"``: input = (x, z, -y) of the turned world) or +Z, in ``units``.

    Args:
        points: (n, 3) float, world frame, metres.
        rng: random source of the tilt axis, the yaw (if None) and the offset.
        up: "z" or "y", the input frame's up axis.
        units: "m", "cm" or "mm", the input frame's length unit.
        tilt_deg: tilt of the sensor's up axis away from gravity, degrees.
        yaw_deg: turn about up, degrees; None draws one uniformly (as a real sensor's yaw).
        offset_m: the offset is uniform in [-offset_m, offset_m]^3, metres.

    Returns:
        points_input: (n, 3) float64 in the input frame (its units).
        input_to_world: (4, 4) float64 affine map with
            ``apply_transform(points_input, input_to_world) == points``.

    Raises:
        ValueError: unknown ``up`` or ``units``.
    """
    from scipy.spatial.transform import Rotation

    if up not in ("z", "y") or units not in _UNIT_SCALE:
        raise ValueError(f"`up` should be 'z' or 'y' and `units` one of {tuple(_UNIT_SCALE)}: got {up!r}, {units!r}")
    yaw = np.deg2rad(rng.uniform(-180.0, 180.0) if yaw_deg is None else yaw_deg)
    axis_angle = rng.uniform(0.0, 2 * np.pi)
    tilt_axis = np.array([np.cos(axis_angle), np.sin(axis_angle), 0.0]) * np.deg2rad(tilt_deg)
    rot = (Rotation.from_rotvec(tilt_axis) * Rotation.from_euler("z", yaw)).as_matrix()
    if up == "y":  # world +Z becomes input +Y, world +Y becomes input -Z (right-handed)
        rot = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]) @ rot
    scale = _UNIT_SCALE[units]
    world_to_input = np.eye(4)
    world_to_input[:3, :3] = scale * rot
    world_to_input[:3, 3] = scale * rng.uniform(-offset_m, offset_m, 3)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    points_input = pts @ world_to_input[:3, :3].T + world_to_input[:3, 3]
    return points_input, np.linalg.inv(world_to_input)
