"""The multi-person loop: the scripted baseline stands still and never sits; a person the test puts
on a seat (holding the sitting pose) is detected seated after 3 s of contact; the traffic rule makes
the higher id wait and re-plan around a lower id in its way."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from scenesit.populate.controller import HoldPoseController, PersonController
from scenesit.populate.freespace import free_space
from scenesit.populate.room import plan_room, populate_model
from scenesit.populate.seating import front_point
from scenesit.populate.simulate import Person, SimParams, simulate
from scenesit.sim import HumanoidIndex, add_humanoids, set_pose, sitting_qpos
from scenesit.sim.humanoid_constants import JOINT_NAMES, SITTING_ANGLES
from scenesit.sim.scene_io import load_scene


class _HoldSitting:
    """Test-only: holds the sitting pose's PD targets (the test seats the body itself)."""

    subtask = "sit"

    def reset(self, model, data, idx, seat, waypoints) -> None:
        self.targets = np.array([SITTING_ANGLES.get(n, 0.0) for n in JOINT_NAMES])

    def act(self, model, data, idx) -> np.ndarray:
        return self.targets

    def set_waypoints(self, waypoints) -> None:
        pass


def _populated(room_dir, n, make, seed=0):
    spec, doc = load_scene(room_dir)
    plan = plan_room(spec.compile(), doc.seats, n, np.random.default_rng(seed))
    model, data, people = populate_model(spec, plan, make)
    return plan, model, data, people


def test_hold_pose_people_stand_where_they_spawn_and_nobody_sits(room_dir):
    assert isinstance(HoldPoseController(), PersonController)
    plan, model, data, people = _populated(room_dir, 4, lambda k: HoldPoseController())
    res = simulate(model, data, people, SimParams(duration_s=3.0, take_turns=False), space=plan.space)
    assert res.qpos.shape == (181, model.nq) and res.time[-1] == pytest.approx(3.0)
    assert res.pelvis.shape == (181, 4, 3) and res.subtask.shape == (181, 4)
    assert np.all(res.pelvis[:, :, 2] > 0.85)  # standing all along
    np.testing.assert_allclose(res.pelvis[-1, :, :2], plan.starts[:, :2], atol=0.1)
    for out in res.people:
        assert not out.success and out.time_to_sit is None and out.fell_at is None
        # standing the whole time ("wait" while the traffic rule has them yield to a neighbour on the open floor)
        assert out.subtasks[0] == "stand" and set(out.subtasks) <= {"stand", "wait"} and out.min_dist > 0.5
    assert res.max_penetration_people == 0.0 and res.final_penetration_furniture < 0.005


def test_a_person_held_on_the_seat_is_seated_after_three_seconds(room_dir):
    plan, model, data, people = _populated(room_dir, 2, lambda k: _HoldSitting() if k == 0 else HoldPoseController())
    seat = people[0].seat
    set_pose(model, data, people[0].idx, sitting_qpos(seat.center, seat.yaw))
    res = simulate(model, data, people, SimParams(duration_s=5.0, take_turns=False), space=plan.space)
    sat, stood = res.people
    assert sat.success and sat.time_to_sit < 0.3 and sat.min_dist < 0.25 and sat.subtasks == ["sit"]
    assert not stood.success
    assert res.time[-1] == pytest.approx(5.0)  # the other never sits: no early stop


def test_the_run_stops_once_everybody_sits(room_dir):
    plan, model, data, people = _populated(room_dir, 1, lambda k: _HoldSitting())
    seat = people[0].seat
    set_pose(model, data, people[0].idx, sitting_qpos(seat.center, seat.yaw))
    res = simulate(model, data, people, SimParams(duration_s=10.0, linger_s=0.5), space=plan.space)
    assert res.people[0].success
    assert res.time[-1] == pytest.approx(res.people[0].time_to_sit + 3.0 + 0.5, abs=0.05)


def _two_in_a_row(room_dir, first_lying: bool = False):
    """Person 0 0.8 m ahead of person 1 on the way to seat 0 (standing, or lying across the way); both hold their pose."""
    from scenesit.sim import standing_qpos
    spec, doc = load_scene(room_dir)
    space = free_space(spec.compile())
    poses = [(-0.5, 1.0, 0.0), (-1.3, 1.0, 0.0)]
    prefixes = add_humanoids(spec, 2, poses=poses, collide=True)
    model = spec.compile()
    data = mujoco.MjData(model)
    seat = doc.seats[0]
    people = []
    for k, (prefix, pose) in enumerate(zip(prefixes, poses)):
        idx = HumanoidIndex.from_model(model, prefix)
        q = standing_qpos(*pose)
        if k == 0 and first_lying:
            q[2], q[3:7] = 0.15, [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]   # lying across the way (along y)
        set_pose(model, data, idx, q)
        people.append(Person(prefix.rstrip("_"), idx, seat, np.flatnonzero(model.geom_bodyid == model.body("object_0").id),
                             np.array(pose), front_point(seat)[None], HoldPoseController()))
    return model, data, people, space, poses


def test_the_higher_id_waits_then_replans_around_a_lower_id_in_its_way(room_dir):
    model, data, people, space, poses = _two_in_a_row(room_dir)
    res = simulate(model, data, people, SimParams(duration_s=3.0, take_turns=False), space=space)
    first, second = res.people
    assert first.waited_s == 0.0 and first.replans == 0
    assert second.waited_s >= 1.5 and second.replans >= 1 and "wait" in second.subtasks
    detour = np.vstack([poses[1][:2], second.waypoints])
    t = np.linspace(0, 1, 50)[:, None]
    gap = min(np.linalg.norm(a + t * (b - a) - poses[0][:2], axis=1).min() for a, b in zip(detour[:-1], detour[1:]))
    assert gap > 0.5  # the new path keeps clear of person 0


def test_a_walker_goes_round_someone_lying_in_its_way_without_stopping(room_dir):
    model, data, people, space, poses = _two_in_a_row(room_dir, first_lying=True)
    res = simulate(model, data, people, SimParams(duration_s=3.0, take_turns=False), space=space)
    lying, walker = res.people
    assert lying.fell_at is not None and lying.fell_at < 0.1
    assert walker.replans >= 1 and walker.waited_s == 0.0 and "wait" not in walker.subtasks
    body = data.geom_xpos[people[0].idx.geoms, :2]
    detour = np.vstack([poses[1][:2], walker.waypoints])
    t = np.linspace(0, 1, 50)[:, None]
    gap = min(np.linalg.norm((a + t * (b - a))[:, None] - body[None], axis=2).min()
              for a, b in zip(detour[:-1], detour[1:]))
    assert gap > 0.3  # clear of every part of the body, not its pelvis alone


def test_a_walker_goes_round_someone_stopped_for_it_without_stopping(room_dir):
    from scenesit.populate.simulate import PersonOutcome
    from scenesit.populate.traffic import Traffic, TrafficParams

    model, data, people, space, poses = _two_in_a_row(room_dir)
    behind, ahead = people[1], people[0]
    people = [behind, ahead]   # head-on: id 0 walks on toward the seat, id 1 comes the other way
    outcomes = [PersonOutcome(waypoints=front_point(behind.seat)[None]), PersonOutcome(waypoints=np.array([[-3.0, 1.0]]))]
    rule = Traffic(people, TrafficParams())
    mujoco.mj_forward(model, data)
    rule.check(model, data, 0.0, outcomes, space)
    assert ahead.controller.subtask == "wait" and behind.controller.subtask != "wait"   # id 1 yields to id 0
    assert outcomes[0].replans == 0                                   # id 0 has right of way, nobody stopped yet
    rule.check(model, data, 0.5, outcomes, space)
    assert outcomes[0].replans == 1 and outcomes[0].waited_s == 0.0 and behind.controller.subtask != "wait"
    detour = np.vstack([poses[1][:2], outcomes[0].waypoints])
    t = np.linspace(0, 1, 50)[:, None]
    gap = min(np.linalg.norm(a + t * (b - a) - poses[0][:2], axis=1).min() for a, b in zip(detour[:-1], detour[1:]))
    assert gap > 0.5  # round the one stopped, not into them


def test_people_bound_for_neighbouring_seats_take_turns(room_dir):
    spec, doc = load_scene(room_dir)
    fronts = np.array([front_point(s) for s in doc.seats])
    gaps = np.linalg.norm(fronts[:, None] - fronts[None], axis=2) + 9 * np.eye(len(fronts))
    a, b = np.unravel_index(np.argmin(gaps), gaps.shape)
    assert gaps[a, b] < 1.5  # the default room has neighbouring seats
    space = free_space(spec.compile())
    poses = [(-0.5, 1.0, 0.0), (0.6, 1.0, 0.0)]  # the second behind the first: nobody in anyone's way
    prefixes = add_humanoids(spec, 2, poses=poses, collide=True)
    model = spec.compile()
    data = mujoco.MjData(model)
    people = []
    for prefix, pose, k in zip(prefixes, poses, (a, b)):
        idx = HumanoidIndex.from_model(model, prefix)
        set_pose(model, data, idx, pose)
        people.append(Person(prefix.rstrip("_"), idx, doc.seats[k], np.zeros(0, dtype=np.int64), np.array(pose),
                             front_point(doc.seats[k])[None], HoldPoseController()))
    res = simulate(model, data, people, SimParams(duration_s=1.0), space=space)
    first, second = res.people
    assert first.departed_at == 0.0 and first.subtasks == ["stand"]
    # the second stands waiting until the first is out of its 1 s, then has its own 1 s
    assert second.departed_at == pytest.approx(1.0) and second.subtasks == ["wait", "stand"]
    assert res.time[-1] == pytest.approx(2.0, abs=0.02)
    assert np.all(res.pelvis[:, :, 2] > 0.85)  # standing still while waiting: nobody falls
    alone = simulate(*_fresh(model, poses, people), SimParams(duration_s=1.0, take_turns=False), space=space)
    assert [o.departed_at for o in alone.people] == [0.0, 0.0] and alone.time[-1] == pytest.approx(1.0, abs=0.02)


def _fresh(model, poses, people):
    """A new MjData with the people posed again, and the same people."""
    data = mujoco.MjData(model)
    for p, pose in zip(people, poses):
        set_pose(model, data, p.idx, pose)
    mujoco.mj_forward(model, data)
    return model, data, people


def test_controllers_by_name_or_by_module_path():
    from scenesit.errors import InputError
    from scenesit.populate.controller import make_controller

    assert isinstance(make_controller("hold-pose"), HoldPoseController)
    assert isinstance(make_controller("scenesit.populate.controller:HoldPoseController"), HoldPoseController)
    with pytest.raises(InputError, match=r"unknown controller 'x': expected one of .*hold-pose.* or module:callable"):
        make_controller("x")
    with pytest.raises(InputError, match="does not load"):
        make_controller("scenesit.nope:Thing")
    with pytest.raises(InputError, match="not a PersonController"):
        make_controller("collections:OrderedDict")


def test_a_shipped_meta_policy_by_name_is_the_learned_hierarchy_with_it():
    import torch

    from scenesit.control.hierarchy import LearnedHierarchy
    from scenesit.errors import InputError
    from scenesit.populate.controller import controller_names, make_controller, meta_policy_names

    names = meta_policy_names()
    assert {"meta", "meta-planned", "meta-clone"} <= set(names) and "sit" not in names
    assert set(names) <= set(controller_names())
    a, b = make_controller("meta-planned"), make_controller("meta")
    assert isinstance(a, LearnedHierarchy) and a.name == "meta-planned" and b.name == "meta"
    pa, pb = a._meta.net.state_dict(), b._meta.net.state_dict()
    assert any(not torch.equal(pa[k], pb[k]) for k in pa)  # a different network, not the default one
    with pytest.raises(InputError, match="unknown controller 'sit'"):
        make_controller("sit")  # a subtask policy is no person controller


def test_a_given_subtask_policy_runs_in_place_of_the_shipped_one():
    from scenesit.control.policy import POLICIES_DIR, load_policy_file
    from scenesit.errors import InputError
    from scenesit.populate.controller import make_controller

    given = load_policy_file("sit", POLICIES_DIR / "sit-stage1.pt")
    for name in ("scripted", "meta-planned"):
        controller = make_controller(name, {"sit": given})
        assert controller._driver("sit", after="left-turn").policy is given  # the fine-tuned sit's place
        assert make_controller(name)._driver("sit", after="left-turn").policy.metadata["name"] == "sit"
    with pytest.raises(InputError, match="controller 'hold-pose' runs no subtask policies"):
        make_controller("hold-pose", {"sit": given})
    with pytest.raises(InputError, match="unknown controller 'x'"):
        make_controller("x", {"sit": given})


def test_planning_keeps_clear_of_every_part_of_someone_lying_on_the_floor(room_dir):
    from scenesit.populate.simulate import PersonOutcome
    from scenesit.populate.traffic import LYING_MARGIN, obstacles
    from scenesit.sim import standing_qpos

    spec, doc = load_scene(room_dir)
    space = free_space(spec.compile())
    prefixes = add_humanoids(spec, 2, poses=[(-0.5, 1.0, 0.0), (0.6, 1.0, 0.0)], collide=True)
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = [HumanoidIndex.from_model(model, p) for p in prefixes]
    lying = standing_qpos(-0.5, 1.0, 0.0)
    lying[2], lying[3:7] = 0.15, [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]   # face down along +X
    set_pose(model, data, idx[0], lying)
    set_pose(model, data, idx[1], (0.6, 1.0, 0.0))
    people = [Person(p.rstrip("_"), k, doc.seats[0], np.zeros(0, dtype=np.int64), np.zeros(3), np.zeros((1, 2)),
                     HoldPoseController()) for p, k in zip(prefixes, idx)]
    fell, up = PersonOutcome(fell_at=1.0), PersonOutcome()
    discs = obstacles(1, data, people, [fell, up], space)
    centres = np.array([d.center for d in discs])
    head, feet = data.geom_xpos[idx[0].geoms, 0].max(), data.geom_xpos[idx[0].geoms, 0].min()
    assert head - feet > 1.2                                        # the body lies along x
    for x in (head, feet):                                          # both ends are kept clear, not the pelvis alone
        assert np.min(np.abs(centres[:, 0] - x)) < 0.05
    assert all(d.radius == pytest.approx(space.params.body_radius + LYING_MARGIN) for d in discs)
    assert obstacles(1, data, people, [up, up], space) == []        # nobody down, nobody seated, nobody waiting
    assert len(obstacles(1, data, people, [up, up], space, standing=[0])) == 1
