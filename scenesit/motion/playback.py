"""``play-clip``: play a reference clip (or an imported BVH) kinematically into a run folder.

The run folder is what DESIGN.md describes for every run: ``scene.xml`` (loads on its own,
meshes copied beside it), ``trajectory.npz`` (qpos of the whole model), ``result.json`` and,
with a scene, ``seats.json``. With a scene, ``sit`` is placed so its pelvis ends on the first
seat's centre facing the seat's forward direction (the clip is re-authored for that seat's
height); other clips are placed where the body's sweep touches no furniture or wall.
"""
from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from scenesit.atomic import atomic_dir
from scenesit.errors import InputError, NoSeatsError, ScenesitError
from scenesit.motion.clip import ROOT_NQ, MotionClip
from scenesit.motion.library import CLIP_NAMES, load_clip
from scenesit.motion.rotations import heading, quat_mul, yaw_quat
from scenesit.schema import Seat, SeatsDocument, Trajectory
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, floor_spec

_SEAT_HEIGHT_TOL = 0.01
"""Seats whose height differs from the shipped sit clip's by more than this (m) get a re-authored clip."""
_GRID_STEP = 0.25
"""Spacing of candidate start positions in a scene, metres."""
_OPEN_MARGIN = 2.5
"""In a scene without walls, how far past the furniture to look for free space, metres."""


@dataclass(frozen=True)
class PlayResult:
    """What ``play_clip`` wrote.

    Attributes:
        run: the run folder.
        clip: the clip's name.
        frames: frames in the trajectory.
        duration: seconds.
        seat: the seat id the clip was placed on (sit in a scene), else None.
        min_dist: smallest pelvis-to-seat-centre distance, metres (None without a seat).
        note: how an imported BVH was mapped (which joints were ignored), or None.
    """

    run: Path
    clip: str
    frames: int
    duration: float
    seat: int | None
    min_dist: float | None
    note: str | None = None


def resolve_clip(clip: str) -> tuple[MotionClip, str | None]:
    """A shipped clip by name, or a BVH file retargeted to our humanoid.

    Returns:
        (clip, a note on how a BVH was mapped, or None).

    Raises:
        InputError: neither a clip name nor a readable .bvh file.
    """
    if clip in CLIP_NAMES:
        return load_clip(clip), None
    if clip.lower().endswith(".bvh"):
        from scenesit.motion.bvh import read_bvh
        from scenesit.motion.retarget import retarget
        motion, report = retarget(read_bvh(clip), name=Path(clip).stem)
        return motion, report.note()
    raise InputError(f"unknown clip {clip!r}: expected one of {', '.join(CLIP_NAMES)} or a .bvh file")


def place_clip(clip: MotionClip, x: float, y: float, yaw: float, *, anchor: int = 0) -> MotionClip:
    """Move a clip by a planar rigid motion so frame ``anchor``'s pelvis is at (x, y) facing ``yaw``.

    Args:
        clip: the clip.
        x, y: world metres.
        yaw: radians about +Z.
        anchor: the frame that lands there (0: the first, -1: the last).
    """
    q = clip.qpos.copy()
    dyaw = yaw - float(heading(q[anchor, 3:7]))
    c, s = np.cos(dyaw), np.sin(dyaw)
    xy = (q[:, :2] - q[anchor, :2]) @ np.array([[c, s], [-s, c]])
    q[:, :2] = xy + [x, y]
    q[:, 3:7] = quat_mul(yaw_quat(dyaw), q[:, 3:7])
    return MotionClip(clip.name, clip.fps, clip.joint_names, q, loop=clip.loop)


def _sit_clip_for(seat: Seat, clip: MotionClip) -> MotionClip:
    """The sit clip re-authored for ``seat``'s height when it differs, placed on the seat."""
    from scenesit.motion.authored import SitParams, sit_clip
    if abs(seat.center[2] - SitParams().seat_height) > _SEAT_HEIGHT_TOL:
        try:
            clip = sit_clip(SitParams(seat_height=float(seat.center[2])))
        except RuntimeError as exc:
            raise ScenesitError(f"cannot author a sit for seat {seat.id} at height {seat.center[2]:.2f} m: {exc}") from exc
    return place_clip(clip, seat.center[0], seat.center[1], seat.yaw, anchor=-1)


def _free_placement(model: mujoco.MjModel, idx: HumanoidIndex, clip: MotionClip) -> MotionClip:
    """Place a clip where no frame of it touches anything but the floor (search a grid of starts)."""
    data = mujoco.MjData(model)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    others = np.setdiff1d(np.arange(model.ngeom), np.append(idx.geoms, floor))
    if others.size == 0:
        return clip
    mujoco.mj_kinematics(model, data)
    lo = data.geom_xpos[others, :2].min(axis=0)
    hi = data.geom_xpos[others, :2].max(axis=0)
    walled = any((mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("wall_") for g in others)
    if not walled:  # open scene: search around the furniture too
        lo, hi = lo - _OPEN_MARGIN, hi + _OPEN_MARGIN
    xs, ys = np.arange(lo[0], hi[0], _GRID_STEP), np.arange(lo[1], hi[1], _GRID_STEP)
    center = (lo + hi) / 2
    candidates = sorted(((x, y) for x in xs for y in ys), key=lambda p: np.hypot(p[0] - center[0], p[1] - center[1]))
    frames = np.linspace(0, clip.n_frames - 1, min(clip.n_frames, 16)).astype(int)
    for x, y in candidates:
        for yaw in np.arange(4) * np.pi / 2 + np.arctan2(center[1] - y, center[0] - x):
            placed = place_clip(clip, x, y, yaw)
            if all(_touches_only_floor(model, data, idx, placed.qpos[f], floor) for f in frames):
                return placed
    raise ScenesitError("no free floor space in the scene for this clip: try it without --scene")


def _touches_only_floor(model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex,
                        qpos: np.ndarray, floor: int) -> bool:
    data.qpos[:] = model.qpos0
    data.qpos[idx.root_qpos:idx.root_qpos + ROOT_NQ] = qpos[:ROOT_NQ]
    data.qpos[idx.qpos] = qpos[ROOT_NQ:]
    mujoco.mj_fwdPosition(model, data)
    mine = set(idx.geoms.tolist())
    for c in data.contact[: data.ncon]:
        pair = {int(c.geom1), int(c.geom2)}
        if pair & mine and floor not in pair and c.dist < 0.0:
            return False
    return True


def play_clip(clip: str | MotionClip, out: str | os.PathLike, *, scene: str | os.PathLike | None = None) -> PlayResult:
    """Play a clip kinematically and write a run folder.

    Args:
        clip: a shipped clip name, a .bvh path, or a ``MotionClip``.
        out: the run folder to write (replaced atomically).
        scene: a scene folder (``build-scene``); None: an empty floor.

    Returns:
        What was written.

    Raises:
        InputError: unknown clip, bad BVH, bad scene folder.
        NoSeatsError: ``sit`` in a scene without seats.
    """
    motion, note = resolve_clip(clip) if isinstance(clip, str) else (clip, None)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is an existing file, not a folder")
    seat: Seat | None = None
    seats_doc: SeatsDocument | None = None
    if scene is not None:
        from scenesit.sim.scene_io import load_scene
        spec, seats_doc = load_scene(scene)
        if motion.name == "sit":
            if not seats_doc.seats:
                raise NoSeatsError(f"{scene} has no seats to sit on")
            seat = seats_doc.seats[0]
            motion = _sit_clip_for(seat, motion)
    else:
        spec = floor_spec()
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    idx = HumanoidIndex.from_model(model, prefix)
    if scene is not None and seat is None:
        motion = _free_placement(model, idx, motion)
    qpos = np.tile(model.qpos0, (motion.n_frames, 1))
    qpos[:, idx.root_qpos:idx.root_qpos + ROOT_NQ] = motion.qpos[:, :ROOT_NQ]
    qpos[:, idx.qpos] = motion.qpos[:, ROOT_NQ:]
    traj = Trajectory(qpos=qpos, time=motion.times, fps=motion.fps)
    min_dist = None
    if seat is not None:
        min_dist = float(np.min(np.linalg.norm(motion.qpos[:, :3] - seat.center, axis=1)))
    result = _result(motion, seat, min_dist)
    with atomic_dir(out) as tmp:
        if scene is not None:
            shutil.copytree(Path(scene) / "meshes", tmp / "meshes")
            spec.meshdir = "meshes"
            seats_doc.save(tmp / "seats.json")
        (tmp / "scene.xml").write_text(spec.to_xml())
        traj.save(tmp / "trajectory.npz")
        (tmp / "result.json").write_text(json.dumps(result, indent=1) + "\n")
        try:
            mujoco.MjModel.from_xml_path(str(tmp / "scene.xml"))
        except ValueError as exc:
            raise ScenesitError(f"the run's scene.xml does not load on its own: {exc}") from exc
    return PlayResult(out, motion.name, motion.n_frames, motion.duration, None if seat is None else seat.id, min_dist,
                      note)


def _result(motion: MotionClip, seat: Seat | None, min_dist: float | None) -> dict:
    """``result.json``: one person, kinematic (no physics, so no success claim), with the clip's checks."""
    from scenesit.motion.checks import check_clip
    seat_height = float(seat.center[2]) if seat is not None else (0.45 if motion.name == "sit" else None)
    checks = check_clip(motion, seat_height=seat_height, check_com=motion.name == "sit")
    person = {"seat": None if seat is None else seat.id, "success": False, "kinematic": True,
              "min_dist": None if min_dist is None else round(min_dist, 4),
              "time_to_sit": checks.seat_contact_time if seat is not None else None,
              "subtasks": [motion.name], "checks": checks.to_json()}
    return {"clip": motion.name, "fps": motion.fps, "frames": motion.n_frames, "kinematic": True, "people": [person]}
