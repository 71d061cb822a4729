"""Retargeting foreign BVH skeletons (CMU, Mixamo names, T-pose, Y up, inch units) onto ours."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.motion.bvh import parse_bvh
from scenesit.motion.checks import check_clip
from scenesit.motion.clip import MotionClip
from scenesit.motion.retarget import fix_foot_contacts, map_joints, retarget


@pytest.mark.parametrize("prefix", ["", "mixamorig:"])
def test_cmu_style_file_gives_back_the_motion(clips, make_foreign_bvh, prefix):
    clip = clips["left-turn"]
    back, report = retarget(parse_bvh(make_foreign_bvh(clip, prefix=prefix)), fix_contacts=False)
    assert np.abs(back.joints - clip.joints).max() < 1e-4
    assert np.abs(back.qpos[:, :3] - clip.qpos[:, :3]).max() < 1e-4   # scale from the hip height
    assert report.mapped["torso"] == prefix + "Spine1" and report.mapped["left_upper_arm"] == prefix + "LeftArm"
    assert prefix + "LHipJoint" in report.ignored and "ignored" in report.note()
    assert report.scale == pytest.approx(0.0254 / 0.45, rel=1e-6)


def test_imported_file_gets_contacts_fixed(clips, kin, make_foreign_bvh):
    back, report = retarget(parse_bvh(make_foreign_bvh(clips["walk"])))
    assert report.pinned_frames > 0 and not report.own_skeleton
    checks = check_clip(back, kin=kin)
    assert checks.max_slide_per_step < 0.02 and checks.max_penetration < 0.01


def test_contact_fix_repairs_sliding_floating_feet(clips, kin):
    turn = clips["left-turn"]
    q = turn.qpos.copy()
    q[:, 0] += 0.015 * np.sin(np.arange(turn.n_frames) / 5)   # the body wobbles: planted feet slide
    q[:, 2] += 0.02                                           # and float 2 cm
    bad = MotionClip("bad", turn.fps, turn.joint_names, q)
    on_floor = q.copy()
    on_floor[:, 2] -= 0.02
    before = check_clip(MotionClip("b", turn.fps, turn.joint_names, on_floor), kin=kin)
    assert before.max_slide_per_step > 0.05
    fixed, pinned = fix_foot_contacts(bad)
    after = check_clip(fixed, kin=kin)
    assert pinned > 0 and after.max_slide_per_step < 0.02 and after.max_penetration < 0.01


def test_file_without_legs_is_refused(clips, make_foreign_bvh):
    text = make_foreign_bvh(clips["walk"])
    for old, new in (("LeftUpLeg", "LeftTail"), ("RightLeg", "RightStick")):
        text = text.replace(old, new)
    with pytest.raises(InputError, match="no mappable legs") as err:
        retarget(parse_bvh(text))
    assert "\n" not in str(err.value)


def test_name_variants_map_to_our_bodies():
    names = ["hip", "lThigh", "lShin", "lFoot", "rThigh", "rShin", "rFoot", "abdomen", "chest",
             "lCollar", "lShldr", "lForeArm", "rCollar", "rShldr", "rForeArm", "head"]
    parents = [-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 10, 8, 12, 13, 8]

    def block(i: int) -> str:
        kids = [k for k, p in enumerate(parents) if p == i]
        head = "ROOT" if i == 0 else "JOINT"
        chans = "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" if i == 0 else "3 Zrotation Xrotation Yrotation"
        inner = "".join(block(k) for k in kids) or "End Site\n{\nOFFSET 0 -1 0\n}\n"
        return f"{head} {names[i]}\n{{\nOFFSET 0 {-0.1 * i} {0.01 * i}\nCHANNELS {chans}\n{inner}}}\n"
    text = "HIERARCHY\n" + block(0) + f"MOTION\nFrames: 1\nFrame Time: 0.01\n{' '.join(['0'] * (6 + 3 * 15))}\n"
    mapping = map_joints(parse_bvh(text))
    got = {k: names[v] for k, v in mapping.items()}
    assert got["left_thigh"] == "lThigh" and got["right_shin"] == "rShin" and got["left_upper_arm"] == "lShldr"
    assert got["torso"] == "chest" and got["pelvis"] == "hip"
