"""``scenesit play-clip``: run folders that load on their own, placement in scenes, clear errors."""
from __future__ import annotations

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from scenesit.motion.export import clip_to_bvh
from scenesit.motion.bvh import write_bvh
from scenesit.motion.rotations import heading
from scenesit.schema import Trajectory
from scenesit.sim.humanoid import HumanoidIndex


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scenesit.cli", *args], capture_output=True, text=True, timeout=120)


def _load(run):
    model = mujoco.MjModel.from_xml_path(str(run / "scene.xml"))
    traj = Trajectory.load(run / "trajectory.npz")
    traj.check_model(model.nq)
    return model, traj, json.loads((run / "result.json").read_text())


def test_walk_on_the_floor(tmp_path, clips):
    proc = _cli("play-clip", "walk", "--out", str(tmp_path / "run"))
    assert proc.returncode == 0, proc.stderr
    model, traj, result = _load(tmp_path / "run")
    idx = HumanoidIndex.from_model(model, "h0_")
    assert np.allclose(traj.qpos[:, idx.qpos], clips["walk"].joints)
    person = result["people"][0]
    assert person["success"] is False and person["kinematic"] and person["subtasks"] == ["walk"]
    assert person["checks"]["max_slide_per_step"] < 0.02 and traj.fps == 60.0


def test_sit_ends_on_the_seat_of_a_scene(tmp_path, chair_scene):
    scene, seat = chair_scene
    proc = _cli("play-clip", "sit", "--scene", str(scene), "--out", str(tmp_path / "run"))
    assert proc.returncode == 0, proc.stderr
    assert "seat 0" in proc.stdout
    model, traj, result = _load(tmp_path / "run")
    idx = HumanoidIndex.from_model(model, "h0_")
    root = traj.qpos[-1, idx.root_qpos:idx.root_qpos + 7]
    assert np.allclose(root[:2], seat.center[:2], atol=1e-9)
    assert heading(root[3:7]) == pytest.approx(seat.yaw, abs=1e-9)
    # The pelvis capsule rests on the chair: MuJoCo measures it within 5 mm of the seat hull.
    data = mujoco.MjData(model)
    data.qpos[:] = traj.qpos[-1]
    mujoco.mj_forward(model, data)
    hulls = [g for g in range(model.ngeom) if model.geom(g).name.startswith("object_0_hull")]
    dist = min(mujoco.mj_geomDistance(model, data, int(idx.pelvis_geoms[0]), g, 0.5, None) for g in hulls)
    assert abs(dist) < 0.005
    person = result["people"][0]
    assert person["seat"] == 0 and person["min_dist"] < 0.15 and person["time_to_sit"] > 1.0
    assert (tmp_path / "run" / "seats.json").is_file() and (tmp_path / "run" / "meshes").is_dir()


def test_turn_in_a_scene_touches_nothing(tmp_path, chair_scene):
    scene, _ = chair_scene
    proc = _cli("play-clip", "right-turn", "--scene", str(scene), "--out", str(tmp_path / "run"))
    assert proc.returncode == 0, proc.stderr
    model, traj, _ = _load(tmp_path / "run")
    idx = HumanoidIndex.from_model(model, "h0_")
    data = mujoco.MjData(model)
    floor = model.geom("floor").id
    for q in traj.qpos[::10]:
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        for c in data.contact[: data.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            assert not (pair & set(idx.geoms.tolist())) or floor in pair or c.dist >= 0


def test_foreign_bvh_plays_with_a_note(tmp_path, clips, make_foreign_bvh):
    (tmp_path / "cmu.bvh").write_text(make_foreign_bvh(clips["walk"]))
    proc = _cli("play-clip", str(tmp_path / "cmu.bvh"), "--out", str(tmp_path / "run"))
    assert proc.returncode == 0, proc.stderr
    assert "note: mapped 17 joints; ignored 9 (LHipJoint" in proc.stderr
    _, _, result = _load(tmp_path / "run")
    assert result["people"][0]["checks"]["max_slide_per_step"] < 0.02


def test_bvh_file_plays(tmp_path, clips):
    write_bvh(clip_to_bvh(clips["left-turn"]), tmp_path / "turn.bvh")
    proc = _cli("play-clip", str(tmp_path / "turn.bvh"), "--out", str(tmp_path / "run"))
    assert proc.returncode == 0, proc.stderr
    model, traj, result = _load(tmp_path / "run")
    assert result["clip"] == "turn"
    idx = HumanoidIndex.from_model(model, "h0_")
    assert np.abs(traj.qpos[:, idx.qpos] - clips["left-turn"].joints).max() < 1e-4


@pytest.mark.parametrize("case", ["unknown", "missing_channels", "no_legs", "no_file", "bad_scene"])
def test_bad_input_is_one_line_and_leaves_nothing(tmp_path, case, clips, make_foreign_bvh):
    bvh = tmp_path / "in.bvh"
    args = [str(bvh)]
    if case == "unknown":
        args = ["jump"]
    elif case == "missing_channels":
        write_bvh(clip_to_bvh(clips["walk"]), bvh)
        bvh.write_text(bvh.read_text().replace("CHANNELS 3 Xrotation Yrotation Zrotation\n", "", 1))
    elif case == "no_legs":
        bvh.write_text(make_foreign_bvh(clips["walk"]).replace("LeftUpLeg", "LeftTail"))
    elif case == "bad_scene":
        args = ["walk", "--scene", str(tmp_path / "nowhere")]
    out = tmp_path / "run"
    proc = _cli("play-clip", *args, "--out", str(out))
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("scenesit play-clip: error:")
    expected = {"unknown": "unknown clip", "missing_channels": "no CHANNELS", "no_legs": "no mappable legs",
                "no_file": "not found", "bad_scene": "not a scene folder"}[case]
    assert expected in lines[0]
    assert not out.exists() and not any(p.name.startswith(".run") for p in tmp_path.iterdir())
