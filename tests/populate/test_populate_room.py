"""`populate_room` / `scenesit populate-room` end to end on a box-furniture scene folder: the run
folder's files, replay in plain MuJoCo, the video, and the bad inputs (one line, nothing half written)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import mujoco
import numpy as np
import pytest

import scenesit
from scenesit.cli import main
from scenesit.errors import InputError, ScenesitError
from scenesit.populate import PopulateReport
from scenesit.render.run import load_run
from scenesit.render.video import probe
from scenesit.schema import Trajectory


def _cli(capsys, *args: str) -> tuple[int, str]:
    """Run the CLI verb in this process: (exit status, stderr)."""
    capsys.readouterr()
    status = main(["populate-room", *args])
    return status, capsys.readouterr().err


@pytest.fixture(scope="module")
def run(room_dir, tmp_path_factory) -> PopulateReport:
    """Three people, 1.5 s, with the video (hold-pose: what every file holds is known)."""
    out = tmp_path_factory.mktemp("runs") / "run"
    return scenesit.populate_room(room_dir, out, humans=3, seed=1, duration_s=1.5, size=(320, 240),
                                  controller="hold-pose")


def test_the_run_folder_holds_every_output(run):
    out = run.out
    names = {p.name for p in out.iterdir()}
    assert names == {"scene", "scene.xml", "seats.json", "trajectory.npz", "trajectories.npz", "result.json",
                     "report.json", "report.html", "plot.png", "bvh", "video.mp4", "thumbnail.png",
                     "contact_sheet.png"}
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporary left
    assert {p.name for p in (out / "bvh").iterdir()} == {"h0.bvh", "h1.bvh", "h2.bvh"}
    assert all((out / f).exists() for f in run.files.values())


def test_default_controller_is_the_hierarchy(room_dir, tmp_path):
    """Without --controller people are driven by the learned hierarchy: they set off walking."""
    report = scenesit.populate_room(room_dir, tmp_path / "r", humans=1, seed=1, duration_s=1.0, video=False)
    from scenesit.pipeline import ROOM_CONTROLLER

    assert report.controller == ROOM_CONTROLLER == "meta"
    assert report.people[0].subtasks[0] == "walk"
    assert report.people[0].walked_m > 0.2 and not report.notes


def test_report_json_is_the_typed_report(run):
    d = json.loads((run.out / "report.json").read_text())
    assert d["status"] == "ok" and d["humans"] == 3 and d["seated"] == 0 and d["controller"] == "hold-pose"
    assert any("nobody sits" in n for n in d["notes"])  # the scripted baseline says what it is
    assert set(d["timings_s"]) >= {"build-scene", "plan", "simulate", "write", "bvh", "render", "report"}
    assert sorted(p["seat"] for p in d["people"]) == sorted(set(p["seat"] for p in d["people"]))
    for p in d["people"]:
        assert p["success"] is False and p["time_to_sit"] is None
        # people bound for neighbouring seats take turns: a later one waits standing, then has its own 1.5 s
        assert p["subtasks"] in (["stand"], ["wait", "stand"]) and (p["departed_at"] > 0) == (p["subtasks"][0] == "wait")
        assert p["min_dist"] > 0.5 and p["path_m"] > 0 and len(p["waypoints"]) >= 1
    again = PopulateReport.load(run.out / "report.json")
    assert again.to_json() == run.to_json()
    result = json.loads((run.out / "result.json").read_text())
    assert [set(p) for p in result["people"]] == [{"label", "seat", "success", "min_dist", "time_to_sit",
                                                   "subtasks"}] * 3


def test_scene_replays_in_plain_mujoco_and_renders(run):
    model = mujoco.MjModel.from_xml_path(str(run.out / "scene.xml"))
    traj = Trajectory.load(run.out / "trajectory.npz")
    # nobody sits or falls: the run lasts until the last to set off has had its 1.5 s
    assert run.duration_s == pytest.approx(max(p.departed_at for p in run.people) + 1.5, abs=0.02)
    frames = int(round(run.duration_s * 60)) + 1
    assert traj.qpos.shape == (frames, model.nq) and traj.fps == 60
    data = mujoco.MjData(model)
    data.qpos[:] = traj.qpos[-1]
    mujoco.mj_forward(model, data)
    assert data.body("h0_pelvis").xpos[2] > 0.85
    mujoco.MjModel.from_xml_path(str(run.out / "scene" / "scene.xml"))  # the room alone, too
    _, _, _, seats = load_run(run.out)  # what `scenesit render DIR` reads
    assert len(seats) == 4
    with np.load(run.out / "trajectories.npz") as z:
        assert z["qpos"].shape == (frames, 3, 28) and z["pelvis"].shape == (frames, 3, 3)
        np.testing.assert_allclose(z["pelvis"][0, :, :2], z["start"][:, :2], atol=0.02)
        assert z["waypoint_offsets"][-1] == len(z["waypoints"])
    video = probe(run.out / "video.mp4")
    assert video["codec"] == "h264" and video["size"] == (320, 240) and video["frames"] == (frames - 1) // 2 + 1


def test_existing_folder_needs_force(run, room_dir):
    before = (run.out / "report.json").read_bytes()
    with pytest.raises(InputError, match="exists: pass --force"):
        scenesit.populate_room(room_dir, run.out, humans=1)
    assert (run.out / "report.json").read_bytes() == before


def test_more_people_than_seats_is_refused_or_capped(room_dir, tmp_path, capsys):
    status, err = _cli(capsys, str(room_dir), "--out", str(tmp_path / "a"), "--humans", "9", "--no-video")
    assert status == 2
    assert err.strip().splitlines() == [
        "scenesit populate-room: error: --humans 9 but the room has 4 seats: ask for at most 4, or pass --cap-humans"]
    assert not (tmp_path / "a").exists() and not list(tmp_path.iterdir())
    report = scenesit.populate_room(room_dir, tmp_path / "b", humans=9, cap_humans=True, video=False, duration_s=0.5)
    assert len(report.people) == 4 and any("capped" in n for n in report.notes)


def test_a_room_without_seats_writes_a_report_that_says_so_and_fails(empty_room_dir, tmp_path, capsys):
    out = tmp_path / "run"
    status, err = _cli(capsys, str(empty_room_dir), "--out", str(out))
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("scenesit populate-room: error: no seats found"), err
    d = json.loads((out / "report.json").read_text())
    assert d["status"] == "no seats" and d["people"] == [] and d["seats_found"] == 0


def test_bad_arguments_are_one_line(room_dir, tmp_path, capsys):
    from scenesit.control.policy import POLICIES_DIR

    for args, message in ((["--humans", "0"], "--humans should be at least 1"),
                          (["--controller", "nope"], "unknown controller 'nope': expected one of"),
                          ([str(tmp_path / "missing.ply")], "room not found"),
                          (["--policy", "sit"], "--policy should be SUBTASK=FILE"),
                          (["--policy", f"sit={tmp_path / 'missing.pt'}"], "policy file not found"),
                          (["--policy", f"sit={POLICIES_DIR / 'walk.pt'}"], "is not a sit policy"),
                          (["--controller", "hold-pose", "--policy", f"sit={POLICIES_DIR / 'sit.pt'}"],
                           "runs no subtask policies")):
        room = [] if args[0].endswith(".ply") else [str(room_dir)]
        status, err = _cli(capsys, *room, *args, "--out", str(tmp_path / "x"))
        lines = err.strip().splitlines()
        assert status == 2 and len(lines) == 1 and message in lines[0], err
        assert not (tmp_path / "x").exists()
    with pytest.raises(ScenesitError, match="not a scene folder"):
        scenesit.populate_room(tmp_path, tmp_path / "y")


def test_a_policy_file_drives_the_people_in_place_of_the_shipped_one(room_dir, tmp_path):
    """``--policy walk=FILE``: the walk's stage-1 weights make another walk than the shipped stage-2 policy."""
    from scenesit.control.policy import POLICIES_DIR

    runs = [scenesit.populate_room(room_dir, tmp_path / name, humans=1, seed=1, duration_s=1.0, video=False,
                                   policies=given)
            for name, given in (("shipped", None), ("given", {"walk": POLICIES_DIR / "walk-stage1.pt"}))]
    pelvis = [np.load(r.out / "trajectories.npz")["pelvis"][:, 0] for r in runs]
    assert all(r.people[0].subtasks[0] == "walk" for r in runs)
    assert pelvis[0].shape == pelvis[1].shape and np.abs(pelvis[0] - pelvis[1]).max() > 0.01


def test_an_interrupted_run_leaves_nothing_half_written(room_dir, tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "scenesit.cli", "populate-room", str(room_dir), "--out", str(out),
                             "--duration", "600", "--no-video"], stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 180  # start-up imports torch (other verbs): slow on a loaded machine
    while not any((p / "scene").is_dir() for p in tmp_path.glob(".run.*")) and time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    assert any(tmp_path.glob(".run.*")), "the run never started writing"
    time.sleep(1.0)  # well into the simulation
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err
    assert not out.exists() and not list(tmp_path.iterdir())


def test_person_summary_line(run):
    lines = [p.summary() for p in run.people]
    assert len(lines) == 3 and all(line.startswith(f"h{k}: ") and "not seated" in line for k, line in enumerate(lines))
