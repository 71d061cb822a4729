"""Fixtures of the motion tests: shipped clips, a kinematics model, CMU/Mixamo-style BVH text.

``foreign_bvh`` writes a motion of our humanoid as a *foreign* skeleton would store it: Y up,
CMU inch-like units, a T-pose rest (arms out to the sides), extra joints our body lacks
(hip joints, lower back, neck, clavicles, fingers), CMU's ``Zrotation Yrotation Xrotation``
channel order. Importing it must give back the motion.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from scenesit.motion.bvh import Bvh, BvhJoint, format_bvh
from scenesit.motion.clip import MotionClip
from scenesit.motion.kinematics import HumanoidKinematics
from scenesit.motion.library import CLIP_NAMES, load_clip
from scenesit.sim import humanoid_constants as hc

_P = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # ours -> file (Y up, Z forward, X left)
CMU_UNIT = 0.0254 / 0.45
"""Metres per CMU BVH unit."""

# (name, parent, offset in OUR axes (m), our body it stands for or None, end site (our axes) or None)
_CMU = [
    ("Hips", None, (0, 0, 0), "pelvis", None),
    ("LHipJoint", "Hips", (0, hc.HIP_HALF_WIDTH, -hc.HIP_DROP), None, None),
    ("LeftUpLeg", "LHipJoint", (0, 0, 0), "left_thigh", None),
    ("LeftLeg", "LeftUpLeg", (0, 0, -hc.THIGH_LENGTH), "left_shin", None),
    ("LeftFoot", "LeftLeg", (0, 0, -hc.SHIN_LENGTH), "left_foot", None),
    ("LeftToeBase", "LeftFoot", (hc.FOOT_TOE, 0, -hc.ANKLE_HEIGHT), None, (0.03, 0, 0)),
    ("RHipJoint", "Hips", (0, -hc.HIP_HALF_WIDTH, -hc.HIP_DROP), None, None),
    ("RightUpLeg", "RHipJoint", (0, 0, 0), "right_thigh", None),
    ("RightLeg", "RightUpLeg", (0, 0, -hc.THIGH_LENGTH), "right_shin", None),
    ("RightFoot", "RightLeg", (0, 0, -hc.SHIN_LENGTH), "right_foot", None),
    ("RightToeBase", "RightFoot", (hc.FOOT_TOE, 0, -hc.ANKLE_HEIGHT), None, (0.03, 0, 0)),
    ("LowerBack", "Hips", (0, 0, 0.05), None, None),
    ("Spine", "LowerBack", (0, 0, 0.05), None, None),
    ("Spine1", "Spine", (0, 0, 0.0), "torso", None),
    ("Neck", "Spine1", (0, 0, hc.SHOULDER_HEIGHT), None, None),
    ("Head", "Neck", (0, 0, hc.HEAD_HEIGHT - hc.SHOULDER_HEIGHT), "head", (0, 0, 0.1)),
    ("LeftShoulder", "Spine1", (0, 0.05, hc.SHOULDER_HEIGHT), None, None),
    ("LeftArm", "LeftShoulder", (0, hc.SHOULDER_HALF_WIDTH - 0.05, 0), "left_upper_arm", None),
    ("LeftForeArm", "LeftArm", (0, hc.UPPER_ARM_LENGTH, 0), "left_lower_arm", None),
    ("LeftHand", "LeftForeArm", (0, hc.LOWER_ARM_LENGTH, 0), None, None),
    ("LeftHandIndex1", "LeftHand", (0, 0.05, 0), None, (0, 0.03, 0)),
    ("RightShoulder", "Spine1", (0, -0.05, hc.SHOULDER_HEIGHT), None, None),
    ("RightArm", "RightShoulder", (0, -(hc.SHOULDER_HALF_WIDTH - 0.05), 0), "right_upper_arm", None),
    ("RightForeArm", "RightArm", (0, -hc.UPPER_ARM_LENGTH, 0), "right_lower_arm", None),
    ("RightHand", "RightForeArm", (0, -hc.LOWER_ARM_LENGTH, 0), None, None),
    ("RightHandIndex1", "RightHand", (0, -0.05, 0), None, (0, -0.03, 0)),
]
_BONE_CHILD = {"LeftUpLeg": "LeftLeg", "LeftLeg": "LeftFoot", "LeftFoot": "LeftToeBase",
               "RightUpLeg": "RightLeg", "RightLeg": "RightFoot", "RightFoot": "RightToeBase",
               "LeftArm": "LeftForeArm", "LeftForeArm": "LeftHand", "RightArm": "RightForeArm",
               "RightForeArm": "RightHand", "Spine1": "Head"}
_OUR_BONE = {"thigh": (0, 0, -1), "shin": (0, 0, -1), "foot": (hc.FOOT_TOE, 0, -hc.ANKLE_HEIGHT),
             "upper_arm": (0, 0, -1), "lower_arm": (0, 0, -1), "torso": (0, 0, 1)}


def _min_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(a @ b)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def foreign_bvh(clip: MotionClip, *, prefix: str = "", unit: float = CMU_UNIT) -> str:
    """BVH text of ``clip`` on a CMU-style skeleton (names prefixed by ``prefix``, e.g. ``mixamorig:``)."""
    kin = HumanoidKinematics()
    names = [j[0] for j in _CMU]
    rest_ours = {}
    for name, parent, off, _, _ in _CMU:
        rest_ours[name] = np.array(off, float) + (rest_ours[parent] if parent else 0.0)
    body_ids = {b.name: kin.model.body(kin.index.prefix + b.name).id for b in hc.BODIES}
    frames = []
    for q in clip.qpos:
        kin.forward(q)
        glob = {}
        row = list(_P @ q[:3] / unit)
        for name, parent, _, body, _ in _CMU:
            if body is None:
                glob[name] = glob[parent] if parent else np.eye(3)
            else:
                world = kin.data.xmat[body_ids[body]].reshape(3, 3)
                fix = np.eye(3)
                if name in _BONE_CHILD:
                    d0 = rest_ours[_BONE_CHILD[name]] - rest_ours[name]
                    part = "torso" if body == "torso" else body.split("_", 1)[1]
                    fix = _min_rotation(d0, np.array(_OUR_BONE[part], float)).T
                # retarget: world = C G C^T fix with C = P^T  =>  G = P world fix^T P^T
                glob[name] = _P @ world @ fix.T @ _P.T
            local = glob[name] if parent is None else glob[parent].T @ glob[name]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # T-pose arms sit at gimbal lock; any solution will do
                row += list(np.degrees(Rotation.from_matrix(local).as_euler("ZYX")))
        frames.append(row)
    joints = []
    for name, parent, off, _, end in _CMU:
        channels = ("Xposition", "Yposition", "Zposition") if parent is None else ()
        joints.append(BvhJoint(prefix + name, names.index(parent) if parent else -1, _P @ np.array(off, float) / unit,
                               channels + ("Zrotation", "Yrotation", "Xrotation"),
                               None if end is None else _P @ np.array(end, float) / unit))
    return format_bvh(Bvh(joints, 1.0 / clip.fps, np.array(frames)))


@pytest.fixture(scope="session")
def kin() -> HumanoidKinematics:
    """One kinematics model for the session."""
    return HumanoidKinematics()


@pytest.fixture(scope="session")
def clips() -> dict[str, MotionClip]:
    """The shipped clips by name."""
    return {name: load_clip(name) for name in CLIP_NAMES}


@pytest.fixture(scope="session")
def make_foreign_bvh():
    """``foreign_bvh``: BVH text of a clip on a CMU-style skeleton."""
    return foreign_bvh


def _box(lo, hi) -> np.ndarray:
    """(8, 3) corners of an axis-aligned box, metres."""
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], float)


@pytest.fixture(scope="session")
def chair_scene(tmp_path_factory):
    """A scene folder (build-scene layout) with four walls and one box chair facing -X, seat at 0.45 m.

    Returns:
        (scene folder, the seat).
    """
    from scenesit.schema import Seat, SceneObject, SeatsDocument
    from scenesit.sim.scene import SceneBody, build_scene_spec
    from scenesit.sim.scene_io import write_scene
    from scenesit.sim.walls import Wall
    cx, cy, h = 1.0, 0.5, 0.45
    seat_part = _box((cx - 0.22, cy - 0.22, 0.0), (cx + 0.22, cy + 0.22, h))
    back = _box((cx + 0.22, cy - 0.22, 0.0), (cx + 0.27, cy + 0.22, 0.95))
    walls = [Wall(np.array([0.0, 3.0, 1.25]), np.array([3.0, 0.05, 1.25]), 0.0),
             Wall(np.array([0.0, -3.0, 1.25]), np.array([3.0, 0.05, 1.25]), 0.0),
             Wall(np.array([3.0, 0.0, 1.25]), np.array([3.0, 0.05, 1.25]), np.pi / 2),
             Wall(np.array([-3.0, 0.0, 1.25]), np.array([3.0, 0.05, 1.25]), np.pi / 2)]
    spec = build_scene_spec([SceneBody("object_0", "chair", [seat_part, back])], walls=walls)
    seat = Seat(id=0, object_id=0, kind="chair", center=[cx, cy, h], forward=[-1, 0, 0], size=[0.44, 0.44],
                height=h, has_backrest=True)
    doc = SeatsDocument("test", seats=[seat],
                        objects=[SceneObject(0, "chair", [cx - 0.22, cy - 0.22, 0], [cx + 0.27, cy + 0.22, 0.95])])
    out = tmp_path_factory.mktemp("scene") / "chair"
    write_scene(spec, out, doc, {"test": True})
    return out, seat
