"""People touch each other (add_humanoids(collide=True)) but never themselves; the default is unchanged."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from scenesit import conventions
from scenesit.sim import HumanoidIndex, add_humanoids, floor_spec, set_pose

_POSES = [(0.0, 0.0, 0.0), (0.7, 0.0, np.pi)]  # face to face, 0.7 m apart


def _push_together(collide: bool, seconds: float = 2.0) -> tuple[float, float, int, float]:
    """Two standing humanoids shoved at each other (150 N on each torso): (deepest contact between
    them over the run and over its last 0.5 s, in metres; self contacts seen; final pelvis distance,
    metres)."""
    spec = floor_spec()
    prefixes = add_humanoids(spec, 2, poses=_POSES, collide=collide)
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = [HumanoidIndex.from_model(model, p) for p in prefixes]
    for i, pose in zip(idx, _POSES):
        set_pose(model, data, i, pose)
    owner = np.full(model.ngeom, -1)
    for k, i in enumerate(idx):
        owner[i.geoms] = k
    deepest, settled, selfs = 0.0, 0.0, 0
    n = int(seconds * conventions.PHYSICS_HZ)
    for step in range(n):
        data.xfrc_applied[idx[0].torso_body, 0] = 150.0
        data.xfrc_applied[idx[1].torso_body, 0] = -150.0
        mujoco.mj_step(model, data)
        for c in data.contact[:data.ncon]:
            a, b = owner[c.geom1], owner[c.geom2]
            if a >= 0 and b >= 0:
                if a == b:
                    selfs += 1
                else:
                    deepest = max(deepest, -float(c.dist))
                    if step >= n - conventions.PHYSICS_HZ // 2:
                        settled = max(settled, -float(c.dist))
    gap = float(np.linalg.norm(data.xpos[idx[0].pelvis_body][:2] - data.xpos[idx[1].pelvis_body][:2]))
    return deepest, settled, selfs, gap


def test_colliding_humanoids_pushed_together_do_not_interpenetrate():
    deepest, settled, selfs, gap = _push_together(collide=True)
    assert deepest < 0.025 and settled < 0.01  # soft contacts: a bump of 2 cm at most, then millimetres
    assert selfs == 0
    assert gap > 0.35  # two torsos' depth apart, still


def test_by_default_humanoids_pass_through_each_other():
    deepest, _, selfs, gap = _push_together(collide=False)
    assert deepest == 0.0 and selfs == 0
    assert gap > 1.0  # they walked through each other and out the other side


def test_contact_bits_pair_everyone_but_oneself():
    bits = [conventions.human_contact(k) for k in range(conventions.MAX_COLLIDING_HUMANS)]
    world_type, world_aff = conventions.CONTACT_WORLD
    dyn_type, dyn_aff = conventions.CONTACT_DYNAMIC
    for i, (ti, ai) in enumerate(bits):
        assert ti > 0 and ai < 2**31
        assert (ti & ai) == 0  # not itself
        assert world_type & ai and (dyn_type & ai or ti & dyn_aff)  # the world and dynamic furniture
        for j, (tj, aj) in enumerate(bits):
            if i != j:
                assert ti & aj or tj & ai
    with pytest.raises(ValueError, match="`k` should be in 0..28"):
        conventions.human_contact(29)
    with pytest.raises(ValueError, match="at most 29 with collide=True"):
        add_humanoids(floor_spec(), 30, collide=True)
