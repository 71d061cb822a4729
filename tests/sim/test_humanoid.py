"""The humanoid model: structure, mass, size, conventions, PD standing and tracking, attachment."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from scenesit import conventions
from scenesit.sim import humanoid_constants as hc
from scenesit.sim.humanoid import (QPOS_SIZE, HumanoidIndex, add_humanoids, floor_spec, humanoid_spec,
                                   set_pose, sitting_qpos, standing_angles, standing_qpos)


def _world(n: int = 1, poses=None) -> tuple[mujoco.MjModel, mujoco.MjData, list[HumanoidIndex]]:
    spec = floor_spec()
    prefixes = add_humanoids(spec, n, poses=poses)
    model = spec.compile()
    data = mujoco.MjData(model)
    return model, data, [HumanoidIndex.from_model(model, p) for p in prefixes]


def _geom_z_extent(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> tuple[float, float]:
    """(lowest, highest) world z of a sphere, capsule or box geom."""
    center, rot, size = data.geom_xpos[geom], data.geom_xmat[geom].reshape(3, 3), model.geom_size[geom]
    kind = model.geom_type[geom]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        half = np.abs(rot[2]) @ size
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        half = abs(rot[2, 2]) * size[1] + size[0]
    else:
        half = size[0]
    return center[2] - half, center[2] + half


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}


def test_spec_compiles_alone_with_21_actuators_in_table_order():
    model = humanoid_spec().compile()
    assert (model.nq, model.nv, model.nu) == (QPOS_SIZE, 6 + hc.N_JOINTS, hc.N_JOINTS) == (28, 27, 21)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)]
    assert names == ["root", *hc.JOINT_NAMES]
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    idx = HumanoidIndex.from_model(model)
    np.testing.assert_array_equal(idx.qpos, np.arange(7, 28))
    np.testing.assert_array_equal(idx.dof, np.arange(6, 27))
    # Each actuator drives the joint of the same name, with the table's gains and limits.
    for i, joint in enumerate(hc.JOINTS):
        joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint.name)
        assert model.actuator_trnid[idx.actuators[i], 0] == joint_id
        np.testing.assert_allclose(model.actuator_gainprm[idx.actuators[i], 0], joint.kp)
        np.testing.assert_allclose(model.actuator_biasprm[idx.actuators[i], :3], [0.0, -joint.kp, -joint.kd])
        np.testing.assert_allclose(model.actuator_ctrlrange[idx.actuators[i]], joint.range)


def test_mass_and_height_are_human():
    model, data, (idx,) = _world()
    mass = model.body_subtreemass[idx.pelvis_body]
    assert 60.0 <= mass <= 75.0
    assert mass == pytest.approx(hc.TOTAL_MASS)
    # Thighs carry more than shins, the trunk the most: a plausible distribution.
    body_mass = {b.name: model.body_mass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "h0_" + b.name)]
                 for b in hc.BODIES}
    assert body_mass["torso"] > body_mass["right_thigh"] > body_mass["right_shin"] > body_mass["right_foot"]
    set_pose(model, data, idx, (0.0, 0.0, 0.0))
    extents = np.array([_geom_z_extent(model, data, g) for g in idx.geoms])
    height = extents[:, 1].max() - extents[:, 0].min()
    assert 1.65 <= height <= 1.80
    assert height == pytest.approx(hc.HEIGHT, abs=1e-3)


def test_standing_pose_puts_flat_soles_on_the_floor():
    model, data, (idx,) = _world()
    set_pose(model, data, idx, (0.3, -0.2, 1.0))
    for foot in idx.foot_geoms:
        low, _ = _geom_z_extent(model, data, foot)
        assert low == pytest.approx(-hc.REST_DEPTH, abs=1e-9)
        np.testing.assert_allclose(data.geom_xmat[foot].reshape(3, 3)[2], [0.0, 0.0, 1.0], atol=1e-9)  # flat
    # Every other geom is clear of the floor, so standing touches the floor with the feet only.
    others = np.setdiff1d(idx.geoms, idx.foot_geoms)
    assert min(_geom_z_extent(model, data, g)[0] for g in others) > 0.05
    assert set(data.contact.geom[:data.ncon].ravel()) == {0, *idx.foot_geoms}


def test_joint_ranges_are_radians_after_attach_and_mirror_exactly():
    model, _, (idx,) = _world()
    ranges = model.jnt_range[[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "h0_" + n) for n in hc.JOINT_NAMES]]
    np.testing.assert_allclose(ranges, [j.range for j in hc.JOINTS])
    assert np.all(np.abs(ranges) <= math.pi)
    table = {j.name: j for j in hc.JOINTS}
    for name, (other, sign) in hc.MIRROR.items():
        assert hc.MIRROR[other] == (name, sign)  # an involution
        lo, hi = table[name].range
        np.testing.assert_allclose(sorted((sign * lo, sign * hi)), table[other].range)
        assert table[name].kp == table[other].kp
    assert {n for n, (o, _) in hc.MIRROR.items() if o == n} == {"abdomen_x", "abdomen_y", "abdomen_z"}


def test_mirrored_pose_is_the_reflected_body():
    model, data, (idx,) = _world()
    rng = np.random.default_rng(0)
    angles = rng.uniform(-0.4, 0.4, hc.N_JOINTS)
    data.qpos[idx.qpos] = angles
    mujoco.mj_kinematics(model, data)
    xpos = {b.name: data.xpos[idx.pelvis_body + i].copy() for i, b in enumerate(hc.BODIES)}
    mirrored = np.array([0.0] * hc.N_JOINTS)
    for i, name in enumerate(hc.JOINT_NAMES):
        other, sign = hc.MIRROR[name]
        mirrored[hc.JOINT_NAMES.index(other)] = sign * angles[i]
    data.qpos[idx.qpos] = mirrored
    mujoco.mj_kinematics(model, data)
    for i, b in enumerate(hc.BODIES):
        twin = b.name.replace("left_", "@").replace("right_", "left_").replace("@", "right_")
        np.testing.assert_allclose(data.xpos[idx.pelvis_body + i], xpos[twin] * [1.0, -1.0, 1.0], atol=1e-12)


def test_stands_for_5_seconds_under_pd():
    model, data, (idx,) = _world()
    assert model.opt.timestep == conventions.SIM_DT
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    set_pose(model, data, idx, (0.0, 0.0, 0.0))
    start = data.qpos[:3].copy()
    heights = []
    for _ in range(5 * conventions.PHYSICS_HZ):
        mujoco.mj_step(model, data)
        heights.append(data.qpos[2])
    assert np.abs(np.array(heights) - hc.STANDING_PELVIS_HEIGHT).max() < 0.03
    assert np.linalg.norm(data.qpos[:2] - start[:2]) < 0.1  # did not walk off or slide
    up = data.xmat[idx.torso_body].reshape(3, 3)[:, 2]
    assert up[2] > math.cos(0.2)  # torso within ~11 deg of vertical
    assert np.abs(data.qpos[idx.qpos] - standing_angles()).max() < 0.1
    assert np.isin(idx.foot_geoms, data.contact.geom[:data.ncon]).all()
    assert _warnings(data) == {}


@pytest.mark.parametrize("seat_height", [0.42, 0.48])
def test_sits_on_a_box_seat_with_the_pelvis_geom(seat_height):
    """The sitting pose on a box seat stays put; after 1 s the pelvis capsule rests on the seat throughout."""
    spec = floor_spec()
    seat = spec.worldbody.add_geom(name="seat", type=mujoco.mjtGeom.mjGEOM_BOX,
                                   size=[0.22, 0.22, seat_height / 2], pos=[1.0, 0.5, seat_height / 2])
    seat.contype, seat.conaffinity = conventions.CONTACT_WORLD
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = HumanoidIndex.from_model(model, prefix)
    seat_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "seat")
    rest_z = seat_height + hc.SITTING_PELVIS_ABOVE_SEAT
    set_pose(model, data, idx, sitting_qpos((1.0, 0.5, seat_height), 0.7))
    assert data.qpos[2] == pytest.approx(rest_z - hc.REST_DEPTH)
    for step in range(3 * conventions.PHYSICS_HZ):
        mujoco.mj_step(model, data)
        pairs = data.contact.geom[:data.ncon]
        on_seat = ((pairs == seat_id).any(axis=1) & np.isin(pairs, idx.pelvis_geoms).any(axis=1)).any()
        assert on_seat or step < conventions.PHYSICS_HZ
    assert data.qpos[2] == pytest.approx(rest_z, abs=0.01)
    np.testing.assert_allclose(data.qpos[:2], [1.0, 0.5], atol=0.05)
    assert _warnings(data) == {}


def test_added_to_a_pipeline_scene_it_keeps_radians_and_sits_on_the_object():
    """A humanoid attached to a ``scene.build_scene_spec`` scene (degree-default compiler) on a box seat."""
    from scenesit.sim.scene import SceneBody, build_scene_spec

    corners = np.array([[x, y, z] for x in (-0.22, 0.22) for y in (-0.22, 0.22) for z in (0.0, 0.44)])
    spec = build_scene_spec([SceneBody("object_0", "stool", [corners + [2.0, 0.0, 0.0]])])
    (prefix,) = add_humanoids(spec, 1, prefix="person{}/")
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = HumanoidIndex.from_model(model, prefix)
    np.testing.assert_allclose(model.jnt_range[model.dof_jntid[idx.dof]], [j.range for j in hc.JOINTS])
    set_pose(model, data, idx, sitting_qpos((2.0, 0.0, 0.44), math.pi))
    for _ in range(conventions.PHYSICS_HZ):
        mujoco.mj_step(model, data)
    stool = model.body("object_0").id
    pairs = data.contact.geom[:data.ncon]
    touching = pairs[np.isin(pairs, idx.pelvis_geoms).any(axis=1)]
    assert (model.geom_bodyid[touching] == stool).any()
    assert _warnings(data) == {}


def test_pd_tracks_step_targets_while_standing():
    """Steps of arm and trunk targets settle within a few degrees in half a second, still standing."""
    model, data, (idx,) = _world()
    set_pose(model, data, idx, (0.0, 0.0, 0.0))
    moved = {"right_elbow": -1.3, "left_shoulder_1": -0.8, "right_shoulder_2": -0.6, "abdomen_z": 0.3}
    cols = [hc.JOINT_NAMES.index(n) for n in moved]
    target = standing_angles()
    target[cols] = list(moved.values())
    data.ctrl[idx.actuators] = target
    for _ in range(conventions.PHYSICS_HZ // 2):
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.qpos[idx.qpos[cols]], target[cols], atol=0.06)
    assert data.qpos[2] > hc.STANDING_PELVIS_HEIGHT - 0.03


def test_random_targets_stay_stable_at_240_hz():
    """Wild PD targets (the humanoid falls) never blow up the integrator."""
    model, data, (idx,) = _world()
    set_pose(model, data, idx, (0.0, 0.0, 0.0))
    rng = np.random.default_rng(1)
    lo, hi = model.actuator_ctrlrange[idx.actuators].T
    for step in range(3 * conventions.PHYSICS_HZ):
        if step % 15 == 0:
            data.ctrl[idx.actuators] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert np.isfinite(data.qpos).all() and np.abs(data.qvel).max() < 100.0
    assert _warnings(data) == {}


def test_add_humanoids_places_prefixed_copies_that_do_not_collide_with_each_other():
    model, data, idxs = _world(2, poses=[(0.0, 0.0, 0.0), (0.05, 0.0, math.pi / 2)])  # overlapping bodies
    assert [i.prefix for i in idxs] == ["h0_", "h1_"]
    assert model.nu == 2 * hc.N_JOINTS
    np.testing.assert_allclose(model.qpos0[idxs[1].root_qpos:idxs[1].root_qpos + 2], [0.05, 0.0])
    for idx, yaw in zip(idxs, (0.0, math.pi / 2)):
        set_pose(model, data, idx, (data.qpos[idx.root_qpos], data.qpos[idx.root_qpos + 1], yaw))
    for idx in idxs:
        np.testing.assert_array_equal(model.geom_contype[idx.geoms], conventions.CONTACT_HUMAN[0])
        np.testing.assert_array_equal(model.geom_conaffinity[idx.geoms], conventions.CONTACT_HUMAN[1])
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    pairs = data.contact.geom[:data.ncon]
    assert data.ncon == 16 and np.all((pairs == floor).any(axis=1))  # 4 corners x 4 feet, all on the floor
    assert not set(idxs[0].geoms) & set(idxs[1].geoms)


def test_bad_arguments_name_what_was_expected():
    with pytest.raises(ValueError, match=r"`poses` should hold n=2 .* got 1"):
        add_humanoids(floor_spec(), 2, poses=[(0.0, 0.0, 0.0)])
    with pytest.raises(ValueError, match="`prefix` should give distinct names"):
        add_humanoids(floor_spec(), 2, prefix="same_")
    model, data, (idx,) = _world()
    with pytest.raises(ValueError, match="no humanoid with prefix 'h7_'"):
        HumanoidIndex.from_model(model, "h7_")
    with pytest.raises(ValueError, match=r"`pose` should have 3 .* or 28 .* got 5"):
        set_pose(model, data, idx, np.zeros(5))


def test_standing_qpos_layout():
    qpos = standing_qpos(1.0, 2.0, math.pi / 2)
    assert qpos.shape == (28,) and qpos.dtype == np.float64
    np.testing.assert_allclose(qpos[:3], [1.0, 2.0, hc.STANDING_PELVIS_HEIGHT - hc.REST_DEPTH])
    np.testing.assert_allclose(qpos[3:7], [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    np.testing.assert_allclose(qpos[7:], standing_angles())
    assert qpos[7 + hc.JOINT_NAMES.index("left_knee")] == hc.KNEE_BEND
