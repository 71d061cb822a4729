"""How much of the action a viewpoint would lose behind furniture (for auto framing).

Rays from the eye to the points of interest are cast with MuJoCo's ``mj_multiRay`` against
the static furniture geoms only: not walls (cut away in the view), planes, the visual room
mesh (it also holds the walls) or anything that moves.
"""
from __future__ import annotations

from typing import Callable

import mujoco
import numpy as np

_SKIP_NAMES = ("wall_", "room_visual")
_RAY_GROUP = 0  # furniture is ray-tested in group 0; everything else is moved out of it meanwhile
_MAX_POINTS = 48


def furniture_occlusion(model: mujoco.MjModel) -> Callable[[np.ndarray, np.ndarray], float] | None:
    """A function ``(eye (3,), points (k, 3)) -> fraction of points hidden``, world frame, metres.

    Returns None when the model has no static furniture to hide anything.
    """
    furniture = [g for g in range(model.ngeom)
                 if model.body_weldid[model.geom_bodyid[g]] == 0
                 and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE
                 and model.geom_group[g] < 3
                 and not model.geom(g).name.startswith(_SKIP_NAMES)]
    if not furniture:
        return None
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    groups = np.full(model.ngeom, 5, np.int32)
    groups[furniture] = _RAY_GROUP
    mask = np.zeros(6, np.uint8)
    mask[_RAY_GROUP] = 1

    def hidden(eye: np.ndarray, points: np.ndarray) -> float:
        points = np.asarray(points, np.float64).reshape(-1, 3)
        if len(points) > _MAX_POINTS:
            points = points[np.linspace(0, len(points) - 1, _MAX_POINTS).round().astype(int)]
        rays = points - eye
        length = np.linalg.norm(rays, axis=1)
        dirs = rays / np.maximum(length[:, None], 1e-9)
        geomid = np.zeros(len(points), np.int32)
        dist = np.zeros(len(points))
        saved = model.geom_group.copy()
        model.geom_group[:] = groups  # mj_multiRay filters by group only: regroup while casting
        try:
            mujoco.mj_multiRay(model, data, np.asarray(eye, np.float64), dirs.reshape(-1), mask, 1, -1,
                               geomid, dist, None, len(points), float(length.max() + 1.0))
        finally:
            model.geom_group[:] = saved
        blocked = (geomid >= 0) & (dist >= 0) & (dist < length - 0.05)
        return float(blocked.mean())

    return hidden
