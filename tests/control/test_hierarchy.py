"""The subtask driver sees what training saw; the rule-timed controller switches subtasks as documented."""
from __future__ import annotations

import math

import numpy as np

from scenesit.control.approach import front_point
from scenesit.control.hierarchy import ScriptedHierarchy, SubtaskDriver
from scenesit.control.policy import ActorCritic, Policy, load_policy
from scenesit.control.tasks import LeftTurn, RightTurn, Sit, Walk
from scenesit.control.vec_env import VecEnv
from scenesit.control.worlds import seat_world
from scenesit.schema import Seat

_SIZES = {"walk": 52, "left-turn": 54, "right-turn": 54, "sit": 57, "stop": 50, "step-back": 50}


def _policy(name: str) -> Policy:
    return Policy(name=name, net=ActorCritic(_SIZES[name], 21, (16, 16)), metadata={"subtask": name})


def _stool():
    box = np.array([[x, y, z] for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="stool", center=np.array([0.0, 0.0, 0.45]), forward=np.array([1.0, 0.0, 0.0]),
                size=np.array([0.5, 0.5]), height=0.45, has_backrest=False)
    return seat_world([box], seat, kind="stool"), seat


def test_driver_observation_matches_training() -> None:
    world, seat = _stool()
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    for _ in range(3):
        env.step(np.zeros((1, 21)))
    driver = SubtaskDriver(_policy("sit"))
    obs = driver.observe(world.model, env.batch.datas[0], world.idx, seat=seat)
    np.testing.assert_allclose(obs, env.observe()[0], atol=1e-12)
    env.close()
    walk = VecEnv(Walk, 1, seed=4)
    walk.reset()
    w = walk.batch.world(0)
    obs = SubtaskDriver(_policy("walk")).observe(w.model, walk.batch.datas[0], w.idx, target_xy=walk.task.target[0])
    np.testing.assert_allclose(obs, walk.observe()[0], atol=1e-12)
    walk.close()


def test_turn_driver_sees_the_turn_still_to_go_as_training_does() -> None:
    """From the clip's first frame (the hierarchy's turns start their clock at 0), several steps on."""
    for task in (LeftTurn, RightTurn):
        env = VecEnv(task, 1, config=task.with_overrides(rsi=0.0), seed=5)
        env.reset()
        w, d = env.batch.world(0), env.batch.datas[0]
        driver = SubtaskDriver(_policy(task.name))
        np.testing.assert_allclose(driver.observe(w.model, d, w.idx), env.observe()[0], atol=1e-12)
        rng = np.random.default_rng(1)
        for _ in range(40):
            driver.t += 1
            env.step(rng.normal(0, 0.1, (1, 21)))
        obs = driver.observe(w.model, d, w.idx)
        np.testing.assert_allclose(obs, env.observe()[0], atol=1e-12)
        assert 0 < obs[53] < 1
        env.close()


def test_driver_targets_are_reference_plus_residual() -> None:
    world, seat = _stool()
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    policy = _policy("sit")
    driver = SubtaskDriver(policy)
    d = env.batch.datas[0]
    residual = policy.act(driver.observe(world.model, d, world.idx, seat=seat))[0]
    targets = driver.act(world.model, d, world.idx, seat=seat)
    lo, hi = world.model.actuator_ctrlrange[world.idx.actuators].T
    np.testing.assert_allclose(targets, np.clip(driver.ref.joints[1] + residual, lo, hi))
    assert driver.t == 1
    env.close()


def test_scripted_switches_walk_turn_sit() -> None:
    """At the seat's front facing away from the seat's forward, it turns (the shorter way), then sits."""
    world, seat = _stool()
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    d = env.batch.datas[0]
    front = front_point(seat.center, seat.forward, seat.size[1])
    ctrl = ScriptedHierarchy({n: _policy(n) for n in _SIZES}, stop=False)
    from scenesit.sim.humanoid import standing_qpos
    env.batch.set_state(0, standing_qpos(front[0], front[1], math.pi / 2), np.zeros(27))  # facing +Y; seat faces +X
    ctrl.reset(world.model, d, world.idx, seat, front[None])
    assert ctrl.subtask == "right-turn"            # +Y -> +X is a quarter turn clockwise
    with_stop = ScriptedHierarchy({n: _policy(n) for n in _SIZES}, stop=True)
    with_stop.reset(world.model, d, world.idx, seat, front[None])
    assert with_stop.subtask == "right-turn"       # standing at the front already: no stop
    env.batch.set_state(0, standing_qpos(front[0], front[1] - 3.0, math.pi / 2), np.zeros(27))
    with_stop.reset(world.model, d, world.idx, seat, front[None])
    assert with_stop.subtask == "walk"
    for _ in range(30 + 1):                           # arrived while walking: the next decision stops
        env.batch.set_state(0, standing_qpos(front[0], front[1], math.pi / 2), np.zeros(27))
        with_stop.act(world.model, d, world.idx)
    assert with_stop.subtask == "stop"
    for _ in range(30 * 4):                           # the stop clip is 109 steps: the 5th decision turns
        env.batch.set_state(0, standing_qpos(front[0], front[1], math.pi / 2), np.zeros(27))
        with_stop.act(world.model, d, world.idx)
    assert with_stop.history == ["walk", "stop", "right-turn"]
    assert "right-turn-stage1" in with_stop.drivers      # a turn from a standstill runs its stage-1 policy
    env.batch.set_state(0, standing_qpos(front[0], front[1], 0.0), np.zeros(27))
    ctrl.reset(world.model, d, world.idx, seat, front[None])
    assert ctrl.subtask == "sit"
    env.batch.set_state(0, standing_qpos(3.0, 0.0, math.pi), np.zeros(27))
    policies = {n: _policy(n) for n in _SIZES}
    ctrl = ScriptedHierarchy(policies)
    ctrl.reset(world.model, d, world.idx, seat, np.array([[2.0, 0.0], front]))
    assert ctrl.subtask == "walk"
    ctrl.act(world.model, d, world.idx)
    assert ctrl.history == ["walk"] and ctrl.drivers["walk"].t == 1
    ctrl.set_waiting(True)
    assert ctrl.subtask == "wait"
    expected = SubtaskDriver(policies["stop"]).act(world.model, d, world.idx)
    np.testing.assert_allclose(ctrl.act(world.model, d, world.idx), expected)  # waiting runs the stop policy
    ctrl.set_waiting(False)
    assert ctrl.subtask == "wait"                      # told to go on mid-stop: the stop plays out first
    stop = next(d for d in ctrl.drivers.values() if d.name == "stop")
    while stop.t < stop.ref.n_steps - 1:
        ctrl.act(world.model, d, world.idx)
    ctrl.act(world.model, d, world.idx)
    assert ctrl.subtask == "walk" and ctrl.drivers["walk"].t == 1   # walks on from the clip's start
    ctrl.set_waiting(True)
    ctrl.set_waiting(False)                            # a wait asked for and taken back at once
    assert ctrl.subtask == "wait"
    env.close()


def _meta_policy(choice: int, target: tuple[float, float]) -> Policy:
    """A meta network whose output ignores its input: logits favour ``choice``, the target's mean is ``target``."""
    import torch

    from scenesit.control.policy import HybridActorCritic
    net = HybridActorCritic(57, 4, (8,))
    last = net.actor[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 0.0, *target]))
        last.bias[choice] = 5.0
    return Policy(name="meta", net=net, metadata={})


def test_learned_meta_picks_the_subtask_and_a_heading_frame_target() -> None:
    from scenesit.control.hierarchy import HierarchicalController
    from scenesit.sim.humanoid import standing_qpos
    world, seat = _stool()
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    d = env.batch.datas[0]
    env.batch.set_state(0, standing_qpos(2.0, 1.0, math.pi / 2), np.zeros(27))   # facing +Y
    subtasks = {n: _policy(n) for n in _SIZES}
    ctrl = HierarchicalController(_meta_policy(0, (1.0, 0.5)), subtasks)
    ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
    assert ctrl.subtask == "walk" and ctrl.name == "meta"
    np.testing.assert_allclose(ctrl.walk_target, [2.0 - 0.5, 1.0 + 1.0], atol=1e-6)   # (1, 0.5) ahead/left of +Y
    ctrl = HierarchicalController(_meta_policy(2, (0.0, 0.0)), subtasks)
    ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
    assert ctrl.subtask == "right-turn"
    for _ in range(30):
        ctrl.act(world.model, d, world.idx)
    assert ctrl.history == ["right-turn"]            # chosen again at the next decision: the clip goes on
    env.close()


def test_a_turn_chosen_against_the_turn_playing_waits_for_its_clip_to_end() -> None:
    """A learned meta switching from right turn to left turn mid-clip keeps the right turn until its clip has
    played (``finish_clips``; off: the switch as made), then takes the left turn."""
    from scenesit.control.hierarchy import HierarchicalController
    from scenesit.sim.humanoid import standing_qpos
    world, seat = _stool()
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    d = env.batch.datas[0]
    subtasks = {n: _policy(n) for n in _SIZES}
    for finish, want in ((True, ["right-turn"]), (False, ["right-turn", "left-turn"])):
        env.batch.set_state(0, standing_qpos(1.5, 0.0, math.pi), np.zeros(27))
        ctrl = HierarchicalController(_meta_policy(2, (0.0, 0.0)), subtasks, finish_clips=finish)
        ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
        ctrl._meta = _meta_policy(1, (0.0, 0.0))             # from now on the meta wants the left turn
        for _ in range(31):                                  # past the next decision, within the turn's clip
            ctrl.act(world.model, d, world.idx)
        assert ctrl.history == want, finish
    env.batch.set_state(0, standing_qpos(1.5, 0.0, math.pi), np.zeros(27))
    ctrl = HierarchicalController(_meta_policy(2, (0.0, 0.0)), subtasks)
    ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
    ctrl._meta = _meta_policy(1, (0.0, 0.0))
    turn = next(iter(ctrl.drivers.values()))
    for _ in range(600):
        if ctrl.history != ["right-turn"]:
            break
        ctrl.act(world.model, d, world.idx)
    assert ctrl.history == ["right-turn", "left-turn"] and turn.t >= turn.ref.n_steps - 1   # once it played out
    env.close()


def test_a_sit_chosen_facing_away_from_the_seat_becomes_the_turn_toward_it() -> None:
    from scenesit.control.hierarchy import SIT_FACING_TOL, HierarchicalController
    from scenesit.sim.humanoid import standing_qpos
    world, seat = _stool()                                   # the seat faces +X
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    d = env.batch.datas[0]
    subtasks = {n: _policy(n) for n in _SIZES}
    sit = 3                                                  # meta.SUBTASKS: walk, left-turn, right-turn, sit
    for yaw, want in ((0.2, "sit"), (math.pi / 2, "right-turn"), (-math.pi / 2, "left-turn"),
                      (SIT_FACING_TOL - 0.05, "sit"), (-SIT_FACING_TOL - 0.05, "left-turn")):
        env.batch.set_state(0, standing_qpos(0.6, 0.0, yaw), np.zeros(27))
        ctrl = HierarchicalController(_meta_policy(sit, (0.0, 0.0)), subtasks)
        ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
        assert ctrl.subtask == want, yaw
    env.batch.set_state(0, standing_qpos(0.6, 0.0, math.pi / 2), np.zeros(27))
    ctrl = HierarchicalController(_meta_policy(sit, (0.0, 0.0)), subtasks)
    ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
    turn = next(iter(ctrl.drivers.values()))
    while turn.t < turn.ref.n_steps - 1:                     # the turn plays out
        ctrl.act(world.model, d, world.idx)
    env.batch.set_state(0, standing_qpos(0.6, 0.0, math.pi / 2), np.zeros(27))   # still facing away
    for _ in range(30):
        ctrl.act(world.model, d, world.idx)
    assert ctrl.history == ["right-turn", "right-turn"] and turn.t < 30   # that turn again, from its start
    env.batch.set_state(0, standing_qpos(0.6, 0.0, math.pi / 2), np.zeros(27))
    ctrl = HierarchicalController(_meta_policy(sit, (0.0, 0.0)), subtasks, sit_facing_tol=None)
    ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
    assert ctrl.subtask == "sit"                             # the guard off: the choice as made
    env.close()


def test_a_sit_chosen_short_of_the_seat_becomes_a_step_back() -> None:
    """Facing the seat's way but further from it than the sit clip reaches: a step back first; within reach
    (or with the guard off) the sit as chosen."""
    from scenesit.control.hierarchy import SIT_FACING_TOL, SIT_REACH, HierarchicalController
    from scenesit.control.tasks.sit import start_distance
    from scenesit.sim.humanoid import standing_qpos
    world, seat = _stool()                                   # the seat faces +X, centre at the origin
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    d = env.batch.datas[0]
    subtasks = {n: _policy(n) for n in _SIZES}
    start = start_distance(float(seat.size[1]))
    for x, tol, want in ((start + SIT_REACH + 0.15, SIT_FACING_TOL, "step-back"),
                         (start + SIT_REACH - 0.15, SIT_FACING_TOL, "sit"), (start + SIT_REACH + 0.15, None, "sit")):
        env.batch.set_state(0, standing_qpos(x, 0.05, 0.1), np.zeros(27))
        ctrl = HierarchicalController(_meta_policy(3, (0.0, 0.0)), subtasks, sit_facing_tol=tol)
        ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
        assert ctrl.subtask == want, x
    env.close()


def test_a_step_back_the_guard_starts_plays_out_whatever_the_meta_chooses() -> None:
    """The guard's step back (a sit chosen short of the seat) is not cut off by the meta's next choice until its
    clip has played (``finish_clips``; off: the meta's turn at the next decision)."""
    from scenesit.control.hierarchy import SIT_REACH, HierarchicalController
    from scenesit.control.tasks.sit import start_distance
    from scenesit.sim.humanoid import standing_qpos
    world, seat = _stool()                                   # the seat faces +X, centre at the origin
    env = VecEnv(Sit, 1, worlds=[world], seed=2)
    env.reset()
    d = env.batch.datas[0]
    subtasks = {n: _policy(n) for n in _SIZES}
    x = start_distance(float(seat.size[1])) + SIT_REACH + 0.3
    for finish, want in ((True, ["step-back"]), (False, ["step-back", "left-turn"])):
        env.batch.set_state(0, standing_qpos(x, 0.0, 0.0), np.zeros(27))
        ctrl = HierarchicalController(_meta_policy(3, (0.0, 0.0)), subtasks, finish_clips=finish)
        ctrl.reset(world.model, d, world.idx, seat, np.zeros((0, 2)))
        ctrl._meta = _meta_policy(1, (0.0, 0.0))             # from now on the meta wants the left turn
        for _ in range(31):
            ctrl.act(world.model, d, world.idx)
        assert ctrl.history == want, finish
    env.close()


def test_a_meta_policy_trained_over_stand_ins_runs_them() -> None:
    """A meta policy's metadata ``policies`` names the shipped subtask policies it was trained over (the shipped ``meta``):
    the hierarchy runs those for it, and a policy given by the caller still wins."""
    from scenesit.control.hierarchy import HierarchicalController
    from scenesit.control.policy import meta_stand_ins, with_stand_in_nets

    meta = _meta_policy(3, (0.0, 0.0))
    meta.metadata["policies"] = {"sit": "sit-meta-goal"}
    assert {k: p.name for k, p in meta_stand_ins(meta).items()} == {"sit": "sit-meta-goal"}
    assert HierarchicalController(meta)._driver("sit").policy.name == "sit-meta-goal"
    assert HierarchicalController(meta)._driver("walk").policy.name == "walk"   # not named: the shipped one
    own = _policy("sit")
    assert HierarchicalController(meta, {"sit": own})._driver("sit").policy is own
    assert with_stand_in_nets("meta-planned", None) is None   # trained over the shipped subtasks: runs them
    assert set(with_stand_in_nets("meta", None)) == set(load_policy("meta").metadata["policies"])
