"""The 21-DoF humanoid as a MuJoCo model, built in code from ``humanoid_constants``.

- ``humanoid_spec()``: one humanoid, names without prefix, PD position actuators.
- ``floor_spec()``: an empty world (a floor plane, the physics options of every scene).
- ``add_humanoids(spec, n)``: attach ``n`` prefixed copies into a scene spec, standing.
- ``HumanoidIndex.from_model(model, prefix)``: every address the hot path needs, looked up once.
- ``standing_qpos()`` / ``sitting_qpos()`` / ``root_qpos()`` / ``set_pose()``: poses of one humanoid.

Contacts: every humanoid geom has ``conventions.CONTACT_HUMAN``, so it touches the world and dynamic
furniture and never itself or another humanoid; ``add_humanoids(..., collide=True)`` gives humanoid k
the bits of ``conventions.human_contact(k)`` instead, so people touch each other but not themselves.
The feet are boxes (flat, stable support); the pelvis capsule ``pelvis_geom`` is the lowest point
of a seated body, and its contact with a seat defines a successful sit.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from scenesit import conventions
from scenesit.conventions import yaw_quat
from scenesit.sim import humanoid_constants as hc

QPOS_SIZE = 7 + hc.N_JOINTS
"""Length of one humanoid's qpos block: root xyz (3), root quaternion wxyz (4), joint angles (21)."""

_ZERO_POSE_PELVIS_HEIGHT = hc.HIP_DROP + hc.THIGH_LENGTH + hc.SHIN_LENGTH + hc.ANKLE_HEIGHT
"""Pelvis height with every joint at 0 (straight legs) and the soles on the floor, metres."""

_RGBA_SKIN = (0.85, 0.65, 0.5, 1.0)
_RGBA_CLOTH = (0.25, 0.35, 0.6, 1.0)
_RGBA_SHOE = (0.15, 0.15, 0.15, 1.0)


@dataclass(frozen=True)
class _Geom:
    """One collision geom, before masses are assigned (sizes in metres, body frame)."""

    name: str
    type: mujoco.mjtGeom
    size: tuple[float, ...]
    fromto: tuple[float, ...] | None = None
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = _RGBA_CLOTH

    def volume(self) -> float:
        """Geom volume, cubic metres (used to share a body's mass among its geoms)."""
        if self.type == mujoco.mjtGeom.mjGEOM_SPHERE:
            return 4.0 / 3.0 * math.pi * self.size[0] ** 3
        if self.type == mujoco.mjtGeom.mjGEOM_BOX:
            return 8.0 * self.size[0] * self.size[1] * self.size[2]
        radius = self.size[0]
        length = float(np.linalg.norm(np.subtract(self.fromto[3:], self.fromto[:3])))
        return math.pi * radius**2 * length + 4.0 / 3.0 * math.pi * radius**3


def _capsule(name: str, radius: float, p0: Sequence[float], p1: Sequence[float],
             rgba: tuple[float, float, float, float] = _RGBA_CLOTH) -> _Geom:
    return _Geom(name, mujoco.mjtGeom.mjGEOM_CAPSULE, (radius,), (*p0, *p1), rgba=rgba)


def _limb(name: str, radius: float, length: float,
          rgba: tuple[float, float, float, float] = _RGBA_CLOTH) -> _Geom:
    # A capsule whose end caps span joint to joint exactly: [0, -length] along body -z.
    return _capsule(name, radius, (0.0, 0.0, -radius), (0.0, 0.0, -(length - radius)), rgba)


def _side_geoms(side: str) -> dict[str, list[_Geom]]:
    foot_half = ((hc.FOOT_TOE + hc.FOOT_HEEL) / 2, hc.FOOT_WIDTH / 2, hc.FOOT_THICKNESS / 2)
    foot_center = ((hc.FOOT_TOE - hc.FOOT_HEEL) / 2, 0.0, -hc.ANKLE_HEIGHT + hc.FOOT_THICKNESS / 2)
    hand_z = -(hc.LOWER_ARM_LENGTH + hc.HAND_RADIUS)
    return {
        f"{side}_thigh": [_limb(f"{side}_thigh_geom", hc.THIGH_RADIUS, hc.THIGH_LENGTH)],
        f"{side}_shin": [_limb(f"{side}_shin_geom", hc.SHIN_RADIUS, hc.SHIN_LENGTH)],
        f"{side}_foot": [_Geom(f"{side}_foot_geom", mujoco.mjtGeom.mjGEOM_BOX, foot_half,
                               pos=foot_center, rgba=_RGBA_SHOE)],
        f"{side}_upper_arm": [_limb(f"{side}_upper_arm_geom", hc.UPPER_ARM_RADIUS,
                                    hc.UPPER_ARM_LENGTH, _RGBA_SKIN)],
        f"{side}_lower_arm": [
            _limb(f"{side}_lower_arm_geom", hc.LOWER_ARM_RADIUS, hc.LOWER_ARM_LENGTH, _RGBA_SKIN),
            _Geom(f"{side}_hand_geom", mujoco.mjtGeom.mjGEOM_SPHERE, (hc.HAND_RADIUS,),
                  pos=(0.0, 0.0, hand_z), rgba=_RGBA_SKIN)],
    }


def _body_geoms() -> dict[str, list[_Geom]]:
    """Geoms of every body, keyed by body name."""
    pelvis_y = hc.PELVIS_HALF_LENGTH
    abdomen_z = hc.ABDOMEN_RADIUS * 0.7
    chest_z = hc.SHOULDER_HEIGHT - 0.1
    chest_y = hc.SHOULDER_HALF_WIDTH - hc.CHEST_RADIUS - hc.UPPER_ARM_RADIUS
    geoms = {
        "pelvis": [_capsule(hc.PELVIS_GEOM, hc.PELVIS_RADIUS, (0.0, -pelvis_y, -hc.PELVIS_DROP),
                            (0.0, pelvis_y, -hc.PELVIS_DROP))],
        "torso": [_capsule("abdomen_geom", hc.ABDOMEN_RADIUS, (0.0, -0.06, abdomen_z), (0.0, 0.06, abdomen_z)),
                  _capsule("chest_geom", hc.CHEST_RADIUS, (0.0, -chest_y, chest_z), (0.0, chest_y, chest_z))],
        "head": [_Geom("head_geom", mujoco.mjtGeom.mjGEOM_SPHERE, (hc.HEAD_RADIUS,), rgba=_RGBA_SKIN)],
    }
    geoms.update(_side_geoms("right"))
    geoms.update(_side_geoms("left"))
    return geoms


def _add_geoms(body: mujoco.MjsBody, geoms: list[_Geom], mass: float) -> None:
    total_volume = sum(g.volume() for g in geoms)
    for g in geoms:
        geom = body.add_geom(name=g.name, type=g.type, pos=list(g.pos), rgba=list(g.rgba))
        geom.size[: len(g.size)] = g.size
        if g.fromto is not None:
            geom.fromto = list(g.fromto)
        geom.mass = mass * g.volume() / total_volume  # the body's mass, shared by volume
        geom.contype, geom.conaffinity = conventions.CONTACT_HUMAN
        geom.condim = 3
        geom.friction = list(hc.FRICTION)


def _add_joints(body: mujoco.MjsBody, name: str) -> None:
    for joint in (j for j in hc.JOINTS if j.body == name):
        body.add_joint(name=joint.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(joint.axis),
                       range=list(joint.range), limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                       armature=hc.ARMATURE, damping=hc.JOINT_DAMPING)


def _add_actuators(spec: mujoco.MjSpec) -> None:
    for joint in hc.JOINTS:
        act = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=joint.kp, kv=joint.kd)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(joint.range)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-joint.max_torque, joint.max_torque]


def humanoid_spec() -> mujoco.MjSpec:
    """Build one humanoid (names without prefix) with its 21 PD position actuators.

    The pelvis sits at the world origin with a free joint; place it by attaching the spec to a frame
    (``add_humanoids``) or by setting its qpos. The spec holds no floor: see ``floor_spec``.

    Returns:
        A fresh, uncompiled spec (angles in radians).
    """
    spec = mujoco.MjSpec()
    spec.modelname = "scenesit_humanoid"
    spec.compiler.degree = False  # every angle in humanoid_constants is in radians
    geoms = _body_geoms()
    bodies: dict[str, mujoco.MjsBody] = {}
    for b in hc.BODIES:
        parent = bodies[b.parent] if b.parent else spec.worldbody
        body = parent.add_body(name=b.name, pos=list(b.pos))
        if not b.parent:
            body.add_freejoint(name="root")
        _add_joints(body, b.name)
        _add_geoms(body, geoms[b.name], hc.BODY_MASS[b.name])
        bodies[b.name] = body
    _add_actuators(spec)
    return spec


def floor_spec() -> mujoco.MjSpec:
    """An empty world: a floor plane named "floor" at z = 0 and the physics options of every scene.

    Options: timestep ``conventions.SIM_DT`` (240 Hz), ``implicitfast`` integrator, Newton solver.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "scenesit_floor"
    spec.compiler.degree = False
    spec.option.timestep = conventions.SIM_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                                    rgba=[0.8, 0.8, 0.8, 1.0])
    floor.contype, floor.conaffinity = conventions.CONTACT_WORLD
    spec.worldbody.add_light(name="sun", pos=[0.0, 0.0, 4.0], dir=[0.0, 0.0, -1.0],
                              type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    return spec


def add_humanoids(spec: mujoco.MjSpec, n: int = 1, *, prefix: str = "h{}_",
                  poses: Sequence[tuple[float, float, float]] | None = None,
                  collide: bool = False) -> list[str]:
    """Attach ``n`` humanoids into a scene spec, each standing on the floor.

    Args:
        spec: the scene (e.g. ``floor_spec()`` or a scene from ``scenesit.sim.scene``); edited in place.
        n: number of humanoids.
        prefix: name prefix pattern, formatted with the humanoid's index (0..n-1).
        poses: n (x, y, yaw) root placements, world frame, metres and radians; default: in a row
            along world y, 1 m apart, facing +X.
        collide: humanoids of this call touch each other (never themselves), with the contact bits
            of ``conventions.human_contact``; default: they pass through each other (and the
            physics stays as fast as with one). At most ``conventions.MAX_COLLIDING_HUMANS``.

    Returns:
        The n prefixes, e.g. ``["h0_", "h1_"]``; pass one to ``HumanoidIndex.from_model``.

    Raises:
        ValueError: ``poses`` does not hold n entries, a prefix repeats, or too many colliding humanoids.
    """
    if poses is None:
        poses = [(0.0, float(i), 0.0) for i in range(n)]
    if len(poses) != n:
        raise ValueError(f"`poses` should hold n={n} (x, y, yaw) entries: got {len(poses)}")
    prefixes = [prefix.format(i) for i in range(n)]
    if len(set(prefixes)) != n:
        raise ValueError(f"`prefix` should give distinct names, e.g. 'h{{}}_': got {prefix!r}")
    if collide and n > conventions.MAX_COLLIDING_HUMANS:
        raise ValueError(f"`n` should be at most {conventions.MAX_COLLIDING_HUMANS} with collide=True: got {n}")
    for k, (name, (x, y, yaw)) in enumerate(zip(prefixes, poses)):
        # qpos0 of the free joint is the frame's pose: straight legs with the soles on the floor.
        frame = spec.worldbody.add_frame(pos=[x, y, _ZERO_POSE_PELVIS_HEIGHT], quat=list(yaw_quat(yaw)))
        person = humanoid_spec()
        if collide:
            for geom in person.geoms:
                geom.contype, geom.conaffinity = conventions.human_contact(k)
        spec.attach(person, prefix=name, frame=frame)
    return prefixes


def _frozen(ids) -> np.ndarray:
    out = np.array(ids, dtype=np.int64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)  # eq=False: hashable by identity despite the array fields
class HumanoidIndex:
    """Addresses of one humanoid in a compiled model (looked up once; no names in the hot path).

    Attributes:
        prefix: the humanoid's name prefix.
        root_qpos: address of the root's 7 qpos entries (xyz, quaternion wxyz).
        root_dof: address of the root's 6 dofs (linear velocity world frame, angular body frame).
        qpos: (21,) int qpos addresses of the joints, in ``JOINTS`` order.
        dof: (21,) int dof addresses of the joints, in ``JOINTS`` order.
        actuators: (21,) int actuator ids, in ``JOINTS`` order.
        pelvis_body: body id of the pelvis (root).
        torso_body: body id of the torso.
        pelvis_geoms: (k,) int geom ids whose seat contact counts as sitting (the pelvis capsule).
        foot_geoms: (2,) int geom ids of the feet, left then right.
        geoms: (m,) int ids of every geom of this humanoid.
    """

    prefix: str
    root_qpos: int
    root_dof: int
    qpos: np.ndarray
    dof: np.ndarray
    actuators: np.ndarray
    pelvis_body: int
    torso_body: int
    pelvis_geoms: np.ndarray
    foot_geoms: np.ndarray
    geoms: np.ndarray

    @classmethod
    def from_model(cls, model: mujoco.MjModel, prefix: str = "") -> HumanoidIndex:
        """Look up the humanoid named with ``prefix`` ("" for a bare ``humanoid_spec``).

        Raises:
            ValueError: no humanoid with that prefix in the model.
        """
        def _id(kind: mujoco.mjtObj, name: str) -> int:
            i = mujoco.mj_name2id(model, kind, prefix + name)
            if i < 0:
                raise ValueError(f"no humanoid with prefix {prefix!r}: {kind.name} {prefix + name!r} not in the "
                                 "model (use a prefix returned by add_humanoids)")
            return i

        root = _id(mujoco.mjtObj.mjOBJ_JOINT, "root")
        joints = [_id(mujoco.mjtObj.mjOBJ_JOINT, j.name) for j in hc.JOINTS]
        pelvis = _id(mujoco.mjtObj.mjOBJ_BODY, hc.ROOT_BODY)
        bodies = [_id(mujoco.mjtObj.mjOBJ_BODY, b.name) for b in hc.BODIES]
        return cls(
            prefix=prefix,
            root_qpos=int(model.jnt_qposadr[root]),
            root_dof=int(model.jnt_dofadr[root]),
            qpos=_frozen(model.jnt_qposadr[joints]),
            dof=_frozen(model.jnt_dofadr[joints]),
            actuators=_frozen([_id(mujoco.mjtObj.mjOBJ_ACTUATOR, j.name) for j in hc.JOINTS]),
            pelvis_body=pelvis,
            torso_body=_id(mujoco.mjtObj.mjOBJ_BODY, "torso"),
            pelvis_geoms=_frozen([_id(mujoco.mjtObj.mjOBJ_GEOM, hc.PELVIS_GEOM)]),
            foot_geoms=_frozen([_id(mujoco.mjtObj.mjOBJ_GEOM, g) for g in hc.FOOT_GEOMS]),
            geoms=_frozen(np.flatnonzero(np.isin(model.geom_bodyid, bodies))),
        )


def standing_angles() -> np.ndarray:
    """(21,) float64 joint angles of the standing reference pose, radians, ``JOINTS`` order."""
    return np.array([hc.STANDING_ANGLES.get(name, 0.0) for name in hc.JOINT_NAMES])


def root_qpos(x: float, y: float, yaw: float, z: float = hc.STANDING_PELVIS_HEIGHT - hc.REST_DEPTH) -> np.ndarray:
    """(7,) float64 root qpos: pelvis at (x, y, z) world metres, upright, facing ``yaw`` radians.

    The default height stands the soles on the floor, ``REST_DEPTH`` into it.
    """
    return np.concatenate([[x, y, z], yaw_quat(yaw)])


def standing_qpos(x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """(28,) float64 qpos of one humanoid standing with its soles on the floor (``REST_DEPTH`` into it).

    Layout: root xyz (3, world, metres), root quaternion wxyz (4), 21 joint angles (radians).
    """
    return np.concatenate([root_qpos(x, y, yaw), standing_angles()])


def sitting_qpos(seat_center: Sequence[float], yaw: float) -> np.ndarray:
    """(28,) float64 qpos of one humanoid sitting with its pelvis capsule on a seat (``REST_DEPTH`` into it).

    Args:
        seat_center: (3,) seat surface centre, world frame, metres (``Seat.center``).
        yaw: the facing direction, radians about +Z (the seat's forward).

    The soles reach the floor when the seat is about 0.41 m high; higher seats leave them hanging.
    """
    x, y, z = (float(v) for v in seat_center)
    angles = np.array([hc.SITTING_ANGLES.get(name, 0.0) for name in hc.JOINT_NAMES])
    return np.concatenate([root_qpos(x, y, yaw, z + hc.SITTING_PELVIS_ABOVE_SEAT - hc.REST_DEPTH), angles])


def set_pose(model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex,
             pose: Sequence[float] | np.ndarray) -> None:
    """Put one humanoid in a pose at rest, aim its PD targets at that pose, and run ``mj_forward``.

    Args:
        model: the compiled model.
        data: its data; edited in place (this humanoid's qpos, qvel and ctrl).
        idx: the humanoid.
        pose: either (3,) ``(x, y, yaw)`` for the standing pose there (world metres, radians), or
            (28,) a full qpos block as ``standing_qpos`` or ``sitting_qpos`` lays it out.

    Raises:
        ValueError: ``pose`` has another length.
    """
    pose = np.asarray(pose, dtype=np.float64).ravel()
    if pose.shape == (3,):
        pose = standing_qpos(*pose)
    if pose.shape != (QPOS_SIZE,):
        raise ValueError(f"`pose` should have 3 (x, y, yaw) or {QPOS_SIZE} (qpos) entries: got {pose.size}")
    data.qpos[idx.root_qpos:idx.root_qpos + 7] = pose[:7]
    data.qpos[idx.qpos] = pose[7:]
    data.qvel[idx.root_dof:idx.root_dof + 6] = 0.0
    data.qvel[idx.dof] = 0.0
    data.ctrl[idx.actuators] = pose[7:]
    mujoco.mj_forward(model, data)
