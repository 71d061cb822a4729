"""Controller features against hand-computed cases: sizes, values, frames."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from scenesit.control.features import (OBSERVATION_STRUCTURE, PROPRIOCEPTION_SIZE, chair_feature, foot_contacts,
                                       heading_frame, proprioception, walk_goal_feature)
from scenesit.sim import humanoid_constants as hc
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, floor_spec, set_pose, standing_angles, standing_qpos

S = OBSERVATION_STRUCTURE


@pytest.fixture()
def world() -> tuple[mujoco.MjModel, mujoco.MjData, list[HumanoidIndex]]:
    """Two humanoids on the floor: h0 at (1, 2) facing +Y (yaw 90 deg), h1 at (-3, 0) facing +X."""
    spec = floor_spec()
    prefixes = add_humanoids(spec, 2, poses=[(1.0, 2.0, math.pi / 2), (-3.0, 0.0, 0.0)])
    model = spec.compile()
    data = mujoco.MjData(model)
    idxs = [HumanoidIndex.from_model(model, p) for p in prefixes]
    set_pose(model, data, idxs[0], (1.0, 2.0, math.pi / 2))
    set_pose(model, data, idxs[1], (-3.0, 0.0, 0.0))
    return model, data, idxs


def _quat(axis: str, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0] = math.cos(angle / 2)
    q["xyz".index(axis) + 1] = math.sin(angle / 2)
    return q


def _set_root_rotation(model, data, idx, *quats) -> None:
    """Root quaternion = product of the given ones (world-frame composition, first one outermost)."""
    total = np.array([1.0, 0.0, 0.0, 0.0])
    for q in quats:
        mujoco.mju_mulQuat(total, total.copy(), q)
    data.qpos[idx.root_qpos + 3:idx.root_qpos + 7] = total
    mujoco.mj_forward(model, data)


def test_structure_tiles_the_50_d_vector():
    sizes = {name: s.stop - s.start for name, s in S.items()}
    assert sizes == {"joint_angles": 21, "joint_velocities": 21, "root_height": 1, "root_linear_velocity": 3,
                     "root_pitch": 1, "root_roll": 1, "foot_contacts": 2}
    bounds = sorted((s.start, s.stop) for s in S.values())
    assert bounds[0][0] == 0 and bounds[-1][1] == PROPRIOCEPTION_SIZE == 50
    assert all(a[1] == b[0] for a, b in zip(bounds, bounds[1:]))


def test_standing_at_yaw_90(world):
    model, data, (idx, _) = world
    obs = proprioception(model, data, idx)
    assert obs.shape == (50,) and obs.dtype == np.float64
    np.testing.assert_allclose(obs[S["joint_angles"]], standing_angles())
    np.testing.assert_allclose(obs[S["joint_velocities"]], 0.0)
    assert obs[S["root_height"]][0] == pytest.approx(hc.STANDING_PELVIS_HEIGHT - hc.REST_DEPTH)
    np.testing.assert_allclose(obs[S["root_linear_velocity"]], 0.0)
    np.testing.assert_allclose(obs[[46, 47]], 0.0, atol=1e-12)  # upright
    np.testing.assert_array_equal(obs[S["foot_contacts"]], [1.0, 1.0])
    yaw, origin = heading_frame(model, data, idx)
    assert yaw == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(origin, [1.0, 2.0, 0.0])


def test_root_velocity_is_in_the_heading_frame(world):
    model, data, (idx, _) = world
    data.qvel[idx.root_dof:idx.root_dof + 3] = [0.0, 1.5, -0.2]  # world +Y = this humanoid's forward
    np.testing.assert_allclose(proprioception(model, data, idx)[S["root_linear_velocity"]], [1.5, 0.0, -0.2],
                               atol=1e-12)
    data.qvel[idx.root_dof:idx.root_dof + 3] = [1.0, 0.0, 0.0]  # world +X = to its right
    np.testing.assert_allclose(proprioception(model, data, idx)[S["root_linear_velocity"]], [0.0, -1.0, 0.0],
                               atol=1e-12)


def test_pitch_and_roll_signs_and_heading_unchanged(world):
    model, data, (idx, _) = world
    # Yaw 90 deg, then pitch 0.3 about the body's y: the pelvis tips forward (its +X goes down).
    _set_root_rotation(model, data, idx, _quat("z", math.pi / 2), _quat("y", 0.3))
    obs = proprioception(model, data, idx)
    assert obs[46] == pytest.approx(0.3) and obs[47] == pytest.approx(0.0, abs=1e-12)
    assert data.xmat[idx.pelvis_body].reshape(3, 3)[2, 0] < 0.0  # the forward axis points down
    assert heading_frame(model, data, idx)[0] == pytest.approx(math.pi / 2)
    # Then roll -0.2 about the body's x: the left side down.
    _set_root_rotation(model, data, idx, _quat("z", math.pi / 2), _quat("y", 0.3), _quat("x", -0.2))
    obs = proprioception(model, data, idx)
    assert obs[46] == pytest.approx(0.3) and obs[47] == pytest.approx(-0.2)
    assert data.xmat[idx.pelvis_body].reshape(3, 3)[2, 1] < 0.0  # the left axis points down
    assert heading_frame(model, data, idx)[0] == pytest.approx(math.pi / 2)


def test_foot_flags_are_left_then_right(world):
    model, data, (idx, _) = world
    pose = standing_qpos(1.0, 2.0, math.pi / 2)
    pose[7 + hc.JOINT_NAMES.index("left_hip_y")] = -0.6  # lift the left leg forward
    pose[7 + hc.JOINT_NAMES.index("left_knee")] = 1.0
    set_pose(model, data, idx, pose)
    np.testing.assert_array_equal(foot_contacts(data, idx), [0.0, 1.0])
    np.testing.assert_array_equal(proprioception(model, data, idx)[S["foot_contacts"]], [0.0, 1.0])
    pose[2] += 0.3  # both feet in the air
    set_pose(model, data, idx, pose)
    np.testing.assert_array_equal(proprioception(model, data, idx)[S["foot_contacts"]], [0.0, 0.0])


def test_joint_blocks_follow_the_table_order(world):
    model, data, (idx, other) = world
    angles = np.linspace(-0.3, 0.3, hc.N_JOINTS)
    data.qpos[idx.qpos] = angles
    data.qvel[idx.dof] = 2 * angles
    obs = proprioception(model, data, idx)
    np.testing.assert_allclose(obs[S["joint_angles"]], angles)
    np.testing.assert_allclose(obs[S["joint_velocities"]], 2 * angles)
    # The other humanoid is untouched.
    np.testing.assert_allclose(proprioception(model, data, other)[S["joint_angles"]], standing_angles())
    knee = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "h0_left_knee")
    assert obs[hc.JOINT_NAMES.index("left_knee")] == data.qpos[model.jnt_qposadr[knee]]


def test_chair_feature_hand_computed(world):
    model, data, (idx, other) = world
    pelvis_z = hc.STANDING_PELVIS_HEIGHT - hc.REST_DEPTH
    # A seat 1 m ahead of h0 (world +Y), 0.45 m high, facing back at it (world -Y: yaw -90 deg).
    feat = chair_feature(model, data, idx, np.array([1.0, 3.0, 0.45]), -math.pi / 2)
    assert feat.shape == (7,)
    np.testing.assert_allclose(feat[:3], [1.0, 0.0, 0.45 - pelvis_z], atol=1e-12)
    np.testing.assert_allclose(feat[3:], [0.0, 0.0, 0.0, 1.0], atol=1e-12)  # turned 180 deg, w >= 0
    # The same seat to the left of h1 (at (-3, 0), facing +X), facing the same way as h1.
    feat = chair_feature(model, data, other, np.array([-3.0, 2.0, 0.45]), 0.0)
    np.testing.assert_allclose(feat[:3], [0.0, 2.0, 0.45 - pelvis_z], atol=1e-12)
    np.testing.assert_allclose(feat[3:], [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    # A seat facing h0's left (world -X: yaw 180 deg) is a +90 deg turn relative to it.
    feat = chair_feature(model, data, idx, np.array([0.0, 2.0, 0.5]), math.pi)
    np.testing.assert_allclose(feat[:3], [0.0, 1.0, 0.5 - pelvis_z], atol=1e-12)
    np.testing.assert_allclose(feat[3:], [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)], atol=1e-12)
    assert np.linalg.norm(feat[3:]) == pytest.approx(1.0)


def test_walk_goal_feature_hand_computed(world):
    model, data, (idx, _) = world
    cases = {(1.0, 7.0): [0.0, 1.0],   # straight ahead (world +Y)
             (-4.0, 2.0): [1.0, 0.0],  # to its left (world -X)
             (1.0, -1.0): [0.0, -1.0],  # behind
             (2.0, 3.0): [-math.sqrt(0.5), math.sqrt(0.5)]}  # ahead-right at 45 deg
    for target, expected in cases.items():
        feat = walk_goal_feature(model, data, idx, np.array(target))
        assert feat.shape == (2,)
        np.testing.assert_allclose(feat, expected, atol=1e-12, err_msg=str(target))


def test_bad_shapes_name_the_argument(world):
    model, data, (idx, _) = world
    with pytest.raises(ValueError, match=r"`seat_center_world` should have shape \(3,\): got \(2,\)"):
        chair_feature(model, data, idx, np.zeros(2), 0.0)
    with pytest.raises(ValueError, match=r"`target_xy` should have shape \(2,\): got \(3,\)"):
        walk_goal_feature(model, data, idx, np.zeros(3))


def test_unnormalised_root_quaternion_reads_the_same(world):
    model, data, (idx, _) = world
    _set_root_rotation(model, data, idx, _quat("z", 0.4), _quat("y", -0.2), _quat("x", 0.1))
    before = proprioception(model, data, idx)
    data.qpos[idx.root_qpos + 3:idx.root_qpos + 7] *= 3.0
    np.testing.assert_allclose(proprioception(model, data, idx), before, atol=1e-12)
    np.testing.assert_allclose(before[[46, 47]], [-0.2, 0.1], atol=1e-12)
    assert heading_frame(model, data, idx)[0] == pytest.approx(0.4)


def test_root_velocity_matches_finite_differences_while_falling(world):
    """qvel of the free joint is read as world-frame linear velocity: check against positions."""
    model, data, (idx, _) = world
    _set_root_rotation(model, data, idx, _quat("z", math.pi / 2), _quat("x", 0.3))  # tipped: it falls
    data.qvel[idx.root_dof + 3:idx.root_dof + 6] = [0.5, 1.0, -2.0]  # spinning, in the body frame
    for _ in range(40):
        mujoco.mj_step(model, data)
    before = data.qpos[idx.root_qpos:idx.root_qpos + 3].copy()
    obs = proprioception(model, data, idx)
    yaw, _ = heading_frame(model, data, idx)
    mujoco.mj_step(model, data)
    velocity_world = (data.qpos[idx.root_qpos:idx.root_qpos + 3] - before) / model.opt.timestep
    c, s = math.cos(yaw), math.sin(yaw)
    expected = [c * velocity_world[0] + s * velocity_world[1], -s * velocity_world[0] + c * velocity_world[1],
                velocity_world[2]]
    assert np.linalg.norm(expected) > 0.1  # it does move
    np.testing.assert_allclose(obs[S["root_linear_velocity"]], expected, atol=0.05 * np.linalg.norm(expected))


def test_the_mirror_map_reflects_the_walks_state_and_its_goal():
    """The walk clip reflected (``MotionClip.mirror``) with its targets reflected: frame by frame its proprioception
    and walk goal are the clip's under ``mirror_map(52)``: a target on the left becomes one on the right."""
    from scenesit.control.features import mirror_map, proprioception_batch, walk_goal_batch
    from scenesit.motion import load_clip
    clip = load_clip("walk")
    rows = np.arange(0, len(clip.qpos), 9)
    targets = clip.qpos[rows, :2] + np.array([1.0, 2.5])   # ahead and to the left of the walk (+x)
    feet = np.tile([1.0, 0.0], (len(rows), 1))
    mirror = clip.mirror()
    obs = np.concatenate([proprioception_batch(clip.qpos[rows], clip.qvel[rows], feet),
                          walk_goal_batch(clip.qpos[rows], targets)], axis=1)
    want = np.concatenate([proprioception_batch(mirror.qpos[rows], mirror.qvel[rows], feet[:, ::-1]),
                           walk_goal_batch(mirror.qpos[rows], targets * [1.0, -1.0])], axis=1)
    perm, sign = mirror_map(52)
    got = np.empty_like(obs)
    got[:, perm] = sign * obs
    np.testing.assert_allclose(got, want, atol=1e-9)
    assert (obs[:, 50] > 0.5).all() and (got[:, 50] < -0.5).all()   # sin psi: left, then right


def test_the_mirror_map_takes_the_left_turns_features_to_the_right_turns():
    """The right-turn clip is the left one reflected (``MotionClip.mirror``): frame by frame its
    proprioception and turn goal are the left one's under ``mirror_map``, which is its own inverse."""
    from scenesit.control.features import mirror_map, proprioception_batch
    from scenesit.control.reference import Reference
    from scenesit.control.tasks.turn import goal_feature
    left, right = Reference.load("left-turn"), Reference.load("right-turn")
    rows = np.arange(0, left.n_steps, 7)
    feet = np.tile([1.0, 0.0], (len(rows), 1))
    obs = {}
    for name, ref, f in (("left", left, feet), ("right", right, feet[:, ::-1])):
        q, v = ref.qpos[rows], ref.qvel[rows]
        obs[name] = np.concatenate([proprioception_batch(q, v, f),
                                    goal_feature(ref, q, v, np.full(len(rows), ref.root_ypr[0, 0]), rows)], axis=1)
    perm, sign = mirror_map(54)
    mirrored = np.empty_like(obs["left"])
    mirrored[:, perm] = sign * obs["left"]
    np.testing.assert_allclose(mirrored, obs["right"], atol=1e-9)
    assert np.abs(obs["left"][:, 50]).max() > 0.5 and np.abs(obs["left"][:, 43 + 1]).max() > 0.01  # not all zero
    twice = np.empty_like(mirrored)
    twice[:, perm] = sign * mirrored
    np.testing.assert_allclose(twice, obs["left"])
    with pytest.raises(ValueError, match="`size` should be"):
        mirror_map(57)
