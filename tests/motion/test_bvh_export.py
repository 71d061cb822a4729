"""BVH export of simulator trajectories: re-imports to the same joint angles; clear errors."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.motion.bvh import read_bvh
from scenesit.motion.export import clip_to_bvh, export_run_bvh, humanoid_prefixes, trajectory_clip
from scenesit.motion.playback import play_clip
from scenesit.motion.retarget import retarget
from scenesit.schema import Trajectory


@pytest.mark.parametrize("name", ["walk", "left-turn", "right-turn", "sit"])
@pytest.mark.parametrize("units", ["m", "cm"])
def test_export_reimports_to_the_same_angles(tmp_path, clips, name, units):
    clip = clips[name]
    from scenesit.motion.bvh import write_bvh
    write_bvh(clip_to_bvh(clip, units=units), tmp_path / "a.bvh")
    back, report = retarget(read_bvh(tmp_path / "a.bvh"))
    assert report.own_skeleton and report.pinned_frames == 0 and not report.ignored
    assert np.abs(back.joints - clip.joints).max() < 1e-4
    assert np.abs(back.qpos[:, :3] - clip.qpos[:, :3]).max() < 1e-4
    assert np.abs(np.abs(np.sum(back.qpos[:, 3:7] * clip.qpos[:, 3:7], axis=1)) - 1).max() < 1e-8
    assert back.fps == pytest.approx(clip.fps, rel=1e-6)


def test_run_folder_export_one_file_per_person(tmp_path, clips):
    run = play_clip("left-turn", tmp_path / "run")
    paths = export_run_bvh(run.run, tmp_path / "bvh")
    assert [p.name for p in paths] == ["h0.bvh"]
    back, _ = retarget(read_bvh(paths[0]))
    assert np.abs(back.joints - clips["left-turn"].joints).max() < 1e-4


def test_trajectory_that_does_not_match_the_model(tmp_path):
    run = play_clip("walk", tmp_path / "run").run
    model = mujoco.MjModel.from_xml_path(str(run / "scene.xml"))
    traj = Trajectory.load(run / "trajectory.npz")
    short = Trajectory(traj.qpos[:, :-3], traj.time, traj.fps)
    with pytest.raises(InputError, match="positions per frame") as err:
        trajectory_clip(short, model, humanoid_prefixes(model)[0])
    assert "\n" not in str(err.value)
    short.save(run / "trajectory.npz")
    with pytest.raises(InputError, match="positions per frame"):
        export_run_bvh(run, tmp_path / "bvh")
    assert not (tmp_path / "bvh" / "h0.bvh").exists()
    with pytest.raises(InputError, match="no humanoid"):
        trajectory_clip(traj, model, "zz_")


def test_unknown_units():
    from scenesit.motion.export import skeleton
    with pytest.raises(InputError, match="units"):
        skeleton("inch")
