"""`scenesit sit`: one person, one seat, the shipped sit policy; a run folder that replays; clear mistakes."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from scenesit.control.policy import POLICIES_DIR
from scenesit.errors import InputError, ScenesitError
from scenesit.pipeline import sit

_CLI = [sys.executable, "-m", "scenesit.cli"]


@pytest.mark.skipif(not (POLICIES_DIR / "sit-stage1.pt").is_file() and not (POLICIES_DIR / "sit.pt").is_file(),
                    reason="no sit policy shipped")
def test_sit_ready_on_the_chair(room_dir, tmp_path) -> None:
    report = sit(room_dir, tmp_path / "run", seat="chair", duration_s=8.0)
    person = report.people[0]
    assert person.seat == 0 and person.subtasks[-1] == "sit"
    assert person.success and person.time_to_sit < 4.0 and person.min_dist < 0.25
    run = tmp_path / "run"
    for name in ("scene.xml", "trajectory.npz", "result.json", "report.json", "bvh/h0.bvh"):
        assert (run / name).is_file(), name
    assert json.loads((run / "result.json").read_text())["people"][0]["success"] is True


def test_sit_mistakes(room_dir, tmp_path) -> None:
    with pytest.raises(ScenesitError, match="no seat 9"):
        sit(room_dir, tmp_path / "a", seat=9)
    with pytest.raises(ScenesitError, match="no stool"):
        sit(room_dir, tmp_path / "b", seat="stool")
    with pytest.raises(ScenesitError, match="not free floor"):
        sit(room_dir, tmp_path / "c", seat=0, start=(0.0, 0.0, 0.0))      # inside the table
    (tmp_path / "d").mkdir()
    with pytest.raises(InputError, match="--force"):
        sit(room_dir, tmp_path / "d")
    for bad in (["--start", "1,2"], ["--seat", "9"]):
        out = subprocess.run([*_CLI, "sit", "--scene", str(room_dir), "--out", str(tmp_path / "e"), *bad],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr
    assert not (tmp_path / "a").exists() and not (tmp_path / "e").exists()
