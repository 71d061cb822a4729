"""The humanoid's names, dimensions, joints and gains: the one authoritative table.

``scenesit.sim.humanoid`` builds the MuJoCo body from these numbers; motion clips, retargeting
and controllers read them from here. Nothing in this module imports MuJoCo.

Axis conventions
----------------
- Every body frame, in the standing reference pose with zero joint angles, is aligned with the
  pelvis frame: **x forward, y left, z up** (right-handed). At zero root rotation the humanoid
  faces world +X.
- Every hinge turns about +x (roll), +y (pitch) or +z (yaw) of its body frame, right-hand rule.
  Consequences for the signs (positive angle):

  ===========  =====================================================================
  pitch (y)    a segment hanging down (-z) swings **backward** (-x); a segment pointing
               up (+z) tips **forward**. So hip_y < 0 is flexion (thigh forward), knee > 0
               is flexion, ankle_y > 0 is plantarflexion (toes down), abdomen_y > 0 bends
               the trunk forward, shoulder_1 < 0 raises the arm forward, elbow < 0 flexes.
  roll (x)     a hanging segment swings toward **+y (left)**: right_hip_x < 0 abducts the
               right leg, left_hip_x > 0 abducts the left one; same for shoulder_2.
  yaw (z)      forward (+x) turns toward +y (left): right_hip_z > 0 is internal rotation.
  ===========  =====================================================================

- A body with several hinges (abdomen, hips, ankles, shoulders) rotates by
  ``R = R_1(q_1) @ R_2(q_2) @ ...`` in the order listed in ``JOINTS`` (intrinsic: each axis is
  in the frame already turned by the previous ones), as MuJoCo composes them.
- Mirroring left<->right is reflection through the sagittal plane ``y -> -y``. It maps
  ``R_x(a) -> R_x(-a)``, ``R_y(b) -> R_y(b)``, ``R_z(c) -> R_z(-c)``, and left and right list the
  same axes in the same order, so ``MIRROR`` is exact: ``q'[mirror_name] = sign * q[name]``.
  (For the root: position ``(x, y, z) -> (x, -y, z)``, quaternion ``(w, x, y, z) -> (w, -x, y, -z)``.)

Units: metres, kilograms, radians, N m / rad (kp), N m s / rad (kd), N m (torque).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

# ---------------------------------------------------------------- segment dimensions (metres)
HIP_HALF_WIDTH = 0.09
"""Lateral offset of each hip joint from the pelvis origin."""
HIP_DROP = 0.06
"""How far the hip joints sit below the pelvis origin."""
THIGH_LENGTH = 0.41
"""Hip joint to knee joint."""
SHIN_LENGTH = 0.41
"""Knee joint to ankle joint."""
ANKLE_HEIGHT = 0.08
"""Ankle joint above the sole."""
FOOT_HEEL = 0.06
"""Sole extends this far behind the ankle joint (-x)."""
FOOT_TOE = 0.20
"""Sole extends this far ahead of the ankle joint (+x)."""
FOOT_WIDTH = 0.10
"""Sole width (y)."""
FOOT_THICKNESS = 0.05
"""Height of the foot box (z), from the sole up."""
WAIST_HEIGHT = 0.10
"""Abdomen joints (torso origin) above the pelvis origin."""
SHOULDER_HEIGHT = 0.35
"""Shoulder joints above the torso origin."""
SHOULDER_HALF_WIDTH = 0.19
"""Lateral offset of each shoulder joint from the torso origin."""
HEAD_HEIGHT = 0.535
"""Head centre above the torso origin."""
HEAD_RADIUS = 0.105
UPPER_ARM_LENGTH = 0.29
"""Shoulder joint to elbow joint."""
LOWER_ARM_LENGTH = 0.25
"""Elbow joint to wrist (the hand sphere's centre is a radius beyond it)."""
HAND_RADIUS = 0.045

# ---------------------------------------------------------------- segment radii (metres)
PELVIS_RADIUS = 0.11
"""Pelvis capsule (lying along y). Its bottom is the lowest point of a seated body."""
PELVIS_HALF_LENGTH = 0.07
PELVIS_DROP = 0.03
"""Pelvis capsule axis below the pelvis origin."""
THIGH_RADIUS = 0.065
SHIN_RADIUS = 0.05
UPPER_ARM_RADIUS = 0.045
LOWER_ARM_RADIUS = 0.04
ABDOMEN_RADIUS = 0.10
CHEST_RADIUS = 0.11

# ---------------------------------------------------------------- masses (kg), de Leva-like shares of ~69 kg
BODY_MASS = {
    "pelvis": 7.7, "torso": 22.0, "head": 4.8,
    "right_thigh": 10.0, "right_shin": 3.0, "right_foot": 1.0,
    "left_thigh": 10.0, "left_shin": 3.0, "left_foot": 1.0,
    "right_upper_arm": 1.9, "right_lower_arm": 1.5,
    "left_upper_arm": 1.9, "left_lower_arm": 1.5,
}
TOTAL_MASS = sum(BODY_MASS.values())
"""Total mass, kg (69.3)."""


@dataclass(frozen=True)
class Body:
    """One rigid body of the tree.

    Attributes:
        name: body name (before any prefix).
        parent: parent body name ("" for the root, attached to the world by a free joint).
        pos: (3,) offset of this body's origin (its joint centre) in the parent frame, metres,
            in the zero pose.
    """

    name: str
    parent: str
    pos: tuple[float, float, float]


BODIES: tuple[Body, ...] = (
    Body("pelvis", "", (0.0, 0.0, 0.0)),
    Body("torso", "pelvis", (0.0, 0.0, WAIST_HEIGHT)),
    Body("head", "torso", (0.0, 0.0, HEAD_HEIGHT)),
    Body("right_upper_arm", "torso", (0.0, -SHOULDER_HALF_WIDTH, SHOULDER_HEIGHT)),
    Body("right_lower_arm", "right_upper_arm", (0.0, 0.0, -UPPER_ARM_LENGTH)),
    Body("left_upper_arm", "torso", (0.0, SHOULDER_HALF_WIDTH, SHOULDER_HEIGHT)),
    Body("left_lower_arm", "left_upper_arm", (0.0, 0.0, -UPPER_ARM_LENGTH)),
    Body("right_thigh", "pelvis", (0.0, -HIP_HALF_WIDTH, -HIP_DROP)),
    Body("right_shin", "right_thigh", (0.0, 0.0, -THIGH_LENGTH)),
    Body("right_foot", "right_shin", (0.0, 0.0, -SHIN_LENGTH)),
    Body("left_thigh", "pelvis", (0.0, HIP_HALF_WIDTH, -HIP_DROP)),
    Body("left_shin", "left_thigh", (0.0, 0.0, -THIGH_LENGTH)),
    Body("left_foot", "left_shin", (0.0, 0.0, -SHIN_LENGTH)),
)
"""The body tree, parents before children, in MuJoCo's depth-first body order."""

ROOT_BODY = "pelvis"
FOOT_BODIES = ("left_foot", "right_foot")
"""Order of the foot-contact flags in the proprioceptive feature: left, then right."""

# Geom names (before any prefix) that later stages refer to.
PELVIS_GEOM = "pelvis_geom"
"""The pelvis capsule; its contact with a seat defines a successful sit."""
FOOT_GEOMS = ("left_foot_geom", "right_foot_geom")
"""Foot boxes, in the order of ``FOOT_BODIES``."""

_X = (1.0, 0.0, 0.0)
_Y = (0.0, 1.0, 0.0)
_Z = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Joint:
    """One actuated hinge.

    Attributes:
        name: joint name (before any prefix); its actuator has the same name.
        body: the body it moves (relative to the body's parent).
        axis: (3,) unit axis in the body frame.
        range: (lo, hi) limits, radians; also the actuator's ctrlrange.
        kp: PD proportional gain, N m / rad.
        kd: PD derivative gain, N m s / rad.
        max_torque: actuator force limit, N m.
    """

    name: str
    body: str
    axis: tuple[float, float, float]
    range: tuple[float, float]
    kp: float
    kd: float
    max_torque: float


def _pd(kp: float) -> float:
    """Derivative gain for a proportional gain (DeepMimic-style kd = kp / 10)."""
    return kp / 10.0


# Limits are a healthy adult's range of motion, rounded; gains scale with the load each joint carries
# (the two ankle pitches together are stiffer than m g h = 69 kg * 9.81 * 0.88 m ~ 600 N m / rad of
# the whole body over the ankles, so PD alone holds a standing pose).
JOINTS: tuple[Joint, ...] = (
    Joint("abdomen_x", "torso", _X, (-0.6, 0.6), 400.0, _pd(400.0), 250.0),
    Joint("abdomen_y", "torso", _Y, (-0.5, 1.3), 400.0, _pd(400.0), 250.0),
    Joint("abdomen_z", "torso", _Z, (-0.8, 0.8), 300.0, _pd(300.0), 150.0),
    Joint("right_shoulder_1", "right_upper_arm", _Y, (-3.0, 1.0), 150.0, _pd(150.0), 80.0),
    Joint("right_shoulder_2", "right_upper_arm", _X, (-3.0, 0.5), 150.0, _pd(150.0), 80.0),
    Joint("right_elbow", "right_lower_arm", _Y, (-2.6, 0.05), 80.0, _pd(80.0), 50.0),
    Joint("left_shoulder_1", "left_upper_arm", _Y, (-3.0, 1.0), 150.0, _pd(150.0), 80.0),
    Joint("left_shoulder_2", "left_upper_arm", _X, (-0.5, 3.0), 150.0, _pd(150.0), 80.0),
    Joint("left_elbow", "left_lower_arm", _Y, (-2.6, 0.05), 80.0, _pd(80.0), 50.0),
    Joint("right_hip_x", "right_thigh", _X, (-0.8, 0.5), 500.0, _pd(500.0), 300.0),
    Joint("right_hip_y", "right_thigh", _Y, (-2.2, 0.5), 500.0, _pd(500.0), 300.0),
    Joint("right_hip_z", "right_thigh", _Z, (-0.8, 0.7), 300.0, _pd(300.0), 200.0),
    Joint("right_knee", "right_shin", _Y, (-0.05, 2.6), 500.0, _pd(500.0), 300.0),
    Joint("right_ankle_y", "right_foot", _Y, (-0.6, 0.9), 800.0, _pd(800.0), 250.0),
    Joint("right_ankle_x", "right_foot", _X, (-0.35, 0.5), 300.0, _pd(300.0), 150.0),
    Joint("left_hip_x", "left_thigh", _X, (-0.5, 0.8), 500.0, _pd(500.0), 300.0),
    Joint("left_hip_y", "left_thigh", _Y, (-2.2, 0.5), 500.0, _pd(500.0), 300.0),
    Joint("left_hip_z", "left_thigh", _Z, (-0.7, 0.8), 300.0, _pd(300.0), 200.0),
    Joint("left_knee", "left_shin", _Y, (-0.05, 2.6), 500.0, _pd(500.0), 300.0),
    Joint("left_ankle_y", "left_foot", _Y, (-0.6, 0.9), 800.0, _pd(800.0), 250.0),
    Joint("left_ankle_x", "left_foot", _X, (-0.5, 0.35), 300.0, _pd(300.0), 150.0),
)
"""The 21 actuated hinges in MuJoCo qpos order (= actuator order = feature order)."""

JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)
N_JOINTS = len(JOINTS)
"""21."""

ARMATURE = 0.02
"""Rotor inertia added to every hinge, kg m^2: keeps light distal joints stable at 240 Hz."""
JOINT_DAMPING = 1.0
"""Passive damping of every hinge, N m s / rad (on top of the PD's kd)."""
FRICTION = (1.0, 0.005, 0.0001)
"""Geom friction (sliding, torsional, rolling) of every humanoid geom."""
REST_DEPTH = 0.001
"""Placed poses (``standing_qpos``, ``sitting_qpos``) sink the soles or the pelvis this far into
their support, metres: about the depth a soft contact rests at, so contacts exist (and contact flags
read 1) from the first step instead of at the ambiguous distance 0."""


def _mirror_name(name: str) -> str:
    if name.startswith("right_"):
        return "left_" + name.removeprefix("right_")
    if name.startswith("left_"):
        return "right_" + name.removeprefix("left_")
    return name


def _mirror_sign(joint: Joint) -> float:
    # Reflection y -> -y flips rotations about x and z and keeps rotations about y.
    return 1.0 if joint.axis == _Y else -1.0


MIRROR: dict[str, tuple[str, float]] = {j.name: (_mirror_name(j.name), _mirror_sign(j)) for j in JOINTS}
"""joint name -> (mirrored joint name, sign): a mirrored pose has ``q[m] = sign * q[name]``."""

# ---------------------------------------------------------------- standing reference pose
KNEE_BEND = 0.1
"""Standing knee flexion, radians."""
STANDING_LEAN = 0.04
"""Standing forward lean of the legs, radians: the ankles sit this far (as an angle seen from the
hips) behind the hips, which puts the centre of mass over the middle of the feet, as in people."""
_HIP_PITCH = STANDING_LEAN - KNEE_BEND / 2
_ANKLE_PITCH = -STANDING_LEAN - KNEE_BEND / 2
STANDING_ANGLES: dict[str, float] = {
    # hip + knee + ankle pitch = 0: the pelvis is upright and the soles are flat.
    "right_hip_y": _HIP_PITCH, "right_knee": KNEE_BEND, "right_ankle_y": _ANKLE_PITCH,
    "left_hip_y": _HIP_PITCH, "left_knee": KNEE_BEND, "left_ankle_y": _ANKLE_PITCH,
    "right_shoulder_2": -0.15, "left_shoulder_2": 0.15,
    "right_elbow": -0.3, "left_elbow": -0.3,
}
"""Non-zero joint angles of the standing pose (every other joint is 0), radians."""
STANDING_PELVIS_HEIGHT = (HIP_DROP + THIGH_LENGTH * math.cos(_HIP_PITCH)
                          + SHIN_LENGTH * math.cos(_HIP_PITCH + KNEE_BEND) + ANKLE_HEIGHT)
"""Pelvis origin above the floor when the soles rest flat on it in the standing pose, metres (0.958)."""
HEIGHT = STANDING_PELVIS_HEIGHT + WAIST_HEIGHT + HEAD_HEIGHT + HEAD_RADIUS
"""Sole to top of head in the standing pose, metres (1.698)."""

# ---------------------------------------------------------------- sitting reference pose
SITTING_ANGLES: dict[str, float] = {
    # Thighs horizontal, shins vertical, soles flat; hands on the thighs.
    "right_hip_y": -math.pi / 2, "right_knee": math.pi / 2,
    "left_hip_y": -math.pi / 2, "left_knee": math.pi / 2,
    "right_shoulder_1": -0.4, "left_shoulder_1": -0.4,
    "right_shoulder_2": -0.1, "left_shoulder_2": 0.1,
    "right_elbow": -0.9, "left_elbow": -0.9,
}
"""Non-zero joint angles of the sitting pose (every other joint is 0), radians."""
SITTING_PELVIS_ABOVE_SEAT = PELVIS_DROP + PELVIS_RADIUS
"""Pelvis origin above the seat surface when the pelvis capsule rests on it, metres."""
