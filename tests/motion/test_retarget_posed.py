"""BVH files whose rest pose is not upright (Bandai-Namco style) and the CMU/Mixamo ones that
already import: each retargets to a walk whose pelvis stays at 0.8-1.0 m and goes forward."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.motion.bvh import Bvh, BvhJoint, format_bvh, parse_bvh
from scenesit.motion.retarget import retarget

_POS = ("Xposition", "Yposition", "Zposition")


def bandai_style(bvh: Bvh, axis: int = 1) -> Bvh:
    """The same motion as ``bvh`` stored as Bandai-Namco-style files store it: 6 channels on
    every joint, every rest OFFSET (and End Site) along one axis with the bone's length (the
    rest pose a straight line, hips below the feet); the position channels carry the rest of
    each joint's translation, so every frame poses the same skeleton as ``bvh``."""
    _, trans = bvh.local_transforms()                      # (F, J, 3): offset + position channels
    starts, joints, cols = bvh._channel_starts(), [], []
    for j, joint in enumerate(bvh.joints):
        offset = np.eye(3)[axis] * np.linalg.norm(joint.offset)
        rot = [c for c in joint.channels if c.endswith("rotation")]
        end = None if joint.end_site is None else np.eye(3)[axis] * np.linalg.norm(joint.end_site)
        joints.append(BvhJoint(joint.name, joint.parent, offset, _POS + tuple(rot), end))
        cols.append(trans[:, j] - offset)
        cols += [bvh.frames[:, starts[j] + joint.channels.index(c), None] for c in rot]
    return Bvh(joints, bvh.frame_time, np.hstack(cols))


@pytest.fixture(scope="module")
def cmu_walk_cm(clips, make_foreign_bvh) -> Bvh:
    """The walk clip on a CMU-style skeleton in centimetres, Y up."""
    return parse_bvh(make_foreign_bvh(clips["walk"], unit=0.01))


def _check_walk(clip) -> None:
    pelvis = clip.qpos[:, :3]
    assert 0.8 <= pelvis[:, 2].min() and pelvis[:, 2].max() <= 1.0, pelvis[:, 2]
    travel = pelvis[-1, :2] - pelvis[0, :2]
    assert np.linalg.norm(travel) > 1.0 and travel[0] > 0.9 * np.linalg.norm(travel)   # forward: +X


@pytest.mark.parametrize("prefix", ["", "mixamorig:"])
def test_cmu_and_mixamo_walks_stay_at_hip_height_and_go_forward(clips, make_foreign_bvh, prefix):
    clip, _ = retarget(parse_bvh(make_foreign_bvh(clips["walk"], prefix=prefix)))
    _check_walk(clip)


def test_bandai_style_file_imports_like_the_upright_one(cmu_walk_cm):
    text = format_bvh(bandai_style(cmu_walk_cm))
    bvh = parse_bvh(text)
    assert all(len(j.channels) == 6 for j in bvh.joints)
    upright, _ = retarget(cmu_walk_cm, fix_contacts=False)
    posed, report = retarget(bvh, fix_contacts=False)
    assert report.scale == pytest.approx(0.01, rel=1e-6)             # centimetres, from the posed hips
    # the same motion; the first frame's heading (not the rest pose's) is forward, so bone twists
    # (smallest rotations onto our bones) differ a little
    diff = np.abs(posed.joints - upright.joints)
    assert diff.max() < 0.1 and diff.mean() < 0.02, (diff.max(), diff.mean())
    clip, _ = retarget(bvh)
    _check_walk(clip)


def test_z_axis_offsets_and_z_up_work_too(cmu_walk_cm):
    clip, _ = retarget(parse_bvh(format_bvh(bandai_style(cmu_walk_cm, axis=2))))
    _check_walk(clip)


def test_file_without_a_usable_skeleton_is_refused(cmu_walk_cm):
    flat = bandai_style(cmu_walk_cm)
    frames = np.zeros_like(flat.frames)                  # every frame the straight-line rest pose
    with pytest.raises(InputError, match="no usable skeleton") as err:
        retarget(Bvh(flat.joints, flat.frame_time, frames))
    assert "\n" not in str(err.value)
