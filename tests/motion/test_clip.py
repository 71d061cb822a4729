"""MotionClip: sampling, looping, velocities, mirroring, save/load, bad input."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.motion.clip import MotionClip
from scenesit.motion.rotations import heading, yaw_quat
from scenesit.sim.humanoid_constants import JOINT_NAMES, MIRROR


def _random_clip(rng: np.random.Generator, n: int = 30, loop: bool = False) -> MotionClip:
    q = np.zeros((n, 28))
    q[:, :3] = rng.normal(size=(n, 3))
    quat = rng.normal(size=(n, 4))
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    q[:, 7:] = rng.uniform(-1, 1, size=(n, 21))
    return MotionClip("left-thing", 60.0, JOINT_NAMES, q, loop=loop)


@pytest.mark.parametrize("name", ["walk", "left-turn", "right-turn", "sit"])
def test_mirror_twice_is_identity_exactly(clips, name):
    clip = clips[name]
    twice = clip.mirror().mirror()
    assert np.array_equal(twice.qpos, clip.qpos)
    assert np.array_equal(twice.qvel, clip.qvel)
    assert twice.name == clip.name


def test_mirror_twice_is_identity_on_random_poses():
    clip = _random_clip(np.random.default_rng(0))
    assert np.array_equal(clip.mirror().mirror().qpos, clip.qpos)
    assert clip.mirror().name == "right-thing"


def test_mirror_swaps_sides_and_flips_the_root(clips):
    left = clips["left-turn"]
    right = left.mirror()
    i, j = JOINT_NAMES.index("left_hip_z"), JOINT_NAMES.index("right_hip_z")
    assert np.array_equal(right.joints[:, j], -left.joints[:, i])
    k, l = JOINT_NAMES.index("left_knee"), JOINT_NAMES.index("right_knee")
    assert np.array_equal(right.joints[:, l], left.joints[:, k])
    assert np.array_equal(right.qpos[:, 1], -left.qpos[:, 1])
    assert heading(left.qpos[-1, 3:7]) == pytest.approx(np.pi / 2, abs=1e-6)
    assert heading(right.qpos[-1, 3:7]) == pytest.approx(-np.pi / 2, abs=1e-6)
    # The mirror's own finite differences agree with the mirrored velocities.
    fd = MotionClip("x", right.fps, right.joint_names, right.qpos).qvel
    assert np.allclose(fd, right.qvel, atol=1e-9)


def test_mirror_table_must_cover_every_joint(clips):
    table = dict(MIRROR)
    del table["left_knee"]
    with pytest.raises(InputError, match="left_knee"):
        clips["walk"].mirror(table)


def test_sample_hits_frames_and_interpolates():
    clip = _random_clip(np.random.default_rng(1))
    assert np.allclose(clip.sample(5 / 60), clip.qpos[5])
    mid = clip.sample(5.5 / 60)
    assert np.allclose(mid[7:], (clip.qpos[5, 7:] + clip.qpos[6, 7:]) / 2)
    assert np.linalg.norm(mid[3:7]) == pytest.approx(1.0)
    assert np.allclose(clip.sample(-1.0), clip.qpos[0]) and np.allclose(clip.sample(99.0), clip.qpos[-1])


def test_looping_walk_continues_past_its_end(clips):
    walk = clips["walk"]
    trans, dyaw = walk.cycle_offset()
    assert dyaw == pytest.approx(0.0, abs=1e-12) and trans[0] > 1.5
    t = 0.3
    later = walk.sample(walk.duration + t)
    assert np.allclose(later[7:], walk.sample(t)[7:])
    assert np.allclose(later[:2], walk.sample(t)[:2] + trans)
    assert np.allclose(walk.sample_qvel(walk.duration + t), walk.sample_qvel(t))


def test_finite_difference_velocities_are_exact_for_constant_rates():
    n, fps, v, w = 40, 60.0, 1.2, 0.7   # m/s forward, rad/s yaw rate, rad/s on one joint
    t = np.arange(n) / fps
    q = np.zeros((n, 28))
    q[:, 0] = v * t
    q[:, 3:7] = yaw_quat(0.5 * t)
    q[:, 7 + 3] = w * t
    clip = MotionClip("c", fps, JOINT_NAMES, q)
    assert np.allclose(clip.qvel[:, 0], v)
    assert np.allclose(clip.qvel[:, 5], 0.5)          # body-frame yaw rate
    assert np.allclose(clip.qvel[:, 6 + 3], w)
    assert np.allclose(clip.qvel[:, [1, 2, 3, 4]], 0.0)


def test_save_load_round_trip(tmp_path, clips):
    clip = clips["sit"]
    clip.save(tmp_path / "sit.npz")
    back = MotionClip.load(tmp_path / "sit.npz")
    assert back.name == "sit" and back.fps == clip.fps and back.joint_names == clip.joint_names
    assert np.array_equal(back.qpos, clip.qpos) and np.array_equal(back.qvel, clip.qvel)


def test_resample_keeps_the_motion(clips):
    walk = clips["walk"]
    fast = walk.resample(120.0)
    assert fast.n_frames == 2 * (walk.n_frames - 1) + 1
    assert np.allclose(fast.qpos[::2], walk.qpos, atol=1e-9)


def test_bad_clip_shapes_raise_input_error():
    with pytest.raises(InputError, match="should be"):
        MotionClip("x", 60.0, JOINT_NAMES, np.zeros((10, 20)))
    with pytest.raises(InputError, match="non-finite"):
        MotionClip("x", 60.0, JOINT_NAMES, np.full((10, 28), np.nan))
    with pytest.raises(InputError, match="not found"):
        MotionClip.load("/nonexistent/clip.npz")


def test_concatenate_places_each_clip_where_the_last_ends_and_blends_the_joins() -> None:
    from scenesit.motion.clip import concatenate
    from scenesit.motion.library import HOLISTIC, holistic_clip, load_clip
    parts = [load_clip(n) for n in HOLISTIC]
    whole = holistic_clip()
    assert whole.n_frames == sum(p.n_frames for p in parts) - (len(parts) - 1)
    assert float(np.degrees(heading(whole.qpos[-1, 3:7]))) == pytest.approx(180.0, abs=1e-6)   # turned round
    # walk 1.98 m + stop 0.62 m ahead, then the sit steps back (now +x) 0.22 m: 2.82 m from the start
    assert whole.qpos[-1, 0] == pytest.approx(parts[0].qpos[-1, 0] + parts[1].qpos[-1, 0] + 0.22, abs=0.02)
    # stop -> turn and turn -> sit differ by 0.2 rad: blended, the still poses move 0.014 rad a frame
    starts = np.cumsum([p.n_frames - 1 for p in parts])[:-1]
    step = np.abs(np.diff(whole.joints, axis=0)).max(axis=1)
    for k in (1, 3):
        assert 0.005 < step[starts[k]] < 0.02 and step[starts[k] - 1] < 0.005
    with pytest.raises(InputError):
        concatenate([parts[0], parts[0].resample(30.0)], "mixed")
