"""The meta environment: spawn zones, one decision = 30 control steps, reward and episode bookkeeping."""
from __future__ import annotations

import math

import numpy as np
import pytest

from scenesit.control.meta import (DECISION_STEPS, FAR_RANGE, PAPER_SIZE, PLAN_SIZE, SUBTASKS, ZONES, MetaEnv,
                                   footprints, plan_feature, spawn_pose)
from scenesit.control.policy import ActorCritic
from scenesit.control.worlds import seat_world
from scenesit.schema import Seat


@pytest.fixture(scope="module")
def box_world():
    box = np.array([[x, y, z] for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="stool", center=np.array([0.0, 0.0, 0.45]),
                forward=np.array([0.0, 1.0, 0.0]), size=np.array([0.5, 0.5]), height=0.45, has_backrest=False)
    return seat_world([box], seat, kind="stool")


def test_footprint_sides_are_measured_apart(box_world) -> None:
    """A bench's end place (the bench 1.3 m to the seat's left, 0.25 m to its right) has a footprint that long
    on its left only; a stool centred on its seat is as wide on both sides and covers its half width."""
    bench = np.array([[x, y, z] for x in (-0.2, 0.2) for y in (-0.25, 1.3) for z in (0.0, 0.45)])
    seat = Seat(id=0, object_id=0, kind="bench", center=np.array([0.0, 0.0, 0.45]),
                forward=np.array([1.0, 0.0, 0.0]), size=np.array([0.5, 0.4]), height=0.45, has_backrest=False)
    sides, back = footprints([seat_world([bench], seat, kind="bench"), box_world])
    assert sides[0, 1] >= 1.3 and sides[0, 0] >= 0.25 and sides[0, 1] - sides[0, 0] > 0.8
    assert sides[1, 0] == pytest.approx(sides[1, 1]) and sides[1, 0] >= 0.25
    assert back[0] <= -0.2 and back[1] <= -0.25


def _nets() -> dict:
    sizes = {"walk": 52, "left-turn": 50, "right-turn": 50, "sit": 57, "stop": 50, "step-back": 50}
    return {s: ActorCritic(sizes[s], 21, (16, 16)) for s in SUBTASKS}


@pytest.mark.parametrize("zone", [1, 2, 3, 4])
def test_spawn_protocol(box_world, zone: int) -> None:
    rng = np.random.default_rng(zone)
    lo, hi = ZONES[zone]
    near, far = FAR_RANGE if zone == 4 else (1.75, 2.25)
    radii = []
    for _ in range(200):
        x, y, yaw = spawn_pose(box_world.seat_center, box_world.seat_forward, zone, rng)
        r = math.hypot(x, y)
        phi = math.degrees(abs(math.remainder(math.atan2(y, x) - math.pi / 2, 2 * math.pi)))  # from forward (+Y)
        toward = math.atan2(-y, -x)
        assert near <= r <= far and lo - 1e-9 <= phi <= hi + 1e-9
        assert abs(math.degrees(math.remainder(yaw - toward, 2 * math.pi))) <= 15.0 + 1e-9
        radii.append(r)
    assert max(radii) - min(radii) > 0.8 * (far - near)  # the whole range is drawn


def test_one_decision_is_thirty_control_steps(box_world) -> None:
    env = MetaEnv(2, policies=_nets(), worlds=[box_world], seed=0)
    env.reset()
    t0 = env.batch.datas[0].time
    obs, reward, term, trunc, info = env.step(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]))
    assert DECISION_STEPS == 30
    assert env.batch.datas[0].time - t0 == pytest.approx(30 * 4 / 240)
    assert obs.shape == (2, PAPER_SIZE + PLAN_SIZE) == (2, 69) and reward.shape == (2,)
    np.testing.assert_array_equal(obs[:, PAPER_SIZE + 5:PAPER_SIZE + 11], np.eye(6)[[0, 1]])   # what runs
    assert list(env.choice) == [0, 1] and list(env.clock) == [30, 30]
    env.step(np.array([[0.0, 1.0, 0.0], [2.0, 0.0, 0.0]]))   # walk again continues its clock; a new turn restarts
    assert list(env.clock) == [60, 30]
    env.close()


def test_plan_feature_in_the_heading_frame() -> None:
    """Facing +Y at the origin, a path (0, 2) -> (1, 2): the pursuit point 1.2 m on, the end, the length
    left, then the running subtask and its clip's progress."""
    legs = [np.array([0.0, 2.0]), np.array([1.0, 2.0])]
    f = plan_feature(np.zeros(2), math.pi / 2, legs, SUBTASKS.index("walk"), 27, 108)
    np.testing.assert_allclose(f[0:2], [1.2, 0.0], atol=1e-12)        # straight ahead, on the first leg
    np.testing.assert_allclose(f[2:4], [2.0, -1.0], atol=1e-12)       # the end: 2 m ahead, 1 m to the right
    assert f[4] == pytest.approx(3.0) and f[11] == pytest.approx(0.25)
    np.testing.assert_array_equal(f[5:11], np.eye(6)[0])
    empty = plan_feature(np.array([3.0, 4.0]), 0.0, [], -1, 0, 0)       # no path, nothing running yet
    np.testing.assert_array_equal(empty, np.zeros(PLAN_SIZE))


def test_walk_target_is_in_the_heading_frame(box_world) -> None:
    env = MetaEnv(1, policies=_nets(), worlds=[box_world], seed=3)
    env.reset()
    q = env.batch.sim.qpos[0]
    yaw = math.atan2(2 * (q[3] * q[6] + q[4] * q[5]), 1 - 2 * (q[5] ** 2 + q[6] ** 2))
    start = q[:2].copy()
    env.step(np.array([[0.0, 2.0, 0.5]]))
    expected = start + [2.0 * math.cos(yaw) - 0.5 * math.sin(yaw), 2.0 * math.sin(yaw) + 0.5 * math.cos(yaw)]
    np.testing.assert_allclose(env.target[0], expected, atol=1e-9)
    env.close()


def test_meta_curriculum_trains_selects_and_ships(tmp_path) -> None:
    """Two tiny zone stages: the second starts from the first's weights; each ships with its lineage."""
    from scenesit.control.curriculum import Stage, run_curriculum
    from scenesit.control.policy import load_net

    tiny = {"n_steps": 4, "action_std": 0.3, "hidden": (16, 16), "checkpoint_minutes": 0.0}
    stages = (Stage("m1", "meta", 4 * 4 * 2, "m1", overrides={"zones": [1], "chairs": 2}, args=tiny),
              Stage("m2", "meta", 4 * 4 * 1, "m2", init_from="m1", overrides={"zones": [1, 2], "chairs": 2}, args=tiny))
    run_curriculum(tmp_path / "runs", stages=stages, n_envs=4, progress=False, policies_dir=tmp_path)
    for name in ("m1", "m2"):
        net = load_net(tmp_path / f"{name}.pt")
        assert net.obs_size == 69 and net.n_choices == len(SUBTASKS)
    import json
    meta = json.loads((tmp_path / "m2.json").read_text())
    assert meta["stages"] == ["m1", "m2"] and meta["samples"] == 48
    config = json.loads((tmp_path / "runs" / "m2" / "config.json").read_text())
    assert config["init_from"].endswith("m1/policy.pt") and config["task_overrides"]["zones"] == [1, 2]


def test_a_meta_net_with_fewer_choices_loads_unchanged_and_rarely_picks_the_new_one() -> None:
    import torch

    from scenesit.control.policy import HybridActorCritic
    torch.manual_seed(0)
    old, new = HybridActorCritic(57, 5, (16, 16)), HybridActorCritic(57, 6, (16, 16))
    old.norm.update(np.random.default_rng(0).normal(size=(64, 57)))
    new.load_fewer_choices(old)
    obs = torch.randn(32, 57)
    a, b = old.distribution(obs), new.distribution(obs)
    torch.testing.assert_close(a.gauss.mean, b.gauss.mean)
    # the old choices keep their odds against each other; the new one starts unlikely
    torch.testing.assert_close(a.log_p - a.log_p[:, :1], b.log_p[:, :5] - b.log_p[:, :1])
    assert float(b.log_p[:, 5].exp().max()) < 0.05
    torch.testing.assert_close(old.value(obs), new.value(obs))
    with pytest.raises(ValueError):
        old.load_fewer_choices(new)


def test_meta_training_chairs_follow_their_seed() -> None:
    """``chair_seed`` picks the procedural chairs a meta run trains on (default 0: the 12 every meta stage
    before ``meta-chairs`` met): the same seed gives the same chairs, another seed others."""
    from scenesit.control.ppo import Args, _make_env_and_net

    def seat_heights(overrides: dict) -> list[float]:
        env, _ = _make_env_and_net(Args(task="meta", n_envs=2, task_overrides={"chairs": 2, **overrides}))
        try:
            return [float(env.batch.world(i).seat_center[2]) for i in range(2)]
        finally:
            env.close()

    default = seat_heights({})
    assert seat_heights({"chair_seed": 0}) == default
    assert seat_heights({"chair_seed": 10}) != default


def test_a_subtask_stage_stands_in_for_a_meta_policys_subtask_when_it_ships(tmp_path) -> None:
    """``Stage.stand_in_for``: a subtask fine-tuned on a meta policy's hand-overs, once shipped, is what that meta
    policy runs for its subtask (its metadata's ``policies``); the meta policy's other entries stay."""
    import json

    from scenesit.control.curriculum import Stage, run_curriculum

    tiny = {"n_steps": 4, "hidden": (16, 16), "checkpoint_minutes": 0.0}
    stages = (Stage("m", "meta", 4 * 4, "m", overrides={"zones": [1], "chairs": 2}, args={**tiny, "action_std": 0.3}),
              Stage("s", "sit", 4 * 4, "s2", overrides={"extra": {"chairs": 2}}, args=tiny, stand_in_for="m"))
    run_curriculum(tmp_path / "runs", stages=stages[:1], n_envs=4, progress=False, policies_dir=tmp_path)
    doc = json.loads((tmp_path / "m.json").read_text())
    doc["policies"] = {"left-turn": "left-turn-goal"}
    (tmp_path / "m.json").write_text(json.dumps(doc))
    run_curriculum(tmp_path / "runs", stages=stages[1:], n_envs=4, progress=False, policies_dir=tmp_path)
    assert json.loads((tmp_path / "m.json").read_text())["policies"] == {"left-turn": "left-turn-goal", "sit": "s2"}
    assert (tmp_path / "s2.pt").is_file()


@pytest.mark.parametrize("penalty", [0.0, 0.5])
def test_touching_the_seating_object_outside_the_sit_costs_the_bump_penalty(box_world, penalty: float) -> None:
    """A humanoid standing with a foot in the stool's side: walking or turning there costs ``bump_penalty``
    (0 by default, the paper's eq. 8 alone); sitting from there costs nothing, nor walking in open floor."""
    from scenesit.sim.humanoid import standing_qpos
    env = MetaEnv(4, policies=_nets(), worlds=[box_world], seed=0, bump_penalty=penalty)
    env.reset()
    for i, (x, y) in enumerate([(0.3, 0.0), (0.3, 0.0), (0.3, 0.0), (1.5, 0.0)]):
        env.batch.set_state(i, standing_qpos(x, y, math.pi / 2), np.zeros(27))
    assert env.batch.sim.on_furniture[:3].all() and not env.batch.sim.on_furniture[3]
    walk, turn, sit = (SUBTASKS.index(s) for s in ("walk", "left-turn", "sit"))
    info = env.step(np.array([[walk, 1.0, 0.0], [turn, 0.0, 0.0], [sit, 0.0, 0.0], [walk, 1.0, 0.0]]))[4]
    np.testing.assert_allclose(info["reward/bump"], [-penalty, -penalty, 0.0, 0.0])
    going = np.setdiff1d(np.arange(4), info.get("done_ids", []))   # the episode's flag (``evaluate``'s bumped)
    np.testing.assert_array_equal(env.bumped[going], np.array([True, True, False, False])[going])
    env.close()
