"""Scene variants the subtasks train and are evaluated in: the empty floor, and procedural chairs.

Chairs come from ``scenesit.synth`` (plain chairs, armchairs, stools, benches, sofa places; seat
heights 0.38-0.55 m), go through the real scene pipeline (``affordance.repair_mesh``, CoACD
``affordance.decompose``, cached; ``sim.build_scene_spec``, static furniture) and keep their true
seat. Each world holds one humanoid; ``--chair MESH`` worlds come from ``chair_world_from_mesh``.
"""
from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from scenesit.control.batch import World
from scenesit.schema import Seat
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, floor_spec

TRAIN_STYLES = ("plain", "armchair", "stool_round", "stool_square", "bench", "sofa")
"""Seating styles sit trains on (``synth.CHAIR_STYLES_TRAIN`` plus sofa places)."""
HELDOUT_STYLES = ("barrel", "high_back_slatted", "stool_pedestal")
"""Styles never used in training (``synth.CHAIR_STYLES_HELDOUT``)."""


def floor_world() -> World:
    """The empty floor with one standing humanoid (walk, turns)."""
    spec = floor_spec()
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    return World(model=model, idx=HumanoidIndex.from_model(model, prefix),
                 floor_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor"),
                 seat_geoms=np.zeros(0, dtype=np.int64), seat_center=np.zeros(3), seat_forward=np.array([1.0, 0.0]),
                 seat_size=np.zeros(2), name="floor")


def seat_world(hulls: list[np.ndarray], seat: Seat, *, kind: str = "chair", name: str = "") -> World:
    """A world of one static seating object (its convex hulls, world frame) and one humanoid."""
    from scenesit.sim.scene import SceneBody, build_scene_spec
    spec = build_scene_spec([SceneBody("object_0", kind, hulls, seating=True)])
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    seat_geoms = np.array([g for g in range(model.ngeom)
                           if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("object_0_")])
    forward = np.asarray(seat.forward, dtype=np.float64)[:2]
    return World(model=model, idx=HumanoidIndex.from_model(model, prefix),
                 floor_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor"),
                 seat_geoms=seat_geoms.astype(np.int64), seat_center=np.asarray(seat.center, dtype=np.float64),
                 seat_forward=forward / np.linalg.norm(forward), seat_size=np.asarray(seat.size, dtype=np.float64),
                 name=name or kind)


def procedural_chair_worlds(n: int, *, seed: int = 0, styles: tuple[str, ...] = TRAIN_STYLES) -> list[World]:
    """``n`` chair worlds, styles cycled, dimensions and seat heights drawn from ``seed``.

    Each piece is moved so that its (chosen) seat is centred at the origin's xy, facing +X.
    """
    from scenesit.affordance.decompose import decompose_many
    from scenesit.affordance.repair import repair_mesh
    from scenesit.synth import make_chair, make_piece

    rng = np.random.default_rng(seed)
    pieces, seats = [], []
    for k in range(n):
        style = styles[k % len(styles)]
        piece = make_piece("sofa", rng) if style == "sofa" else make_chair(style, rng)
        seat = piece.seats[int(rng.integers(len(piece.seats)))]
        yaw = -math.atan2(seat.forward[1], seat.forward[0])
        c, s = math.cos(yaw), math.sin(yaw)
        shifted = (-(c * seat.center[0] - s * seat.center[1]), -(s * seat.center[0] + c * seat.center[1]))
        piece = piece.moved(shifted, yaw)
        pieces.append(piece)
        seats.append(next(t for t in piece.seats if np.allclose(t.center[:2], 0.0, atol=1e-6)))
    hulls = decompose_many([repair_mesh(p.mesh) for p in pieces])
    return [seat_world(h, st, kind=p.kind, name=p.style) for h, st, p in zip(hulls, seats, pieces)]


def chair_world_from_mesh(path: str | Path) -> World:
    """A world of a user's single chair mesh (.obj/.ply/.glb; metres; Y- or Z-up; anywhere).

    The mesh's lowest point becomes the floor; it is repaired, decomposed and its seat detected as in a
    room (the first seat found).

    Raises:
        InputError: unreadable mesh, or no seat on it.
    """
    from scenesit.control.chair_mesh import load_chair
    hulls, seat = load_chair(path)
    return seat_world(hulls, seat, kind=seat.kind, name=Path(path).stem)
