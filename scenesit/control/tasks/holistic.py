"""Holistic: the paper's non-hierarchical physics baseline (Table 1, "Physics", after Peng et al. 2018).

One imitation policy on one reference that walks, stops, turns round and sits
(``motion.library.holistic_clip``), with no task decomposition. It is the sit task (57-d state: the
chair feature tells it where the seat is; goal reward eq. 7, success 3.0 s on the seat) with that clip,
a 20 s limit, and every start a DESIGN.md Zone-1 spawn (``meta.spawn_pose``): the clip's first frame is
aligned to the spawn's position and yaw, as the paper aligns its clip, and a reference-state start at a
later clip time is carried by the same motion (the humanoid where the clip would have taken it).
"""
from __future__ import annotations

import math

import numpy as np

from scenesit.control.batch import World
from scenesit.control.reference import yaw_pitch_roll
from scenesit.control.tasks.base import TaskConfig
from scenesit.control.tasks.sit import Sit
from scenesit.conventions import CONTROL_HZ


class Holistic(Sit):
    """The holistic baseline task (``config.extra`` as ``Sit``'s)."""

    name = "holistic"
    clip = "holistic"

    @classmethod
    def default_config(cls) -> TaskConfig:
        return TaskConfig(max_steps=20 * CONTROL_HZ, rsi=0.3, fall_up_z=0.0, extra={"chairs": 12, "chair_seed": 0})

    def placement(self, i: int, world: World, qpos: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
        from scenesit.control.meta import spawn_pose
        del i, qpos  # Unused: every start is placed by the clip's first frame.
        x, y, yaw = spawn_pose(world.seat_center, world.seat_forward, 1, rng)
        first = self.ref.qpos[0]
        dyaw = yaw - float(yaw_pitch_roll(first[3:7])[0])
        c, s = math.cos(dyaw), math.sin(dyaw)
        return x - (c * first[0] - s * first[1]), y - (s * first[0] + c * first[1]), dyaw
