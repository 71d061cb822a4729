"""One walking path through a hard room, as a person scanning it with a handheld RGB-D sensor walks.

The path starts in the first room of the plan, wanders through each room in turn (3-5
waypoints a room, spread over its free floor) and goes on to the next through the doorway,
never coming back; it keeps ``WalkParams.clearance_m`` from walls and furniture (on the
floor grid of ``scenesit.synth.floorgrid.walkable_grid``; less, down to 0.2 m, where that is
needed to get through). Viewpoints lie along it every
``step_m`` at 1.2-1.7 m. From most of them the sensor is aimed at a piece of furniture
within ``aim_range_m`` (as a person scanning points it at things), from the rest it looks
along the walking direction swung left and right by up to ``sweep_deg``; its field of view
is ``h_fov_deg`` by ``pitch_deg`` and it sees ``max_range_m`` far. So a seat is seen from wherever the path passes it: some only
from the side or from behind. World frame, metres, radians unless a name says ``_deg``.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from scenesit.synth.rooms import Room


@dataclass(frozen=True)
class WalkParams:
    """The walking scanner."""

    clearance_m: float = 0.35  # path to walls and furniture, metres
    cell_m: float = 0.1  # path grid cell, metres
    step_m: float = 0.3  # viewpoint spacing along the path, metres
    waypoints_per_room: tuple[int, int] = (3, 5)  # drawn in this range (inclusive), spread over the room
    height_range: tuple[float, float] = (1.2, 1.7)  # viewpoint heights, metres
    sweep_deg: float = 75.0  # largest swing of the view direction off the walking direction, degrees
    sweep_period_m: float = 2.5  # path length of one left-right swing, metres
    h_fov_deg: float = 87.0  # horizontal field of view, degrees (a RealSense D435's)
    pitch_deg: tuple[float, float] = (-60.0, 10.0)  # ray pitch range, degrees (0 horizontal, negative down)
    aim_fraction: float = 0.6  # share of viewpoints aimed at a piece of furniture nearby (the rest sweep)
    aim_range_m: float = 4.0  # furniture farther than this is not aimed at, metres
    max_range_m: float = 5.0  # depth sensor range: no return beyond it, metres


def walk_path(room: Room, rng: np.random.Generator, params: WalkParams = WalkParams()) -> np.ndarray:
    """(k, 2) float64 polyline of the walk, world frame, metres (grid cell centres, smoothed).

    Raises:
        ValueError: the room has no plan (an easy room) or no free floor to walk on.
    """
    from scipy import ndimage

    from scenesit.synth.floorgrid import walkable_grid

    if room.plan is None:
        raise ValueError("`room` should be a hard room (with a floor plan) to walk through")
    cache: dict = {}
    for clearance in np.arange(params.clearance_m, 0.15, -0.05):  # narrower where furniture leaves less room
        free, origin = walkable_grid(room.pieces, room.plan, radius=float(clearance), cell=params.cell_m, cache=cache)
        labels, n = ndimage.label(free, structure=np.ones((3, 3)))
        if n == 0:
            continue
        main = labels == (np.argmax(np.bincount(labels.ravel())[1:]) + 1)
        cells = np.argwhere(main)
        xy = cells * params.cell_m + origin
        if all(np.any(r.contains(xy)) for r in room.plan.rooms):
            break
    else:
        raise ValueError(f"room {room.seed} has no free floor that joins its rooms")
    targets: list[int] = []
    for k, r in enumerate(room.plan.rooms):
        inside = np.flatnonzero(r.contains(xy))
        if len(inside) == 0:
            continue
        m = int(rng.integers(params.waypoints_per_room[0], params.waypoints_per_room[1] + 1))
        picks = [int(rng.choice(inside))]
        while len(picks) < min(m, len(inside)):  # spread out: drawn with weight (distance to the others)^2
            d2 = np.min(np.sum((xy[inside, None, :] - xy[picks][None]) ** 2, axis=2), axis=1)
            picks.append(int(inside[rng.choice(len(inside), p=d2 / d2.sum())]) if d2.sum() > 0 else int(inside[0]))
        start = targets[-1] if targets else int(picks[0])
        ordered = []
        while picks:  # nearest next, from where the walk enters the room
            j = int(np.argmin([np.linalg.norm(xy[p] - xy[start]) for p in picks]))
            start = int(picks.pop(j))
            ordered.append(start)
        targets += ordered
        if k < len(room.plan.doors):  # on to the next room through its door
            door = room.plan.doors[k].center
            targets.append(int(np.argmin(np.linalg.norm(xy - door, axis=1))))
    index = -np.ones(main.shape, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    route = [targets[0]]
    for a, b in zip(targets[:-1], targets[1:]):
        route += _bfs(cells, index, a, b)[1:]
    pts = xy[route]
    if len(pts) >= 5:  # smooth the grid's staircase (ends kept)
        kernel = np.ones(5) / 5
        inner = np.column_stack([np.convolve(pts[:, i], kernel, mode="valid") for i in range(2)])
        pts = np.vstack([pts[:2], inner, pts[-2:]])
    return pts


def _bfs(cells: np.ndarray, index: np.ndarray, a: int, b: int) -> list[int]:
    """Shortest 8-connected path of cell numbers from a to b on the free cells (``index`` >= 0)."""
    prev = {a: -1}
    queue = deque([a])
    steps = [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
    while queue:
        c = queue.popleft()
        if c == b:
            break
        i, j = cells[c]
        for di, dj in steps:
            u, v = i + di, j + dj
            if 0 <= u < index.shape[0] and 0 <= v < index.shape[1] and index[u, v] >= 0 and index[u, v] not in prev:
                prev[int(index[u, v])] = c
                queue.append(int(index[u, v]))
    if b not in prev:
        return [a]
    out = [b]
    while prev[out[-1]] != -1:
        out.append(prev[out[-1]])
    return out[::-1]


def walk_viewpoints(room: Room, rng: np.random.Generator,
                    params: WalkParams = WalkParams()) -> tuple[np.ndarray, np.ndarray]:
    """Viewpoints along one walk and the way the sensor looks from each.

    Returns:
        viewpoints: (v, 3) float64, world frame, metres (heights in ``params.height_range``).
        yaws: (v,) float64, radians about +Z: the horizontal view direction of each.
    """
    path = walk_path(room, rng, params)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, max(arc[-1], 1e-9), params.step_m)
    xy = np.column_stack([np.interp(s, arc, path[:, i]) for i in range(2)])
    ahead = np.column_stack([np.interp(np.minimum(s + 0.5, arc[-1]), arc, path[:, i]) for i in range(2)])
    behind = np.column_stack([np.interp(np.maximum(s - 0.5, 0.0), arc, path[:, i]) for i in range(2)])
    tangent = ahead - behind
    heading = np.arctan2(tangent[:, 1], tangent[:, 0])
    phase = rng.uniform(0, 2 * np.pi)
    sweep = np.radians(params.sweep_deg) * np.sin(2 * np.pi * s / params.sweep_period_m + phase)
    yaws = heading + sweep + rng.normal(0.0, np.radians(8.0), len(s))
    centers = np.array([p.mesh.bounds.mean(axis=0)[:2] for p in room.pieces if p.kind != "other"]).reshape(-1, 2)
    aim = rng.random(len(s)) < params.aim_fraction
    pick = rng.random(len(s))
    for i in np.flatnonzero(aim):
        d = centers - xy[i]
        near = np.flatnonzero(np.linalg.norm(d, axis=1) <= params.aim_range_m)
        if len(near):
            j = near[int(pick[i] * len(near))]
            yaws[i] = np.arctan2(d[j, 1], d[j, 0]) + rng.normal(0.0, np.radians(12.0))
    lo, hi = params.height_range
    mid = rng.uniform(lo + 0.1, hi - 0.1)
    z = np.clip(mid + 0.08 * np.sin(2 * np.pi * s / rng.uniform(3.0, 6.0)) + rng.normal(0, 0.02, len(s)), lo, hi)
    return np.column_stack([xy, z]), yaws


def frustum_directions(yaws: np.ndarray, rng: np.random.Generator, params: WalkParams = WalkParams()) -> np.ndarray:
    """(n, 3) float64 unit ray directions, one per entry of ``yaws`` (radians), inside the sensor's field of view.

    Uniform over the view's solid angle: yaw uniform in ``h_fov_deg``, sine of pitch uniform
    in ``pitch_deg``.
    """
    half = np.radians(params.h_fov_deg) / 2
    yaw = yaws + rng.uniform(-half, half, len(yaws))
    lo, hi = np.sin(np.radians(params.pitch_deg))
    sp = rng.uniform(lo, hi, len(yaws))
    cp = np.sqrt(1.0 - sp ** 2)
    return np.column_stack([cp * np.cos(yaw), cp * np.sin(yaw), sp])
