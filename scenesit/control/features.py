"""State features shared by every controller: proprioception, chair and walk-goal features.

All features are humanoid-centric, in the **heading frame** of ``scenesit.conventions``: origin on
the floor under the pelvis, +X the pelvis's facing direction projected on the floor, +Z up. A
vector ``v_world`` maps to it linearly by ``R_z(-yaw) @ v_world`` (positions subtract the origin
first, an affine map). Features read ``data.qpos`` / ``data.qvel`` as they are now and the contacts
of the last ``mj_step`` or ``mj_forward``.

Proprioceptive feature (50-d), ``proprioception``:

=========  ====  ==================================================  =======
slice      size  quantity                                            unit
=========  ====  ==================================================  =======
[0:21]     21    joint angles, ``humanoid_constants.JOINTS`` order     rad
[21:42]    21    joint velocities, same order                        rad/s
[42]       1     root (pelvis origin) height above the floor         m
[43:46]    3     root linear velocity, heading frame                 m/s
[46]       1     root pitch (> 0: pelvis tips forward, nose down)     rad
[47]       1     root roll (> 0: pelvis tips to its right side down) rad
[48:50]    2     foot contact flags {0, 1}: left foot, right foot    -
=========  ====  ==================================================  =======

Pitch and roll come from the pelvis rotation written ``R = R_z(yaw) @ R_y(pitch) @ R_x(roll)``
(yaw-pitch-roll); ``yaw`` is the heading. ``OBSERVATION_STRUCTURE`` holds the slices.

Chair feature (7-d), ``chair_feature``: [0:3] the vector from the pelvis origin to the seat centre
(heading frame, m); [3:7] the seat's rotation relative to the heading, quaternion wxyz with w >= 0.

Walk goal feature (2-d), ``walk_goal_feature``: [sin psi, cos psi], psi the azimuth of the target in
the heading frame (0 straight ahead, > 0 to the left).

Turn goal feature (4-d, beyond the paper), ``turn_goal_batch``: [sin delta, cos delta, yaw rate, phase],
delta the turn still to go (the turn's final heading minus the heading, > 0 to the left), the root's
angular velocity about world +Z (rad/s, > 0 turning left) and phase the reference clock's place in the
clip, 0 at its first row, 1 at its last. The paper's turn state (proprioception alone) cannot tell a
turn that started from a walk how far it has turned, nor how fast it is turning: neither is in it (the
walk's end states turn at +- 35 degrees/s, quartiles).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from scenesit.sim.humanoid import HumanoidIndex
from scenesit.sim.humanoid_constants import N_JOINTS

PROPRIOCEPTION_SIZE = 2 * N_JOINTS + 8
"""50."""
CHAIR_FEATURE_SIZE = 7
WALK_GOAL_SIZE = 2
TURN_GOAL_SIZE = 4

OBSERVATION_STRUCTURE: dict[str, slice] = {
    "joint_angles": slice(0, N_JOINTS),
    "joint_velocities": slice(N_JOINTS, 2 * N_JOINTS),
    "root_height": slice(2 * N_JOINTS, 2 * N_JOINTS + 1),
    "root_linear_velocity": slice(2 * N_JOINTS + 1, 2 * N_JOINTS + 4),
    "root_pitch": slice(2 * N_JOINTS + 4, 2 * N_JOINTS + 5),
    "root_roll": slice(2 * N_JOINTS + 5, 2 * N_JOINTS + 6),
    "foot_contacts": slice(2 * N_JOINTS + 6, 2 * N_JOINTS + 8),
}
"""Name -> slice of the 50-d proprioceptive feature."""


def _yaw_pitch_roll(data: mujoco.MjData, idx: HumanoidIndex) -> tuple[float, float, float]:
    """Yaw, pitch, roll of the pelvis, radians: ``R = R_z(yaw) @ R_y(pitch) @ R_x(roll)``.

    Computed in plain floats from the root quaternion (this runs every control step).
    """
    w, x, y, z = data.qpos[idx.root_qpos + 3:idx.root_qpos + 7].tolist()
    n2 = w * w + x * x + y * y + z * z  # qpos may hold an unnormalised quaternion
    r00, r10 = 1.0 - 2.0 * (y * y + z * z) / n2, 2.0 * (x * y + w * z) / n2
    r20, r21, r22 = 2.0 * (x * z - w * y) / n2, 2.0 * (y * z + w * x) / n2, 1.0 - 2.0 * (x * x + y * y) / n2
    return math.atan2(r10, r00), math.atan2(-r20, math.hypot(r00, r10)), math.atan2(r21, r22)


def _to_heading(x: float, y: float, yaw: float) -> tuple[float, float]:
    """A horizontal vector (x, y), world frame -> heading frame (linear: rotate by -yaw about Z)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return c * x + s * y, -s * x + c * y


def _vector(value, size: int, name: str) -> np.ndarray:
    out = np.asarray(value, dtype=np.float64)
    if out.shape != (size,):
        raise ValueError(f"`{name}` should have shape ({size},): got {out.shape}")
    return out


def heading_frame(model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> tuple[float, np.ndarray]:
    """The humanoid's heading frame.

    Args:
        model: the compiled model (unused: the root's qpos holds all it needs; kept for a uniform API).
        data: its data.
        idx: the humanoid.

    Returns:
        yaw: heading angle in radians, (-pi, pi], of the pelvis's +X axis projected on the floor
            (0 when that axis points straight up or down).
        origin: (3,) float64, world frame, metres: the floor point under the pelvis origin (z = 0).
    """
    del model  # Unused.
    yaw, _, _ = _yaw_pitch_roll(data, idx)
    px, py, _ = data.qpos[idx.root_qpos:idx.root_qpos + 3].tolist()
    return yaw, np.array([px, py, 0.0])


def foot_contacts(data: mujoco.MjData, idx: HumanoidIndex) -> np.ndarray:
    """(2,) float64 flags {0, 1}: left foot, right foot touching anything (the floor, furniture)."""
    pairs = data.contact.geom[:data.ncon]  # (ncon, 2) geom ids
    return (pairs == idx.foot_geoms[:, None, None]).any(axis=(1, 2)).astype(np.float64)


def proprioception(model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex) -> np.ndarray:
    """The 50-d proprioceptive feature laid out as the module docstring's table.

    Returns:
        (50,) float64.
    """
    del model  # Unused.
    yaw, pitch, roll = _yaw_pitch_roll(data, idx)
    vx, vy, vz = data.qvel[idx.root_dof:idx.root_dof + 3].tolist()  # a free joint's linear velocity: world
    out = np.empty(PROPRIOCEPTION_SIZE)
    out[0:21] = data.qpos[idx.qpos]                        # joint angles
    out[21:42] = data.qvel[idx.dof]                        # joint velocities
    out[42] = data.qpos[idx.root_qpos + 2]                 # root height
    out[43:45] = _to_heading(vx, vy, yaw)                  # root linear velocity, heading frame
    out[45] = vz
    out[46], out[47] = pitch, roll
    out[48:50] = foot_contacts(data, idx)                  # left, right
    return out


def chair_feature(model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex,
                  seat_center_world: np.ndarray, seat_yaw: float) -> np.ndarray:
    """The 7-d chair feature: where the seat is and how it is turned, seen from the humanoid.

    Args:
        model: the compiled model.
        data: its data.
        idx: the humanoid.
        seat_center_world: (3,) float, world frame, metres: the seat surface centre (``Seat.center``).
        seat_yaw: the seat's facing direction, radians about +Z (``atan2(forward_y, forward_x)`` of
            ``Seat.forward``).

    Returns:
        (7,) float64: [0:3] pelvis origin -> seat centre, heading frame, metres; [3:7] quaternion
        wxyz of the seat's rotation relative to the heading (a yaw by ``seat_yaw - heading``, wrapped
        to (-pi, pi] so that w >= 0).

    Raises:
        ValueError: ``seat_center_world`` is not (3,).
    """
    del model  # Unused.
    yaw, _, _ = _yaw_pitch_roll(data, idx)
    seat = _vector(seat_center_world, 3, "seat_center_world")
    dx, dy, dz = (seat - data.qpos[idx.root_qpos:idx.root_qpos + 3]).tolist()
    rel = math.remainder(seat_yaw - yaw, 2 * math.pi)  # in [-pi, pi]
    if rel <= -math.pi:
        rel = math.pi  # the same turn; (-pi, pi] keeps the quaternion unique
    return np.array([*_to_heading(dx, dy, yaw), dz, math.cos(rel / 2), 0.0, 0.0, math.sin(rel / 2)])


def walk_goal_feature(model: mujoco.MjModel, data: mujoco.MjData, idx: HumanoidIndex,
                      target_xy: np.ndarray) -> np.ndarray:
    """The 2-d walk goal feature [sin psi, cos psi].

    Args:
        model: the compiled model.
        data: its data.
        idx: the humanoid.
        target_xy: (2,) float, world frame, metres: the walk target on the floor.

    Returns:
        (2,) float64, psi the target's azimuth in the heading frame (0 ahead, pi/2 to the left;
        a target exactly under the pelvis counts as straight ahead).

    Raises:
        ValueError: ``target_xy`` is not (2,).
    """
    del model  # Unused.
    yaw, _, _ = _yaw_pitch_roll(data, idx)
    tx, ty = _vector(target_xy, 2, "target_xy").tolist()
    forward, left = _to_heading(tx - data.qpos[idx.root_qpos], ty - data.qpos[idx.root_qpos + 1], yaw)
    psi = math.atan2(left, forward)
    return np.array([math.sin(psi), math.cos(psi)])


# ---------------------------------------------------------------- batched forms (training hot path)

def proprioception_batch(qpos: np.ndarray, qvel: np.ndarray, feet: np.ndarray) -> np.ndarray:
    """``proprioception`` for many humanoids at once, from their state arrays.

    Args:
        qpos: (n, 28) one humanoid's qpos block each (root xyz world m, quaternion wxyz, joints rad).
        qvel: (n, 27) its qvel block (root linear velocity world m/s, angular body, joints rad/s).
        feet: (n, 2) foot contact flags, left then right.

    Returns:
        (n, 50) float64, the module docstring's layout.
    """
    from scenesit.control.reference import to_heading, yaw_pitch_roll
    ypr = yaw_pitch_roll(qpos[:, 3:7])
    out = np.empty((len(qpos), PROPRIOCEPTION_SIZE))
    out[:, 0:21] = qpos[:, 7:]                                  # joint angles
    out[:, 21:42] = qvel[:, 6:]                                 # joint velocities
    out[:, 42] = qpos[:, 2]                                     # root height
    out[:, 43:46] = to_heading(qvel[:, :3], ypr[:, 0])          # root linear velocity, heading frame
    out[:, 46] = ypr[:, 1]                                      # pitch
    out[:, 47] = ypr[:, 2]                                      # roll
    out[:, 48:50] = feet                                        # left, right
    return out


def chair_feature_batch(qpos: np.ndarray, seat_center_world: np.ndarray, seat_yaw: np.ndarray) -> np.ndarray:
    """``chair_feature`` for many humanoids: (n, 28) qpos, (n, 3) seat centres (world, m), (n,) seat yaws.

    Returns:
        (n, 7) float64: pelvis -> seat centre in the heading frame (m), relative seat rotation wxyz (w >= 0).
    """
    from scenesit.control.reference import to_heading, yaw_pitch_roll
    yaw = yaw_pitch_roll(qpos[:, 3:7])[:, 0]
    rel = np.remainder(seat_yaw - yaw + math.pi, 2 * math.pi) - math.pi   # [-pi, pi)
    rel = np.where(rel <= -math.pi, math.pi, rel)
    out = np.zeros((len(qpos), CHAIR_FEATURE_SIZE))
    out[:, 0:3] = to_heading(seat_center_world - qpos[:, :3], yaw)
    out[:, 3] = np.cos(rel / 2)
    out[:, 6] = np.sin(rel / 2)
    return out


def walk_goal_batch(qpos: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
    """``walk_goal_feature`` for many humanoids: (n, 28) qpos, (n, 2) targets (world, m) -> (n, 2)."""
    from scenesit.control.reference import to_heading, yaw_pitch_roll
    yaw = yaw_pitch_roll(qpos[:, 3:7])[:, 0]
    d = np.zeros((len(qpos), 3))
    d[:, :2] = target_xy - qpos[:, :2]
    local = to_heading(d, yaw)
    psi = np.arctan2(local[:, 1], local[:, 0])
    return np.stack([np.sin(psi), np.cos(psi)], axis=1)


def turn_goal_batch(qpos: np.ndarray, qvel: np.ndarray, final_yaw: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """The turn goal feature for many humanoids: (n, 28) qpos, (n, 27) qvel (root angular velocity in the
    body frame), (n,) final headings (world yaw, radians), (n,) clip phases in [0, 1] -> (n, 4)
    [sin delta, cos delta, yaw rate rad/s, phase], delta = final yaw - heading."""
    from scenesit.control.reference import yaw_pitch_roll
    delta = final_yaw - yaw_pitch_roll(qpos[:, 3:7])[:, 0]
    w, x, y, z = qpos[:, 3:7].T / np.linalg.norm(qpos[:, 3:7], axis=1)
    # world z of the body-frame angular velocity: the rotation matrix's last row dotted with it
    rate = (2 * (x * z - w * y) * qvel[:, 3] + 2 * (y * z + w * x) * qvel[:, 4]
            + (1 - 2 * (x * x + y * y)) * qvel[:, 5])
    return np.stack([np.sin(delta), np.cos(delta), rate, np.asarray(phase, dtype=np.float64)], axis=1)


def mirror_map(size: int) -> tuple[np.ndarray, np.ndarray]:
    """The left <-> right reflection (y -> -y, ``MotionClip.mirror``) of a feature vector: (perm, sign),
    each (size,), with ``mirrored[perm] = sign * v``. ``size`` 50: proprioception; 52: with the walk goal
    [sin psi, cos psi] after it; 54: with the turn goal feature after it; 21 (``N_JOINTS``): a vector of
    joints (a residual action)."""
    from scenesit.sim.humanoid_constants import JOINT_NAMES, MIRROR
    joints = np.array([JOINT_NAMES.index(MIRROR[n][0]) for n in JOINT_NAMES])
    joint_sign = np.array([MIRROR[n][1] for n in JOINT_NAMES])
    if size == N_JOINTS:
        return joints, joint_sign
    # after proprioception: the walk goal's sin, cos psi; the turn goal's sin, cos of the turn left, yaw rate, phase
    goal_sign = {0: [], WALK_GOAL_SIZE: [-1.0, 1.0], TURN_GOAL_SIZE: [-1.0, 1.0, -1.0, 1.0]}
    if size - PROPRIOCEPTION_SIZE not in goal_sign:
        sizes = ", ".join(str(PROPRIOCEPTION_SIZE + k) for k in goal_sign)
        raise ValueError(f"`size` should be {N_JOINTS}, {sizes}: got {size}")
    perm = np.concatenate([joints, N_JOINTS + joints, np.arange(42, 48), [49, 48], np.arange(50, size)])
    # root height, heading-frame velocity (x, y, z), pitch, roll; the feet's contacts swap
    sign = np.concatenate([joint_sign, joint_sign, [1.0, 1.0, -1.0, 1.0, 1.0, -1.0], [1.0, 1.0],
                           goal_sign[size - PROPRIOCEPTION_SIZE]])
    return perm, sign
