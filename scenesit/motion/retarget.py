"""Retarget a BVH (CMU, Mixamo, SMPL-style, Daz/Poser, or our own export) onto our humanoid.

1. Map joints by name (namespaces, case, ``_`` and side prefixes/suffixes ignored): the root is
   the pelvis, ``LeftUpLeg``/``lThigh``/``L_Hip`` the thigh, ``LeftLeg``/``lShin``/``L_Knee``
   the shin, ... The torso is the joint where both arms branch off (CMU ``Spine1``, Mixamo
   ``Spine2``). Joints that map to nothing (fingers, clavicles, toes, neck) are ignored, noted
   in the report; a file without both legs is refused.
2. Axes: the file's up, left and forward come from its rest pose (hips to torso; right to left
   hip), so Y-up or Z-up files both work. A rest pose that is no standing skeleton (every
   bone's offset along one axis, as Bandai-Namco-style files with 6 channels on every joint
   have: the "rest" is a straight line, hips below the feet) is not used: the posed skeleton
   of the first frame is, its up the file axis nearest to feet-to-hips, its bones' directions
   read in each joint's own frame.
3. Rotations: each mapped body takes the file joint's *world* rotation, corrected by the rest
   pose difference of its bone (e.g. a T-pose arm against our arms-down zero pose); the local
   rotation against its parent is then split into our hinge axes (rotations our joints lack are
   dropped) and clamped to our joint limits.
4. Scale: from the hip height (hips above the lowest foot point) against ours, in the rest
   pose or, when that is unusable, in the first frame.
5. Foot contacts (not for our own skeleton, which is already physical): frames where a foot is
   low and slow are pinned flat to the floor at the contact's mean place by leg IK, with short
   blends in and out, after the body is lowered or raised onto the floor.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.motion.bvh import Bvh, read_bvh
from scenesit.motion.clip import MotionClip
from scenesit.motion.rotations import decompose, mat_to_quat
from scenesit.sim import humanoid_constants as hc
from scenesit.sim.humanoid import standing_angles

_ZERO_POSE_PELVIS_HEIGHT = hc.HIP_DROP + hc.THIGH_LENGTH + hc.SHIN_LENGTH + hc.ANKLE_HEIGHT
"""Our pelvis height in the zero pose (straight legs, soles on the floor), metres."""

# Name bases (after the side is split off), best first.
_SIDE_BASES: dict[str, tuple[str, ...]] = {
    "thigh": ("upleg", "thigh", "upperleg", "hip", "femur"),
    "shin": ("leg", "shin", "knee", "lowerleg", "calf", "lowleg", "tibia"),
    "foot": ("foot", "ankle"),
    "toe": ("toebase", "toe", "toes", "ball"),
    "upper_arm": ("arm", "upperarm", "shldr", "humerus", "shoulder"),
    "lower_arm": ("forearm", "lowerarm", "elbow", "lowarm", "radius"),
    "hand": ("hand", "wrist"),
}
_ALL_BASES = {b for bases in _SIDE_BASES.values() for b in bases}
_PARENT = {b.name: b.parent for b in hc.BODIES}
_BONE_CHILD = {"thigh": "shin", "shin": "foot", "foot": "toe", "upper_arm": "lower_arm", "lower_arm": "hand"}
_OUR_BONE = {"thigh": (0, 0, -1), "shin": (0, 0, -1), "foot": (hc.FOOT_TOE, 0, -hc.ANKLE_HEIGHT),
             "upper_arm": (0, 0, -1), "lower_arm": (0, 0, -1), "torso": (0, 0, 1)}
"""Bone directions of our zero pose, our frame (each body's origin toward its child)."""


@dataclass(frozen=True)
class RetargetReport:
    """How a BVH was mapped.

    Attributes:
        mapped: our body name -> the file's joint name.
        ignored: file joints that drive nothing of ours.
        scale: metres per file unit.
        own_skeleton: the file is one of our own exports (no contact fix needed).
        pinned_frames: frames where foot-contact IK ran.
    """

    mapped: dict[str, str]
    ignored: tuple[str, ...]
    scale: float
    own_skeleton: bool
    pinned_frames: int

    def note(self) -> str:
        """One line for the user about what was ignored."""
        if not self.ignored:
            return f"all {len(self.mapped)} mapped joints used"
        shown = ", ".join(self.ignored[:6]) + (" ..." if len(self.ignored) > 6 else "")
        return f"mapped {len(self.mapped)} joints; ignored {len(self.ignored)} ({shown})"


def _norm(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.split(":")[-1].split("|")[-1].lower())


def _classify(name: str) -> tuple[str | None, str]:
    """(side or None, base) of a joint name."""
    n = _norm(name)
    for side in ("left", "right"):
        if n.startswith(side) and n[len(side):] in _ALL_BASES:
            return side, n[len(side):]
        if n.endswith(side) and n[: -len(side)] in _ALL_BASES:
            return side, n[: -len(side)]
    for letter, side in (("l", "left"), ("r", "right")):
        if n.startswith(letter) and n[1:] in _ALL_BASES:
            return side, n[1:]
        if n.endswith(letter) and n[:-1] in _ALL_BASES:
            return side, n[:-1]
    return None, n


def map_joints(bvh: Bvh) -> dict[str, int]:
    """Our body (and ``<side>_toe``/``<side>_hand`` helpers) -> index of the file joint driving it.

    Raises:
        InputError: the file has no left and right thigh and shin.
    """
    found: dict[str, tuple[int, int]] = {}   # key -> (priority, joint index)
    for j, joint in enumerate(bvh.joints):
        side, base = _classify(joint.name)
        if side is None:
            continue
        for part, bases in _SIDE_BASES.items():
            if base in bases:
                key, rank = f"{side}_{part}", bases.index(base)
                if key not in found or rank < found[key][0]:
                    found[key] = (rank, j)
    mapping = {k: j for k, (_, j) in found.items()}
    mapping["pelvis"] = next(j for j, joint in enumerate(bvh.joints) if joint.parent < 0)
    missing = [k for k in ("left_thigh", "right_thigh", "left_shin", "right_shin") if k not in mapping]
    if missing:
        names = ", ".join(j.name for j in bvh.joints[:8])
        raise InputError(f"BVH has no mappable legs (missing {', '.join(missing)}; need joints like "
                         f"LeftUpLeg/LeftLeg or lThigh/lShin); its joints: {names} ...")
    torso = _branch_joint(bvh, [mapping.get("left_upper_arm"), mapping.get("right_upper_arm")], mapping["pelvis"])
    if torso is not None:
        mapping["torso"] = torso
    heads = [j for j, joint in enumerate(bvh.joints) if _norm(joint.name) == "head"]
    if heads:
        mapping["head"] = heads[0]
    return mapping


def _ancestors(bvh: Bvh, j: int) -> list[int]:
    out = []
    while j >= 0:
        out.append(j)
        j = bvh.joints[j].parent
    return out


def _branch_joint(bvh: Bvh, arms: list[int | None], root: int) -> int | None:
    """The deepest common ancestor of both upper arms (the chest), or None."""
    if None in arms:
        return None
    a, b = (_ancestors(bvh, arm)[1:] for arm in arms)
    common = [j for j in a if j in b]
    return common[0] if common and common[0] != root else None


def _min_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, 3) smallest rotation taking direction ``a`` onto direction ``b``."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(a @ b)
    if c < -1 + 1e-12:
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def _file_axes(bvh: Bvh, mapping: dict[str, int], rest: np.ndarray) -> np.ndarray:
    """(3, 3) linear map from file axes to ours (rows: the file's forward, left, up)."""
    top = mapping.get("torso", mapping.get("head"))
    up = rest[top] - rest[mapping["pelvis"]] if top is not None else None
    if up is None or np.linalg.norm(up) < 1e-9:   # no spine: legs point down
        up = rest[mapping["pelvis"]] - (rest[mapping["left_shin"]] + rest[mapping["right_shin"]]) / 2
    return _axes_from(up, rest[mapping["left_thigh"]] - rest[mapping["right_thigh"]])


def _axes_from(up: np.ndarray, left: np.ndarray) -> np.ndarray:
    up = up / np.linalg.norm(up)
    left = left - (left @ up) * up
    left /= np.linalg.norm(left)
    return np.stack([np.cross(left, up), left, up])


def _hip_height(bvh: Bvh, mapping: dict[str, int], pos: np.ndarray, up: np.ndarray) -> float:
    """Height of the hips above the lowest foot point along unit ``up``, file units (joints at ``pos``)."""
    feet = [mapping[k] for k in ("left_foot", "right_foot", "left_toe", "right_toe") if k in mapping]
    low = [pos[j] for j in feet] + [pos[mapping[k]] for k in ("left_shin", "right_shin")]
    return float(up @ pos[mapping["pelvis"]]) - min(float(up @ p) for p in low)


def _rest_usable(bvh: Bvh, mapping: dict[str, int], rest: np.ndarray) -> bool:
    """Whether the rest pose stands: hips well above the feet, the two hips apart."""
    size = float(np.ptp(rest, axis=0).max())
    hips = np.linalg.norm(rest[mapping["left_thigh"]] - rest[mapping["right_thigh"]])
    if size <= 0 or hips < 1e-6 * size:
        return False
    return _hip_height(bvh, mapping, rest, _file_axes(bvh, mapping, rest)[2]) > 0.25 * size


def _posed_axes(bvh: Bvh, mapping: dict[str, int], pos: np.ndarray) -> np.ndarray:
    """File axes from a posed skeleton: up the file axis nearest to feet-to-hips, left across the hips."""
    feet = [pos[mapping[k]] for k in ("left_shin", "right_shin")]
    rise = pos[mapping["pelvis"]] - np.mean(feet, axis=0)
    if np.linalg.norm(rise) < 1e-9:
        raise InputError("BVH has no usable skeleton: neither its rest pose nor its first frame has the hips "
                         "above the feet")
    k = int(np.argmax(np.abs(rise)))
    up = np.sign(rise[k]) * np.eye(3)[k]
    left = pos[mapping["left_thigh"]] - pos[mapping["right_thigh"]]
    if np.linalg.norm(left - (left @ up) * up) < 1e-9:
        raise InputError("BVH has no usable skeleton: its left and right hips coincide in the first frame")
    return _axes_from(up, left)


def _bone(bvh: Bvh, rest: np.ndarray, mapping: dict[str, int], body: str,
          frame_rot: np.ndarray | None = None) -> np.ndarray | None:
    """Direction of the bone a mapped body drives (toward its mapped child), in its joint's own
    frame: read off the rest pose (``rest``, rotations zero), or off a posed frame (``rest`` its
    joint positions and ``frame_rot`` (J, 3, 3) its world rotations)."""
    j = mapping[body]
    if body == "torso":
        child = mapping.get("head")
    else:
        side, part = body.split("_", 1)
        child = mapping.get(f"{side}_{_BONE_CHILD[part]}")
    if child is not None:
        d = rest[child] - rest[j]
        return d if frame_rot is None else frame_rot[j].T @ d
    if body == "torso":
        return None
    end = bvh.joints[j].end_site
    return end if end is not None and np.linalg.norm(end) > 1e-9 else None


def _leg_scale(mapping: dict[str, int], pos: np.ndarray, conv: np.ndarray) -> float:
    """Metres per file unit from a posed skeleton: its thigh + shin bone lengths against ours
    (pose-invariant, unlike the hip height of a walking frame, knees bent)."""
    if _hip_height_simple(mapping, pos, conv[2]) <= 1e-9:
        raise InputError("BVH has no usable skeleton: its hips are at or below its feet in the rest pose and in "
                         "the first frame: cannot find its scale")
    legs = [np.linalg.norm(pos[mapping[f"{s}_thigh"]] - pos[mapping[f"{s}_shin"]])
            + np.linalg.norm(pos[mapping[f"{s}_shin"]] - pos[mapping[f"{s}_foot"]])
            for s in ("left", "right") if f"{s}_foot" in mapping]
    if not legs or min(legs) <= 1e-9:
        raise InputError("BVH has no usable skeleton: its legs have no length in the first frame")
    return (hc.THIGH_LENGTH + hc.SHIN_LENGTH) / float(np.mean(legs))


def _hip_height_simple(mapping: dict[str, int], pos: np.ndarray, up: np.ndarray) -> float:
    return float(up @ pos[mapping["pelvis"]]) - min(float(up @ pos[mapping[k]]) for k in ("left_shin", "right_shin"))


def _scale(bvh: Bvh, mapping: dict[str, int], rest: np.ndarray, conv: np.ndarray,
           frame_rot: np.ndarray | None = None) -> float:
    """Metres per file unit, from the hip height above the lowest foot point (joints at ``rest``;
    ``frame_rot`` (J, 3, 3) their world rotations when it is a posed frame)."""
    feet = [mapping[k] for k in ("left_foot", "right_foot", "left_toe", "right_toe") if k in mapping]
    low = [rest[j] + (0.0 if bvh.joints[j].end_site is None else bvh.joints[j].end_site if frame_rot is None
                      else frame_rot[j] @ bvh.joints[j].end_site) for j in feet]
    low += [rest[mapping[k]] for k in ("left_shin", "right_shin")]
    hip_height = float(conv[2] @ rest[mapping["pelvis"]]) - min(float(conv[2] @ p) for p in low)
    if hip_height <= 1e-9:
        raise InputError("BVH has no usable skeleton: its hips are at or below its feet in the rest pose and in "
                         "the first frame: cannot find its scale")
    return _ZERO_POSE_PELVIS_HEIGHT / hip_height


def _world_rotations(bvh: Bvh, mapping: dict[str, int], rest: np.ndarray, conv: np.ndarray,
                     rot_g: np.ndarray, frame_rot: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Our body -> (F, 3, 3) world rotation, our frame, for every mapped body (reference-pose
    bones aligned; the reference is the rest pose, or the posed frame whose rotations are ``frame_rot``)."""
    world = {}
    for body in ["pelvis"] + [b.name for b in hc.BODIES[1:] if b.name in mapping]:
        fix = np.eye(3)
        d0 = _bone(bvh, rest, mapping, body, frame_rot) if body not in ("pelvis", "head") else None
        if d0 is not None:
            part = body if body == "torso" else body.split("_", 1)[1]
            fix = _min_rotation(conv @ d0, np.array(_OUR_BONE[part], dtype=float)).T
        world[body] = conv @ rot_g[:, mapping[body]] @ conv.T @ fix
    return world


def _joint_angles(world: dict[str, np.ndarray], n_frames: int) -> np.ndarray:
    """(F, 21) joint angles from body world rotations (unmapped bodies keep the standing pose), radians."""
    angles = np.tile(standing_angles(), (n_frames, 1))
    for body in world:
        joints = [(k, j) for k, j in enumerate(hc.JOINTS) if j.body == body]
        if body == "pelvis" or not joints:
            continue
        parent = _PARENT[body]
        while parent not in world:   # an unmapped parent turns with its own parent
            parent = _PARENT[parent]
        local = np.swapaxes(world[parent], 1, 2) @ world[body]
        vals = decompose(local, [np.array(j.axis) for _, j in joints], [j.range for _, j in joints])
        for c, (k, j) in enumerate(joints):
            angles[:, k] = np.clip(vals[:, c], *j.range)
    return angles


def retarget(bvh: Bvh, *, name: str = "bvh", fix_contacts: bool | None = None) -> tuple[MotionClip, RetargetReport]:
    """Retarget a parsed BVH to our humanoid.

    Args:
        bvh: the parsed file.
        name: the clip's name.
        fix_contacts: pin feet in contact by IK; default: yes unless the file is our own skeleton.

    Returns:
        (clip at the file's frame rate, report).

    Raises:
        InputError: no mappable legs, or no usable skeleton (the hips not above the feet
            in the rest pose nor in the first frame).
    """
    mapping = map_joints(bvh)
    rest = bvh.rest_positions()
    rot_g, pos_g = bvh.global_transforms()                        # (F, J, 3, 3), (F, J, 3)
    frame_rot = None
    if _rest_usable(bvh, mapping, rest):
        conv = _file_axes(bvh, mapping, rest)
    else:  # no standing rest pose (bones all along one axis): the first frame's posed skeleton
        rest, frame_rot = pos_g[0], rot_g[0]
        conv = _posed_axes(bvh, mapping, rest)
    scale = _scale(bvh, mapping, rest, conv, frame_rot) if frame_rot is None else _leg_scale(mapping, rest, conv)
    world = _world_rotations(bvh, mapping, rest, conv, rot_g, frame_rot)
    # The file's floor is its up = 0 plane (CMU, Mixamo); contact fixing corrects a floor elsewhere.
    root_pos = scale * pos_g[:, mapping["pelvis"]] @ conv.T
    qpos = np.hstack([root_pos, mat_to_quat(world["pelvis"]), _joint_angles(world, bvh.frames.shape[0])])
    own = all(b.name in {j.name for j in bvh.joints} for b in hc.BODIES)
    clip = MotionClip(name, bvh.fps, hc.JOINT_NAMES, qpos if len(qpos) > 1 else np.vstack([qpos, qpos]))
    pinned = 0
    if fix_contacts if fix_contacts is not None else not own:
        clip, pinned = fix_foot_contacts(clip)
    used = set(mapping.values())
    ignored = tuple(j.name for k, j in enumerate(bvh.joints) if k not in used)
    names = {k: bvh.joints[j].name for k, j in mapping.items()}
    return clip, RetargetReport(names, ignored, scale, own, pinned)


def import_bvh(path: str | os.PathLike, *, fix_contacts: bool | None = None) -> MotionClip:
    """Read and retarget a BVH file (see ``retarget``); the clip is named after the file.

    Raises:
        InputError: the file is missing or malformed, or has no mappable legs.
    """
    return retarget(read_bvh(path), name=Path(path).stem, fix_contacts=fix_contacts)[0]


@dataclass(frozen=True)
class ContactParams:
    """Foot-contact detection and pinning."""

    height: float = 0.03     # m, lowest sole point at most this high
    speed: float = 0.5       # m/s, horizontal speed of the sole centre at most this
    min_frames: int = 3      # shorter contacts are ignored
    blend: float = 0.15      # s, to fade the correction out after a contact
    touching: float = 0.005  # m, sole corners this close to the lowest one carry the weight


def fix_foot_contacts(clip: MotionClip, params: ContactParams = ContactParams()) -> tuple[MotionClip, int]:
    """Put the body on the floor and stop feet in contact from sliding or sinking, by leg IK.

    During a contact, each frame's horizontal motion of the sole corners carrying the weight is
    cancelled (accumulated into an offset of the foot, faded out over ``blend`` after the
    contact), and the lowest corner is put on the floor; the foot keeps its orientation, so heel
    and toe rolls survive.

    Returns:
        (fixed clip, number of frames the IK ran on).
    """
    from scenesit.motion.kinematics import FootTarget, HumanoidKinematics
    kin = HumanoidKinematics()
    qpos = clip.qpos.copy()
    corners, feet = [], []
    for q in qpos:
        kin.forward(q)
        corners.append(kin.sole_corners())
        feet.append([kin.foot_pose(f) for f in (0, 1)])
    corners = np.array(corners)                                        # (T, 2, 4, 3)
    floor = np.percentile(corners[..., 2].min(axis=(1, 2)), 10)       # the floor under the lowest steps
    qpos[:, 2] -= floor
    corners[..., 2] -= floor
    low = corners[..., 2].min(axis=2)                                  # (T, 2)
    speed = np.linalg.norm(np.gradient(corners[..., :2].mean(axis=2), axis=0), axis=-1) * clip.fps  # sole centre
    contact = (low < params.height) & (speed < params.speed)
    n_blend = max(1, int(round(params.blend * clip.fps)))
    offset = np.zeros((clip.n_frames, 2, 3))
    active = np.zeros((clip.n_frames, 2), bool)
    for foot in (0, 1):
        for a, b in _runs(contact[:, foot], params.min_frames):
            delta = np.zeros(2)
            for t in range(a, b):
                if t > a:
                    bearing = (corners[t, foot, :, 2] < low[t, foot] + params.touching) & \
                              (corners[t - 1, foot, :, 2] < low[t - 1, foot] + params.touching)
                    if bearing.any():
                        delta -= (corners[t, foot, bearing, :2] - corners[t - 1, foot, bearing, :2]).mean(axis=0)
                offset[t, foot, :2] = delta
                offset[t, foot, 2] = -low[t, foot]
                active[t, foot] = True
            for k, t in enumerate(range(b, min(clip.n_frames, b + n_blend))):
                if contact[t, foot]:
                    break
                w = 1.0 - (k + 1) / (n_blend + 1)
                offset[t, foot] = w * np.append(delta, 0.0) + offset[t, foot] * (1 - w)
                active[t, foot] = True
    pinned = 0
    for t in np.flatnonzero(active.any(axis=1)):
        targets = {}
        for foot in (0, 1):
            raw = feet[t][foot]
            targets[foot] = FootTarget(raw.pos + [0.0, 0.0, -floor] + offset[t, foot], raw.quat)
        qpos[t] = kin.solve(qpos[t], feet=targets)
        pinned += 1
    return MotionClip(clip.name, clip.fps, clip.joint_names, qpos, loop=clip.loop), pinned


def _runs(flags: np.ndarray, min_len: int) -> list[tuple[int, int]]:
    """[start, end) index ranges where ``flags`` is True for at least ``min_len`` frames."""
    out, start = [], None
    for i, f in enumerate(list(flags) + [False]):
        if f and start is None:
            start = i
        elif not f and start is not None:
            if i - start >= min_len:
                out.append((start, i))
            start = None
    return out
