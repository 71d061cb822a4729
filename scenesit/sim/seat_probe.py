"""Drop test of a scene's seats: does a pelvis-sized body come to rest on each, at its height?"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from scenesit.conventions import CONTACT_HUMAN
from scenesit.schema import Seat


@dataclass(frozen=True)
class ProbeRest:
    """Where the probes came to rest.

    Attributes:
        bottom: (n,) float64, metres: height of each probe's lowest point, one per seat.
        xy: (n, 2) float64, world frame, metres: each probe's resting centre.
        warnings: MuJoCo warnings raised during the drop (0 for a sound scene).
    """

    bottom: np.ndarray
    xy: np.ndarray
    warnings: int


def drop_on_seats(spec: mujoco.MjSpec, seats: Sequence[Seat], *, radius: float = 0.08,
                  seconds: float = 2.0) -> ProbeRest:
    """Drop a pelvis-like capsule on every seat of a scene and let it settle.

    Each capsule (``radius`` metres, 25 kg) lies across its seat, 10 cm narrower than the seat
    (scanned armrests come out up to a cell wide), and falls from 30 cm above the seat center.
    The probes do not touch each other. ``spec`` is changed (probes added).

    Args:
        spec: the scene (e.g. from ``load_scene``).
        seats: the seats to probe.
        radius: capsule radius, metres.
        seconds: simulated settling time.

    Returns:
        The probes' resting heights and positions, in ``seats`` order.
    """
    for k, seat in enumerate(seats):
        half = float(np.clip(seat.size[0] / 2 - 0.05 - radius, 0.01, 0.12))
        side = np.cross([0.0, 0.0, 1.0], seat.forward)
        body = spec.worldbody.add_body(name=f"seat_probe_{k}", pos=seat.center + [0, 0, radius + 0.3])
        body.add_freejoint()
        geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, 0.12, 0], mass=25.0,
                             fromto=np.r_[-half * side, half * side])
        geom.contype, geom.conaffinity = CONTACT_HUMAN
        # A pelvis does not roll: rolling friction keeps the lying capsule from rolling off a
        # seat whose reconstructed top slopes by a degree or two.
        geom.condim, geom.friction = 6, [1.0, 0.02, 0.02]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(seconds / model.opt.timestep))
    pos = np.array([data.body(f"seat_probe_{k}").xpos for k in range(len(seats))]).reshape(-1, 3)
    return ProbeRest(bottom=pos[:, 2] - radius, xy=pos[:, :2], warnings=sum(w.number for w in data.warning))
