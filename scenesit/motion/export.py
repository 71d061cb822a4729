"""BVH export of our humanoid's motion (one file per person), for Blender or MotionBuilder.

The file's skeleton is ours: one BVH joint per body (named as in ``humanoid_constants.BODIES``),
in the BVH convention most tools expect: **Y up, the character facing +Z, X to its left**
(ours is Z up, facing +X, Y left; ``_P`` maps one to the other). The root has 6 channels
(position, then yaw-pitch-roll as ``Yrotation Xrotation Zrotation``); every other joint has 3
rotation channels: its own hinges first, in our order, then the unused axes (always 0), so each
channel value is one of our joint angles in degrees.
"""
from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from scenesit.errors import InputError
from scenesit.motion.bvh import Bvh, BvhJoint, write_bvh
from scenesit.motion.clip import ROOT_NQ, MotionClip
from scenesit.motion.rotations import quat_to_mat
from scenesit.schema import Trajectory
from scenesit.sim import humanoid_constants as hc

_P = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""(3, 3) rotation, linear: our frame (x forward, y left, z up) -> BVH frame (x left, y up, z forward)."""
UNITS = {"m": 1.0, "cm": 100.0}
"""BVH length units: metres (Blender's default scale) or centimetres (MotionBuilder)."""
_AXIS_NAMES = ("Xrotation", "Yrotation", "Zrotation")


def _end_site(body: str) -> np.ndarray | None:
    """Our-frame offset (m) of a leaf body's end site: head top, hand, toe."""
    if body == "head":
        return np.array([0.0, 0.0, hc.HEAD_RADIUS])
    if body.endswith("lower_arm"):
        return np.array([0.0, 0.0, -(hc.LOWER_ARM_LENGTH + hc.HAND_RADIUS)])
    if body.endswith("foot"):
        return np.array([hc.FOOT_TOE, 0.0, -hc.ANKLE_HEIGHT])
    return None


def _body_channels(body: str) -> tuple[list[str], list[int]]:
    """BVH rotation channels of one body and, per channel, the index in ``JOINT_NAMES`` (-1: unused)."""
    joints = [(k, j) for k, j in enumerate(hc.JOINTS) if j.body == body]
    used = [int(np.argmax(_P @ np.array(j.axis))) for _, j in joints]
    order = used + [a for a in range(3) if a not in used]
    index = [k for k, _ in joints] + [-1] * (3 - len(joints))
    return [_AXIS_NAMES[a] for a in order], index


def skeleton(units: str = "m") -> list[BvhJoint]:
    """Our humanoid as BVH joints (rest pose = zero joint angles), in depth-first order."""
    if units not in UNITS:
        raise InputError(f"BVH units should be one of {sorted(UNITS)}: got {units!r}")
    scale = UNITS[units]
    names = [b.name for b in hc.BODIES]
    out = []
    for b in hc.BODIES:
        end = _end_site(b.name)
        channels = ["Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"] if not b.parent \
            else _body_channels(b.name)[0]
        out.append(BvhJoint(b.name, names.index(b.parent) if b.parent else -1, scale * _P @ np.array(b.pos),
                            tuple(channels), None if end is None else scale * _P @ end))
    return out


def clip_to_bvh(clip: MotionClip, *, units: str = "m") -> Bvh:
    """A BVH of a clip of our humanoid (``clip.joint_names`` must be ours, in order).

    Raises:
        InputError: the clip's joints are not our humanoid's.
    """
    if tuple(clip.joint_names) != hc.JOINT_NAMES:
        raise InputError(f"clip {clip.name!r} is not of our humanoid: its joints are {list(clip.joint_names)[:4]}...")
    joints = skeleton(units)
    cols = []
    rot_bvh = _P @ quat_to_mat(clip.qpos[:, 3:7]) @ _P.T
    cols.append(UNITS[units] * clip.qpos[:, :3] @ _P.T)
    cols.append(np.degrees(Rotation.from_matrix(rot_bvh).as_euler("YXZ")))
    for b in hc.BODIES[1:]:
        _, index = _body_channels(b.name)
        cols.append(np.stack([np.degrees(clip.qpos[:, ROOT_NQ + k]) if k >= 0 else np.zeros(clip.n_frames)
                              for k in index], axis=1))
    return Bvh(joints, 1.0 / clip.fps, np.hstack(cols))


def humanoid_prefixes(model: mujoco.MjModel) -> list[str]:
    """Prefixes of the humanoids in a model (``h0_``, ``h1_``, ...), found by their root joints."""
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in range(model.njnt)]
    return [n[: -len("root")] for n in names if n.endswith("root") and model.jnt_type[names.index(n)] == 0]


def trajectory_clip(traj: Trajectory, model: mujoco.MjModel, prefix: str) -> MotionClip:
    """One humanoid's motion out of a whole-model trajectory.

    Raises:
        InputError: the trajectory does not match the model, or no humanoid has that prefix.
    """
    from scenesit.sim.humanoid import HumanoidIndex
    traj.check_model(model.nq)
    try:
        idx = HumanoidIndex.from_model(model, prefix)
    except ValueError as exc:
        raise InputError(str(exc)) from exc
    qpos = np.hstack([traj.qpos[:, idx.root_qpos:idx.root_qpos + ROOT_NQ], traj.qpos[:, idx.qpos]])
    if qpos.shape[0] < 2:
        qpos = np.vstack([qpos, qpos])
    return MotionClip(prefix.rstrip("_") or "person", traj.fps, hc.JOINT_NAMES, qpos)


def export_run_bvh(run: str | os.PathLike, out_dir: str | os.PathLike, *, units: str = "m") -> list[Path]:
    """Write ``out_dir/<prefix>.bvh`` for every humanoid of a run folder (scene.xml + trajectory.npz).

    Raises:
        InputError: not a run folder, or its trajectory does not match its scene.
    """
    run = Path(run)
    try:
        model = mujoco.MjModel.from_xml_path(str(run / "scene.xml"))
    except ValueError as exc:
        raise InputError(f"{run} is not a run folder with a loadable scene.xml: {str(exc).splitlines()[0]}") from exc
    traj = Trajectory.load(run / "trajectory.npz")
    paths = []
    for prefix in humanoid_prefixes(model):
        path = Path(out_dir) / f"{prefix.rstrip('_') or 'person'}.bvh"
        write_bvh(clip_to_bvh(trajectory_clip(traj, model, prefix), units=units), path)
        paths.append(path)
    if not paths:
        raise InputError(f"{run}/scene.xml holds no humanoid to export")
    return paths
