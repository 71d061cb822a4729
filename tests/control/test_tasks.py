"""Subtask tasks on real MuJoCo worlds: shapes, batched features, each reward term by hand, falls."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from scenesit.control.batch import BatchEnv, geom_mask, pelvis_on_seat
from scenesit.control.features import (chair_feature, chair_feature_batch, proprioception, proprioception_batch,
                                       walk_goal_batch, walk_goal_feature)
from scenesit.control.tasks import TASKS, LeftTurn, Walk
from scenesit.control.vec_env import VecEnv
from scenesit.control.worlds import floor_world


@pytest.mark.parametrize("name, obs_size", [("walk", 52), ("left-turn", 54), ("right-turn", 54), ("step-back", 50)])
def test_reset_step_shapes(name: str, obs_size: int) -> None:
    env = VecEnv(TASKS[name], 3, seed=0)
    obs = env.reset()
    assert obs.shape == (3, obs_size) and np.all(np.isfinite(obs))
    obs, reward, term, trunc, info = env.step(np.zeros((3, 21)))
    assert obs.shape == (3, obs_size) and reward.shape == (3,) and term.dtype == bool and trunc.dtype == bool
    terms = [v for k, v in info.items() if k.startswith("reward/")]
    np.testing.assert_allclose(np.sum(terms, axis=0), reward)   # the reward is the sum of its named terms
    env.close()


def test_batched_features_match_single() -> None:
    """The array forms used in training equal the per-humanoid features on a real, moving state."""
    env = VecEnv(Walk, 2, seed=3)
    env.reset()
    for _ in range(10):
        env.step(np.random.default_rng(0).normal(0, 0.2, (2, 21)))
    w, d = env.batch.world(0), env.batch.datas[0]
    sim = env.batch.sim
    np.testing.assert_allclose(proprioception_batch(sim.qpos, sim.qvel, sim.feet)[0],
                               proprioception(w.model, d, w.idx), atol=1e-12)
    seat = np.array([1.0, -2.0, 0.45])
    np.testing.assert_allclose(chair_feature_batch(sim.qpos[:1], seat[None], np.array([2.5]))[0],
                               chair_feature(w.model, d, w.idx, seat, 2.5), atol=1e-12)
    np.testing.assert_allclose(walk_goal_batch(sim.qpos[:1], np.array([[3.0, 4.0]]))[0],
                               walk_goal_feature(w.model, d, w.idx, np.array([3.0, 4.0])), atol=1e-12)
    env.close()


def _at_reference(task_cls, row: int):
    """A one-world env whose humanoid is put exactly in the reference state of ``row`` at time ``row``."""
    env = VecEnv(task_cls, 1, seed=0, config=task_cls.with_overrides(rsi=0.0, start_yaw_noise=0.0))
    env.reset()
    task = env.task
    env.batch.set_state(0, task.ref.qpos[row], task.ref.qvel[row])
    task.t[0], task.offset[0] = row, 0
    task.reset_goal(0, env.batch.world(0), env.batch.sim, env.rng)
    return env, task


def test_similarity_terms_by_hand() -> None:
    env, task = _at_reference(Walk, 20)
    sim = env.batch.sim
    terms = task.similarity_terms(sim)
    assert terms["pose"][0] == pytest.approx(0.5) and terms["velocity"][0] == pytest.approx(0.05)
    sim.qpos[0, 7 + 3] += 0.3                       # one joint off by 0.3 rad
    sim.qvel[0, 6 + 5] += 0.2                       # one joint velocity off by 0.2 rad/s
    terms = task.similarity_terms(sim)
    assert terms["pose"][0] == pytest.approx(0.5 * math.exp(-1.0 * 0.09))
    assert terms["velocity"][0] == pytest.approx(0.05 * math.exp(-10.0 * 0.04))
    sim.qpos[0, 7 + 3] += 2 * math.pi               # angles compare modulo a turn
    assert task.similarity_terms(sim)["pose"][0] == pytest.approx(0.5 * math.exp(-0.09))
    env.close()


def test_walk_goal_terms_by_hand() -> None:
    env, task = _at_reference(Walk, 10)
    sim = env.batch.sim
    assert task.goal_terms(sim)["root_velocity"][0] == pytest.approx(0.5)   # eq. 4 at the clip's velocity
    yaw = math.atan2(2 * sim.qpos[0, 3] * sim.qpos[0, 6], 1 - 2 * sim.qpos[0, 6] ** 2)
    sim.qvel[0, 0] += 0.1 * math.cos(yaw)         # 0.1 m/s faster along the heading
    sim.qvel[0, 1] += 0.1 * math.sin(yaw)
    assert task.goal_terms(sim)["root_velocity"][0] == pytest.approx(0.5 * math.exp(-10 * 0.01), rel=1e-6)
    task.stage = 2                                  # eq. 5: progress toward the target
    task.target[0] = sim.qpos[0, :2] + [2.0, 0.0]
    task.dist[0] = 2.0 + 0.01                       # 1 cm closer in one control step: V = -0.6 m/s
    assert task.goal_terms(sim)["progress"][0] == pytest.approx(0.1 / (1 + math.exp(10 * -0.6)), rel=1e-6)
    task.progress_weight, task.dist[0] = 0.5, 2.0 + 0.01   # stage 3's weight
    assert task.goal_terms(sim)["progress"][0] == pytest.approx(0.5 / (1 + math.exp(10 * -0.6)), rel=1e-6)
    env.close()


def test_turn_goal_term_by_hand() -> None:
    env, task = _at_reference(LeftTurn, 100)
    sim = env.batch.sim
    task.heading0[0] = task.ref.root_ypr[0, 0]
    assert task.goal_terms(sim)["root_rotation"][0] == pytest.approx(0.1)
    task.heading0[0] += 0.2                         # the reference heading 0.2 rad further round
    assert task.goal_terms(sim)["root_rotation"][0] == pytest.approx(0.1 * math.exp(-10 * 0.04), rel=1e-6)
    task.config.extra["rotation_weight"] = 0.5      # beyond the paper: the heading weighed 5x
    assert task.goal_terms(sim)["root_rotation"][0] == pytest.approx(0.5 * math.exp(-10 * 0.04), rel=1e-6)
    env.close()


def test_turn_observes_the_turn_still_to_go_and_the_clip_phase() -> None:
    env, task = _at_reference(LeftTurn, 100)
    sim = env.batch.sim
    task.heading0[0], task.offset[0] = task.ref.root_ypr[0, 0], 0   # began at the clip's first row
    rows = task.ref_rows()
    left = task.ref.root_ypr[-1, 0] - task.ref.root_ypr[rows[0], 0]  # what the clip still turns from row 100
    obs = env.observe()[0]
    assert obs.shape == (54,)
    assert math.atan2(obs[50], obs[51]) == pytest.approx(left, abs=1e-9) and left > 0.2
    # the yaw rate: the clip's own, the slope of its heading at that row
    slope = (task.ref.root_ypr[101, 0] - task.ref.root_ypr[99, 0]) * 30.0
    assert obs[52] == pytest.approx(slope, rel=0.05) and obs[52] > 0.2
    assert obs[53] == pytest.approx(rows[0] / (task.ref.n_steps - 1))
    task.heading0[0] += 0.3                          # the same body, a turn begun 0.3 rad further left
    obs = env.observe()[0]
    assert math.atan2(obs[50], obs[51]) == pytest.approx(left + 0.3, abs=1e-9)
    env.close()


def test_fall_terminates() -> None:
    """A humanoid dropped lying on the floor falls at once (a body geom on the floor, head low)."""
    env = VecEnv(Walk, 1, seed=0)
    env.reset()
    qpos = env.batch.sim.qpos[0].copy()
    qpos[2] = 0.15
    qpos[3:7] = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]   # pitched 90 degrees
    env.batch.set_state(0, qpos, np.zeros(27))
    _, _, term, trunc, info = env.step(np.zeros((1, 21)))
    assert term[0] and not trunc[0] and info["episode_length"][0] == 1
    env.close()


def test_batch_threads_match_one_thread() -> None:
    """Stepping on two threads gives the same states as on one."""
    out = []
    for threads in (1, 2):
        env = VecEnv(Walk, 4, seed=7, threads=threads)
        env.reset()
        for k in range(5):
            env.step(np.full((4, 21), 0.05 * k))
        out.append(env.batch.sim.qpos.copy())
        env.close()
    np.testing.assert_array_equal(out[0], out[1])


def test_pelvis_on_seat_footprint() -> None:
    """The success contact: pelvis on a box seat counts inside the footprint, not outside it."""
    from scenesit.control.worlds import seat_world
    from scenesit.schema import Seat
    box = np.array([[x, y, z] for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="stool", center=np.array([0.0, 0.0, 0.45]), forward=np.array([1.0, 0.0, 0.0]),
                size=np.array([0.5, 0.5]), height=0.45, has_backrest=False)
    world = seat_world([box], seat, kind="stool")
    env = BatchEnv([world], 1)
    from scenesit.sim.humanoid import sitting_qpos
    env.set_state(0, sitting_qpos(seat.center, 0.0), np.zeros(27))
    for _ in range(30):
        env.step(env.ctrl.copy())
    pelvis, seat_mask = geom_mask(world.model, world.idx.pelvis_geoms), geom_mask(world.model, world.seat_geoms)
    args = (pelvis, seat_mask, world.seat_center, world.seat_forward, world.seat_size)
    assert env.sim.on_seat[0] and pelvis_on_seat(world.model, env.datas[0], *args)
    assert not pelvis_on_seat(world.model, env.datas[0], pelvis, seat_mask, world.seat_center + [0.5, 0, 0],
                              world.seat_forward, world.seat_size)
    env.close()


def test_pelvis_touches_seat_without_a_listed_contact() -> None:
    """A pelvis resting just clear of the seat (no contact listed) still touches it within ``SEAT_TOUCH``, in
    ``BatchEnv`` and in ``pelvis_on_seat`` alike; a few centimetres higher it does not."""
    from scenesit.control.worlds import seat_world
    from scenesit.conventions import SEAT_TOUCH
    from scenesit.schema import Seat
    from scenesit.sim.humanoid import sitting_qpos
    box = np.array([[x, y, z] for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="stool", center=np.array([0.0, 0.0, 0.45]), forward=np.array([1.0, 0.0, 0.0]),
                size=np.array([0.5, 0.5]), height=0.45, has_backrest=False)
    world = seat_world([box], seat, kind="stool")
    env = BatchEnv([world], 1)
    masks = (geom_mask(world.model, world.idx.pelvis_geoms), geom_mask(world.model, world.seat_geoms))
    args = (world.seat_center, world.seat_forward, world.seat_size)
    resting = sitting_qpos(seat.center, 0.0)
    env.set_state(0, resting, np.zeros(27))
    gap = min(mujoco.mj_geomDistance(world.model, env.datas[0], int(p), int(g), 1.0, None)
              for p in world.idx.pelvis_geoms for g in world.seat_geoms)
    found = []
    for lift in (-gap + 0.4 * SEAT_TOUCH, -gap + 0.03):   # just clear of the seat, then 3 cm clear
        q = resting.copy()
        q[2] += lift
        env.set_state(0, q, np.zeros(27))
        d = env.datas[0]
        listed = any(int(a) in world.idx.pelvis_geoms and int(b) in world.seat_geoms or
                     int(b) in world.idx.pelvis_geoms and int(a) in world.seat_geoms for a, b in d.contact.geom[:d.ncon])
        assert not listed
        found.append((bool(env.sim.on_seat[0]), pelvis_on_seat(world.model, d, *masks, *args)))
    assert found == [(True, True), (False, False)]
    env.close()


def test_contact_facts_feet_body_on_floor_and_seat() -> None:
    """What ``BatchEnv`` reads from the contacts: both feet down and no fall when standing; a body on the floor
    when lying; nothing in the air; on the seat when seated, not when standing above it; touching the
    furniture in both."""
    import math

    from scenesit.control.worlds import floor_world, seat_world
    from scenesit.schema import Seat
    from scenesit.sim.humanoid import sitting_qpos, standing_qpos
    env = BatchEnv([floor_world()], 3)
    lying = standing_qpos(0.0, 0.0, 0.0)
    lying[2], lying[3:7] = 0.15, [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]   # on its side
    flying = standing_qpos(0.0, 0.0, 0.0)
    flying[2] += 0.5
    for i, q in enumerate((standing_qpos(0.0, 0.0, 0.0), lying, flying)):
        env.set_state(i, q, np.zeros(27))
    env.step(env.ctrl.copy())
    np.testing.assert_array_equal(env.sim.feet, [[1.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(env.sim.body_on_floor, [False, True, False])
    assert not env.sim.on_furniture.any()   # the floor is not furniture
    env.close()
    box = np.array([[x, y, z] for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="stool", center=np.array([0.0, 0.0, 0.45]), forward=np.array([1.0, 0.0, 0.0]),
                size=np.array([0.5, 0.5]), height=0.45, has_backrest=False)
    env = BatchEnv([seat_world([box], seat, kind="stool")], 2)
    env.set_state(0, sitting_qpos(seat.center, 0.0), np.zeros(27))
    env.set_state(1, standing_qpos(0.0, 0.0, 0.0), np.zeros(27))   # standing on the stool's top
    env.datas[1].qpos[2] += 0.45
    env.set_state(1, env.datas[1].qpos.copy(), np.zeros(27))
    assert env.sim.on_seat[0] and not env.sim.on_seat[1]
    assert env.sim.on_furniture.all()   # seated, and standing on it
    env.close()


def test_floor_world_has_one_humanoid() -> None:
    w = floor_world()
    assert w.model.nq == 28 and mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_GEOM, "floor") == w.floor_geom


def test_stand_starts_are_at_rest() -> None:
    """``stand_prob = 1``: every episode starts from the standing pose, still, with the clock at 0."""
    from scenesit.sim.humanoid import standing_angles
    env = VecEnv(Walk, 4, seed=0, config=Walk.with_overrides(stand_prob=1.0, extra={"stage": 2}))
    env.reset()
    sim = env.batch.sim
    assert np.all(sim.qvel == 0.0) and np.all(env.task.offset == 0) and np.all(env.task.t == 0)
    np.testing.assert_allclose(sim.qpos[:, 7:], np.tile(standing_angles(), (4, 1)))
    env.close()


def test_holistic_starts_at_a_zone1_spawn_facing_the_seat() -> None:
    """Every holistic start is the clip aligned to a DESIGN.md Zone-1 spawn: 1.75-2.25 m from the seat,
    in front of it, heading toward it within 15 degrees (a later clip time moved by the same motion)."""
    from scenesit.control.reference import angle_diff, yaw_pitch_roll
    from scenesit.control.tasks import Holistic
    env = VecEnv(Holistic, 6, config=Holistic.with_overrides(rsi=0.0, extra={"chairs": 2, "chair_seed": 0}), seed=4)
    env.reset()
    sim = env.batch.sim
    for i in range(6):
        w = env.batch.world(i)
        rel = sim.qpos[i, :2] - w.seat_center[:2]
        assert 1.7 < np.linalg.norm(rel) < 2.3 and rel @ w.seat_forward[:2] >= -0.05
        toward = math.atan2(-rel[1], -rel[0])
        yaw = yaw_pitch_roll(sim.qpos[i, 3:7])[0]
        assert abs(angle_diff(yaw, toward)) < math.radians(15.0 + 6.0)   # + the clip's gait sway at frame 0
    obs, reward, *_ = env.step(np.zeros((6, 21)))
    assert obs.shape == (6, 57) and np.all(np.isfinite(reward))
    env.close()


def test_sit_seated_term_pays_only_on_the_seat() -> None:
    """``seated_reward`` pays its weight on the steps the pelvis is on the seat, and is absent by default."""
    from scenesit.sim.humanoid import sitting_qpos
    cls = TASKS["sit"]
    plain = VecEnv(cls, 2, config=cls.with_overrides(rsi=0.0), seed=3)
    plain.reset()
    assert "reward/seated" not in plain.step(np.zeros((2, 21)))[4]
    plain.close()
    env = VecEnv(cls, 2, config=cls.with_overrides(rsi=0.0, extra={"seated_reward": 0.5}), seed=3)
    env.reset()
    world = env.batch.world(0)
    yaw = math.atan2(world.seat_forward[1], world.seat_forward[0])
    env.batch.set_state(0, sitting_qpos(world.seat_center, yaw), np.zeros(27))
    info = env.step(np.zeros((2, 21)))[4]  # one step: the clip's standing targets soon lift it off
    on_seat = env.batch.sim.on_seat
    assert on_seat[0] and not on_seat[1]  # row 1 still stands at the clip's start
    np.testing.assert_allclose(info["reward/seated"], 0.5 * on_seat)
    env.close()


def test_step_back_succeeds_only_standing_still_behind_its_start() -> None:
    """``tasks.step_back``: success needs the root at least half the clip's travel behind its start,
    along the start heading, slower than 0.2 m/s, and no fall."""
    from scenesit.sim.humanoid import standing_qpos
    cls = TASKS["step-back"]
    env = VecEnv(cls, 1, config=cls.with_overrides(rsi=0.0), seed=5)
    env.reset()
    task, x0, y0, yaw = env.task, *env.task.start_xy[0], env.task.start_yaw[0]
    back = np.array([-np.cos(yaw), -np.sin(yaw)])
    for dist, speed, ok in ((0.2, 0.0, True), (0.1, 0.0, False), (0.2, 0.5, False), (-0.2, 0.0, False)):
        qvel = np.zeros(27)
        qvel[0] = speed
        env.batch.set_state(0, standing_qpos(x0 + dist * back[0], y0 + dist * back[1], yaw), qvel)
        np.testing.assert_allclose(task.travelled_back(env.batch.sim), [dist], atol=1e-9)
        assert bool(task.success(env.batch.sim)[0]) is ok, (dist, speed)
    env.close()


def test_seat_geom_boxes_hold_their_geoms_and_keep_every_touch() -> None:
    """``geom_boxes`` bounds each seat hull (its mesh vertices in the world); the touch points found through
    them equal those of measuring every seat geom, with the pelvis swept over and around a chair."""
    import mujoco
    from scenesit.control.batch import _touch_points, geom_boxes
    from scenesit.control.worlds import procedural_chair_worlds
    from scenesit.conventions import SEAT_TOUCH
    from scenesit.sim.humanoid import sitting_qpos
    world = procedural_chair_worlds(1, seed=3, styles=("armchair",))[0]
    m, d = world.model, mujoco.MjData(world.model)
    mujoco.mj_forward(m, d)
    seat = [int(g) for g in world.seat_geoms]
    boxes = geom_boxes(m, d, seat)
    for g, lo, hi in boxes:
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            k = m.geom_dataid[g]
            verts = m.mesh_vert[m.mesh_vertadr[k]:m.mesh_vertadr[k] + m.mesh_vertnum[k]]
            world_verts = d.geom_xpos[g] + verts @ d.geom_xmat[g].reshape(3, 3).T
            assert np.all(world_verts >= np.array(lo) - 1e-9) and np.all(world_verts <= np.array(hi) + 1e-9)
    pelvis = [int(g) for g in world.idx.pelvis_geoms]
    fromto, touched = np.zeros(6), 0
    rng = np.random.default_rng(0)
    for _ in range(60):
        center = world.seat_center + rng.uniform([-0.4, -0.4, -0.05], [0.4, 0.4, 0.25])
        d.qpos[:28] = sitting_qpos(center, float(rng.uniform(-np.pi, np.pi)))
        mujoco.mj_forward(m, d)
        every = [fromto[3:].copy() for p in pelvis for g in seat
                 if mujoco.mj_geomDistance(m, d, p, g, SEAT_TOUCH, fromto) < SEAT_TOUCH]
        found = _touch_points(m, d, pelvis, boxes)
        np.testing.assert_allclose(found, np.array(every).reshape(-1, 3))
        touched += len(found) > 0
    assert touched >= 5   # the sweep does touch the chair
