"""The shipped reference clips: physically plausible by the numbers, and reproducible."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.motion import authored
from scenesit.motion.checks import check_clip
from scenesit.motion.library import CLIP_NAMES, build_clip, load_clip
from scenesit.motion.rotations import heading
from scenesit.sim import humanoid_constants as hc


@pytest.mark.parametrize("name", CLIP_NAMES)
def test_feet_do_not_slide_or_sink(clips, kin, name):
    sit = name == "sit"
    checks = check_clip(clips[name], kin=kin, seat_height=0.45 if sit else None, check_com=sit)
    assert checks.steps >= 2
    assert checks.max_slide_per_step < 0.02
    assert checks.max_penetration < 0.01
    assert checks.passed()


def test_walk_speed_cycles_and_loop(clips):
    walk = clips["walk"]
    assert walk.loop and walk.fps == 60.0
    speed = (walk.qpos[-1, 0] - walk.qpos[0, 0]) / walk.duration
    assert 1.0 <= speed <= 1.4
    period = authored.WalkParams().period
    assert walk.duration >= 2 * period - 1e-9
    # The last frame is the first carried forward: same joints, same height and heading.
    assert np.allclose(walk.qpos[-1, 7:], walk.qpos[0, 7:])
    assert np.allclose(walk.qpos[-1, 1:7], walk.qpos[0, 1:7])
    assert abs(walk.qpos[:, 1]).max() < 0.05           # walks straight
    assert np.all(np.diff(walk.qpos[:, 0]) > 0)


@pytest.mark.parametrize("name,sign", [("left-turn", 1.0), ("right-turn", -1.0)])
def test_turns_turn_ninety_degrees_in_place(clips, name, sign):
    clip = clips[name]
    yaw = np.unwrap(heading(clip.qpos[:, 3:7]))
    assert yaw[-1] - yaw[0] == pytest.approx(sign * np.pi / 2, abs=np.radians(2))
    assert np.all(sign * np.diff(yaw) >= -1e-6)          # never turns back
    assert np.linalg.norm(clip.qpos[-1, :2] - clip.qpos[0, :2]) < 0.05


def test_stop_starts_as_the_walk_and_ends_standing_still(clips):
    stop, walk = clips["stop"], clips["walk"]
    np.testing.assert_allclose(stop.qpos[0], walk.qpos[0], atol=1e-9)      # switch from walk at its first frame
    np.testing.assert_allclose(stop.qvel[0, :3], walk.qvel[0, :3], atol=0.15)
    assert np.all(np.diff(stop.qpos[:, 0]) >= -1e-9)                       # slows down, never steps back
    still = stop.qvel[-int(0.5 * stop.fps):]
    assert np.abs(still).max() < 1e-6
    assert stop.qpos[-1, 2] == pytest.approx(hc.STANDING_PELVIS_HEIGHT - 0.01, abs=1e-3)
    assert abs(stop.qpos[:, 1]).max() < 0.05 and 0.4 < stop.qpos[-1, 0] < 0.8


def test_step_back_steps_back_without_turning_and_ends_still(clips):
    clip = clips["step-back"]
    assert clip.qpos[-1, 0] - clip.qpos[0, 0] == pytest.approx(-authored.STEP_BACK.back, abs=1e-6)
    assert np.all(np.diff(clip.qpos[:, 0]) <= 1e-6)                       # never forward
    assert np.abs(np.unwrap(heading(clip.qpos[:, 3:7]))).max() < np.radians(2)
    assert abs(clip.qpos[-1, 1]) < 0.01 and np.abs(clip.qvel[-int(0.3 * clip.fps):]).max() < 1e-6
    np.testing.assert_allclose(clip.qpos[0], clips["left-turn"].qpos[0], atol=1e-9)  # starts as the turns do


def test_right_turn_is_the_mirrored_left_turn(clips):
    assert np.allclose(clips["right-turn"].qpos, clips["left-turn"].mirror().qpos)


def test_sit_balances_then_rests_on_the_seat(clips, kin):
    sit = clips["sit"]
    checks = check_clip(sit, kin=kin, seat_height=0.45, check_com=True)
    assert checks.min_com_margin > 0.01          # CoM over the feet until the pelvis meets the seat
    assert checks.seat_contact_time is not None and checks.seat_contact_time < sit.duration - 1.0
    assert abs(checks.final_pelvis_gap) < 0.005  # pelvis capsule on the 0.45 m seat
    assert np.allclose(sit.qpos[-1, :3], [*authored.sit_seat_center()[:2], authored.sit_seated_root_z()])
    still = sit.qvel[-int(0.9 * sit.fps):]
    assert np.abs(still).max() < 1e-6            # still for the last ~1 s
    assert sit.qpos[0, 2] > hc.STANDING_PELVIS_HEIGHT - 0.02   # starts standing


def test_sit_reauthors_for_another_seat_height(kin):
    clip = authored.sit_clip(authored.SitParams(seat_height=0.40), kin=kin)
    checks = check_clip(clip, kin=kin, seat_height=0.40, check_com=True)
    assert abs(checks.final_pelvis_gap) < 0.005 and checks.passed()


def test_shipped_clips_regenerate_identically(kin):
    for name in CLIP_NAMES:
        assert np.allclose(build_clip(name, kin).qpos, load_clip(name).qpos, atol=1e-6), \
            f"shipped clip {name} is stale: rebuild with `python -m scenesit.motion`"
